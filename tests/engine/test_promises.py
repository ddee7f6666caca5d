"""promises.unmet: one entry per promise a report shows was not met, none otherwise."""
import pytest

from freecad_polarfill import promises
from freecad_polarfill.nurbs.tolerances import (PROMISE_G0_RTOL, PROMISE_G1_POLAR_DEG,
                                                PROMISE_G2_REL)


def _edge(name, g0=1e-12, g1=1e-6, g2=1e-6, mid=1e-6):
    return {"name": name, "g0_max": g0, "g1_max_deg": g1, "g2_max_rel": g2,
            "g2_mid80_max_rel": mid}


def _report(**kw):
    rep = {"size": 10.0, "edges": [_edge(0), _edge(1), _edge(2)],
           "corner_angles_deg": [1e-6, 2e-6, 1e-6], "pole_spread_rel": {1e-4: 1e-7},
           "min_weight": 1.0, "valid": True}
    rep.update(kw)
    return rep


NAMES = ["Edge1", "Edge12", "Edge2"]
CORNERS = ["Edge2 (Face3)/Edge1 (Face1)", "Edge1 (Face1)/Edge12 (Face2)",
           "Edge12 (Face2)/Edge2 (Face3)"]


def test_targets_per_method():
    polar = promises.targets("polar", 2)
    assert polar == {"g0_rel": PROMISE_G0_RTOL, "g1_deg": PROMISE_G1_POLAR_DEG,
                     "g2_rel": PROMISE_G2_REL, "pole_spread": 1e-3}
    assert promises.targets("polar", 1)["g2_rel"] is None
    coons = promises.targets("coons", 1, angular_tolerance=0.01)
    assert coons["g1_deg"] == 0.01 and coons["g2_rel"] is None and coons["pole_spread"] is None
    assert promises.targets("piegl", 1)["g1_deg"] == 0.1


@pytest.mark.parametrize("method", ["polar", "coons"])
def test_a_report_that_meets_everything_has_no_entry(method):
    t = promises.targets(method, 2 if method == "polar" else 1)
    assert promises.unmet(_report(), t, NAMES, CORNERS) == []
    assert promises.summary([]) == ""


def test_each_broken_promise_gives_one_entry_with_its_figures():
    t = promises.targets("polar", 2)
    edges = [_edge(0, g0=2e-6), _edge(1, g1=0.5, g2=3.0, mid=4e-4), _edge(2)]
    rep = _report(edges=edges, pole_spread_rel={1e-4: 0.02}, min_weight=-0.1, valid=False)
    got = promises.unmet(rep, t, NAMES, CORNERS)
    assert [(e["what"], e["where"]) for e in got] == [
        ("G0", "Edge1"), ("G1", "Edge12"), ("G2", "Edge12"), ("pole", "pole"),
        ("weight", "fill"), ("valid", "fill")]
    g0, g1, g2 = got[:3]
    assert g0["value"] == 2e-6 and g0["limit"] == pytest.approx(PROMISE_G0_RTOL * 10.0)
    assert g1["value"] == 0.5 and g1["limit"] == PROMISE_G1_POLAR_DEG
    assert "4e-04" in g2["text"] or "0.0004" in g2["text"]       # middle 80% figure given
    assert len(promises.summary(got).splitlines()) == 6


def test_a_creased_corner_is_named_and_blamed_only_on_its_own_edges():
    """Corner 1 lies between Edge1 and Edge12: G1 on those two edges is attributed to
    it; "Edge1" must not match "Edge12 (Face2)/Edge2 (Face3)" as a substring."""
    t = promises.targets("coons", 1)
    edges = [_edge(0, g1=8.7), _edge(1, g1=8.6), _edge(2, g1=0.3)]
    rep = _report(edges=edges, corner_angles_deg=[1e-6, 8.69, 1e-6])
    got = promises.unmet(rep, t, NAMES, CORNERS)
    assert got[0]["what"] == "corner" and got[0]["where"] == CORNERS[1]
    assert got[0]["value"] == 8.69 and "8.69 deg" in got[0]["text"]
    g1 = {e["where"]: e["text"] for e in got if e["what"] == "G1"}
    assert set(g1) == {"Edge1", "Edge12", "Edge2"}
    assert CORNERS[1] in g1["Edge1"] and CORNERS[1] in g1["Edge12"]
    assert "next to" not in g1["Edge2"]


def test_method_admissions_are_reported():
    t = promises.targets("coons", 1)
    rep = _report(twist_unmet=[{"corner": "Rim part 3/3 / Rim part 1/3", "deviation_deg": 38.7,
                                "limit_deg": 0.05, "stretch": 1e-3, "stretch_length": 1.2e-3}])
    (e,) = promises.unmet(rep, t)
    assert e["what"] == "twist" and e["value"] == 38.7 and "0.0012" in e["text"]
    tp = promises.targets("polar", 2)
    corners = [{"corner": 0, "sides": ("A", "B"), "curvature_mismatch_rel": 0.3, "blended": True},
               {"corner": 1, "sides": ("B", "A"), "curvature_mismatch_rel": 1e-12,
                "blended": False}]
    (e,) = promises.unmet(_report(corners=corners), tp)
    assert e["what"] == "G2 corner" and e["where"] == "A/B" and e["value"] == 0.3


def test_a_fold_is_reported_with_its_place():
    t = promises.targets("polar", 2)
    rep = _report(fold={"deg": 179.9, "face": 0, "uv": (0.7509, 0.9219)})
    (e,) = promises.unmet(rep, t, NAMES, CORNERS)
    assert e["what"] == "fold" and e["where"] == "face 1" and e["value"] == 179.9
    assert "0.7509" in e["text"] and "0.9219" in e["text"]
    assert promises.unmet(_report(fold={"deg": 3.0, "face": 0, "uv": (0.5, 0.5)}), t) == []
