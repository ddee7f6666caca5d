"""Layering: engine modules never import FreeCAD, even when it is importable.

Every module under freecad_polarfill/nurbs/ and freecad_polarfill/methods/,
plus hole.py, analysis.py, errors.py and promises.py, is imported in a fresh interpreter
that *can* import FreeCAD; afterwards no FreeCAD module may be loaded.
"""
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PKG = os.path.join(ROOT, "freecad_polarfill")
FREECAD_LIB = "/usr/lib/freecad-python3/lib"
FORBIDDEN = ("FreeCAD", "FreeCADGui", "Part", "PySide", "PySide2")


def engine_modules():
    """Dotted names of all engine modules (list of str, at least the kernel's)."""
    names = ["freecad_polarfill", "freecad_polarfill.errors", "freecad_polarfill.hole",
             "freecad_polarfill.promises"]
    if os.path.exists(os.path.join(PKG, "analysis.py")):
        names.append("freecad_polarfill.analysis")
    for sub in ("nurbs", "methods"):
        for folder, _, files in os.walk(os.path.join(PKG, sub)):
            rel = os.path.relpath(folder, ROOT).replace(os.sep, ".")
            names += [rel if f == "__init__.py" else f"{rel}.{f[:-3]}"
                      for f in sorted(files) if f.endswith(".py")]
    return names


def test_engine_modules_do_not_import_freecad():
    names = engine_modules()
    assert "freecad_polarfill.nurbs.curve" in names
    code = (
        "import importlib, json, sys\n"
        f"sys.path.insert(0, {ROOT!r}); sys.path.append({FREECAD_LIB!r})\n"
        f"for n in {names!r}: importlib.import_module(n)\n"
        f"print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in {FORBIDDEN!r})))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, env=env, cwd=ROOT)
    assert proc.returncode == 0, f"importing engine modules failed:\n{proc.stderr[-3000:]}"
    loaded = json.loads(proc.stdout.strip().splitlines()[-1])
    assert loaded == [], f"engine modules pulled in {loaded}; move that code to freecad_polarfill/freecad/"
