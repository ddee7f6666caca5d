"""GUI tests: the real FreeCAD GUI under Xvfb with the add-on in a temporary user Mod folder.

One FreeCAD session runs tests/gui/gui_script.py (select the faces around the
box-corner hole, run every command, OK/Cancel the panels, undo, save and
reopen, screenshot) and writes result.json; the tests below assert on it.
"""
import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = Path(__file__).with_name("gui_script.py")

pytestmark = pytest.mark.skipif(shutil.which("xvfb-run") is None or shutil.which("freecad") is None,
                                reason="needs xvfb-run and freecad")


@pytest.fixture(scope="module")
def gui_result(tmp_path_factory):
    home = tmp_path_factory.mktemp("home")
    mod = home / ".local" / "share" / "FreeCAD" / "Mod"
    mod.mkdir(parents=True)
    (mod / "PolarFill").symlink_to(ROOT)
    out = Path(os.environ.get("POLARFILL_GUI_ARTIFACTS", home / "out"))
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, HOME=str(home), POLARFILL_GUI_OUT=str(out),
               QTWEBENGINE_CHROMIUM_FLAGS="--no-sandbox", XDG_RUNTIME_DIR=str(home))
    env.pop("PYTHONPATH", None)
    proc = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 1280x1024x24", "freecad",
                           str(SCRIPT)], env=env, capture_output=True, text=True, timeout=600)
    res_file = out / "result.json"
    assert res_file.exists(), f"GUI run wrote no result:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    res = json.loads(res_file.read_text())
    res["_out"] = str(out)
    return res


def test_no_errors(gui_result):
    assert gui_result["errors"] == []


def test_all_commands_registered(gui_result):
    cmds = gui_result["steps"]["commands"]
    assert cmds and all(cmds.values()), cmds


def test_polar_cap_three_clicks(gui_result):
    s = gui_result["steps"]["polar_cap"]
    assert s["active"] and s["valid"]
    assert len(s["faces"]) == 3          # the hole's three neighbours; one was clicked
    assert s["g0"] < 1e-6 and s["g1"] < 0.01
    assert s["min_weight"] > 0


def test_one_undo_step(gui_result):
    s = gui_result["steps"]["undo_redo"]
    assert s["after_undo"] == s["before"] - 1 and s["after_redo"] == s["before"]


def test_cancel_removes_object(gui_result):
    s = gui_result["steps"]["coons_cancel"]
    assert s["created"] == s["before"] + 1 and s["after_cancel"] == s["before"]


def test_coons_fill(gui_result):
    s = gui_result["steps"]["coons_fill"]
    assert s["valid"] and s["faces"] >= 3 and s["g1"] < 0.2


def test_command_inactive_without_selection(gui_result):
    s = gui_result["steps"]["wrong_selection"]
    assert s["active_without_selection"] is False
    assert s["objects_unchanged"]


def test_replace_face_gives_valid_solid(gui_result):
    s = gui_result["steps"]["replace_face"]
    assert s["exists"] and s["valid"] and s["closed"], s
    assert s["rows"] == ["RadialDegree"]        # its panel shows the options it has


def test_polar_surface_and_reform(gui_result):
    s = gui_result["steps"]["polar_surface_and_reform"]
    assert s["surface"] and s["reformed"]


def test_curvature_map(gui_result):
    s = gui_result["steps"]["continuity_and_curvature"]
    assert s["exists"] and s["maximum"] >= s["minimum"]


def test_screenshot_written(gui_result):
    s = gui_result["steps"]["screenshot"]
    assert s["size"] > 5000


def test_document_saves_and_reopens(gui_result):
    s = gui_result["steps"]["save_reopen"]
    assert s and all(s.values()), s
