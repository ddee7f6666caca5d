"""Time the extraction of boundary jets (freecad/jets.py: engine_hole).

Usage::

    /usr/bin/python3 bench/bench_jets.py [--repeat 7] [--wall] [--against CHECKOUT]

Cases (built in code, tests/freecad/_hole_shapes.py): a hexagonal prism's top
face replaced (6 planar neighbours, exact jets), the filleted box corner
(3 cylinders, exact rational jets), a hexagonal hole in a sphere and in a
B-spline surface (plane-section / boolean edges, fitted jets), and the 4-sided
hole in the rational ellipsoid of bench/cases.py (fitted jets crossing its C^1
equator, geodesic E).  Prints the median CPU time (``time.process_time``;
``--wall``: wall time) of ``--repeat`` runs of ``engine_hole`` (ordering,
orienting and jets; G2, default fit tolerance; ``--continuity 1``: the G1 jets of
the Coons fill), split into ordering and jets,
with the fit's refinement rounds and the samples it evaluated.

``--stages`` prints, per case, the least time of each stage of ``engine_hole`` over
the runs (ordering, iso-line test, sampler setup with the knot-line crossings located
on the pcurves (early), its follow check and the crossings' foot points, first grids,
sampling, fit, refinement, curves; a stage includes the ones it calls) and of the whole.

``--holes`` adds the fitted holes of bench/cases.py (saddle, ellipsoid, bumpy, the
sphere n-gons, the conic hole ...) to the cases.

``--against CHECKOUT`` (e.g. ``git worktree add /tmp/head HEAD``) times that
checkout's ``engine_hole`` and this one's on the same shapes instead, run by
run alternately (both packages imported from copies, so neither is favoured),
so that both see the same machine load (the shared machine's speed changes by
2x within minutes), and prints both medians and their ratio, then both minima
(the run least disturbed by other processes) and theirs.
"""
import argparse
import importlib
import os
import shutil
import statistics
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "tests", "freecad"))
if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402

import FreeCAD  # noqa: E402,F401  (before Part, or Part crashes)
import Part  # noqa: E402

import _hole_shapes as hs  # noqa: E402
from bench import cases  # noqa: E402
from freecad_polarfill.freecad import holes, jet_fit, jet_sample, jets  # noqa: E402
from freecad_polarfill.blas import single_threaded  # noqa: E402


def hex_prism_top(h=holes):
    prism = hs.polygon_prism(6, 3.0, 0.0, 2.0)
    top = [f"Face{k + 1}" for k, f in enumerate(prism.Faces)
           if abs(f.CenterOfMass.z - 2.0) < 1e-9][0]
    return h.hole_from_face(prism, top)


#: name -> function (holes module) -> the case's hole, found by that module.
CASES = {
    "hex_prism_top (6 planes, exact)": hex_prism_top,
    "fillet_corner (3 cylinders, exact)":
        lambda h=holes: h.find_holes(hs.fillet_corner_shell())[0],
    "sphere_hexagon (fitted)": lambda h=holes: h.find_holes(hs.sphere_ngon_shell(6))[0],
    "bspline_hexagon (fitted)": lambda h=holes: [p for p in h.find_holes(hs.bspline_ngon_shell(6))
                                                 if len(p) >= 6][0],
    "ellipsoid_hole (fitted, C1 equator)":
        lambda h=holes: h.find_holes(cases.ellipsoid_hole().shape)[0],
}


#: The clock of the timings: CPU time of this process (the machine is shared, and
#: wall time counts the other processes' turns), or wall time with --wall.
CLOCK = time.process_time
#: The jets' continuity (--continuity): 2 (C, D, E: the polar cap's) or 1 (C, D: Coons').
CONTINUITY = 2


def _median_ms(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = CLOCK()
        out = fn()
        times.append(CLOCK() - t0)
    return 1e3 * statistics.median(times), out


def _package_copy(checkout, alias, tmp):
    """The ``freecad_polarfill`` package of a checkout, imported as ``alias`` from a copy in
    ``tmp`` (its imports are relative): its (holes, jets) modules."""
    src = os.path.join(os.path.abspath(checkout), "freecad_polarfill")
    if not os.path.isfile(os.path.join(src, "freecad", "jets.py")):
        sys.exit(f"--against: {checkout} has no freecad_polarfill/freecad/jets.py")
    shutil.copytree(src, os.path.join(tmp, alias), ignore=shutil.ignore_patterns("__pycache__"))
    return (importlib.import_module(f"{alias}.freecad.holes"),
            importlib.import_module(f"{alias}.freecad.jets"))


def _interleaved(name, packages, repeat):
    """Median ms of engine_hole of the two packages ((holes, jets) each) on the case,
    alternating run by run (each package finds its own hole: same shapes, same caches)."""
    runs = [[], []]
    pairs = [CASES[name](h) for h, _ in packages]
    with single_threaded():
        for (_, j), p in zip(packages, pairs):
            j.engine_hole(p, continuity=CONTINUITY)       # warm-up
        for r in range(repeat):
            for w in ((0, 1) if r % 2 else (1, 0)):
                t0 = CLOCK()
                packages[w][1].engine_hole(pairs[w], continuity=CONTINUITY)
                runs[w].append(CLOCK() - t0)
    return [1e3 * statistics.median(t) for t in runs] + [1e3 * min(t) for t in runs]


def _against(checkout, repeat):
    """The --against table: this checkout and the other one, both imported from copies
    (so that neither has an advantage from being the package imported first)."""
    tmp = tempfile.mkdtemp(prefix="bench_jets_")
    sys.path.insert(0, tmp)
    try:
        packages = [_package_copy(os.path.dirname(HERE), "polarfill_this", tmp),
                    _package_copy(checkout, "polarfill_against", tmp)]
        print(f"{'case':38s} {'sides':>5s} {'this ms':>8s} {'other ms':>9s} {'ratio':>6s}"
              f" {'this min':>9s} {'other min':>9s} {'ratio':>6s}")
        for name, make in CASES.items():
            this, that, this_min, that_min = _interleaved(name, packages, repeat)
            print(f"{name:38s} {len(make()):5d} {this:8.2f} {that:9.2f} {this / that:6.2f}"
                  f" {this_min:9.2f} {that_min:9.2f} {this_min / that_min:6.2f}")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _rounds_and_samples(pairs):
    """Fit rounds and evaluated samples of one (untimed) engine_hole run: the sampling
    calls of jets._fit_sides and the parameters they were given."""
    calls, real = [], jets._sample_sides
    jets._sample_sides = lambda sms, xs: calls.append(sum(x.size for x in xs)) or real(sms, xs)
    try:
        jets.engine_hole(pairs, continuity=CONTINUITY)
    finally:
        jets._sample_sides = real
    return len(calls), sum(calls)


#: The stages of engine_hole timed by --stages: (label, module, function name).  A stage's
#: time includes the stages it calls (setup includes follow check and crossings).
STAGES = [("order", jets, "order_hole"), ("exact", jets, "_try_exact"),
          ("setup", jets, "setup_samplers"), ("early", jet_sample, "_locate_early"),
          ("follow", jet_sample, "_decide_follow"), ("crossings", jet_sample, "_crossings"),
          ("grids", jets, "_first_grids"), ("sampling", jets, "_sample_sides"),
          ("fit", jet_fit._Batch, "fit"), ("refine", jets, "_refine_side"),
          ("curves", jets, "_fitted_curves")]


def _stages(pairs, repeat):
    """Per-stage minima (ms) over ``repeat`` runs of engine_hole (each stage's time summed
    over one run, then the least over the runs: the run least disturbed by other
    processes), by wrapping the STAGES functions for the duration."""
    acc, saved = {}, []
    for label, owner, fname in STAGES:
        real = owner.__dict__[fname]

        def timed(*a, _real=real, _label=label, **k):
            t0 = CLOCK()
            try:
                return _real(*a, **k)
            finally:
                acc[_label] = acc.get(_label, 0.0) + CLOCK() - t0
        saved.append((owner, fname, real))
        setattr(owner, fname, timed)
    best = {label: float("inf") for label, _, _ in STAGES + [("total", None, None)]}
    try:
        with single_threaded():
            for _ in range(repeat):
                acc.clear()
                t0 = CLOCK()
                jets.engine_hole(pairs, continuity=CONTINUITY)
                acc["total"] = CLOCK() - t0
                for label in best:
                    best[label] = min(best[label], acc.get(label, 0.0))
    finally:
        for owner, fname, real in saved:
            setattr(owner, fname, real)
    return {label: 1e3 * v for label, v in best.items()}


def _stage_table(repeat):
    labels = [label for label, _, _ in STAGES] + ["total"]
    print(f"{'case (min ms per stage)':38s}" + "".join(f" {lb:>9s}" for lb in labels))
    for name, make in CASES.items():
        got = _stages(make(), repeat)
        print(f"{name:38s}" + "".join(f" {got[lb]:9.2f}" for lb in labels))


def _add_bench_holes():
    """Add the holes of bench/cases.py that have a fitted side to CASES (each found by the
    holes module it is given, like the others)."""
    for case in cases.all_cases():
        pairs = holes.find_holes(case.shape)[0]
        if all(jets._try_exact(p, 2, {}, p.pcurve()) is not None for p in holes.order_hole(pairs)):
            continue
        CASES[f"{case.name} (bench)"] = lambda h=holes, shape=case.shape: h.find_holes(shape)[0]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--wall", action="store_true", help="wall time instead of process CPU time")
    ap.add_argument("--against", metavar="CHECKOUT",
                    help="also time this other checkout's jets, interleaved with these")
    ap.add_argument("--stages", action="store_true",
                    help="per-stage minima of engine_hole (follow check, crossings, ...)")
    ap.add_argument("--continuity", type=int, choices=(1, 2), default=2,
                    help="jets for G2 (C, D, E; the default) or G1 (C, D: the Coons fill)")
    ap.add_argument("--holes", action="store_true",
                    help="also the holes of bench/cases.py with fitted sides")
    args = ap.parse_args()
    if args.holes:
        _add_bench_holes()
    global CLOCK, CONTINUITY
    CLOCK = time.perf_counter if args.wall else time.process_time
    CONTINUITY = args.continuity
    if args.against:
        _against(args.against, args.repeat)
        return
    if args.stages:
        _stage_table(args.repeat)
        return
    print(f"{'case':38s} {'sides':>5s} {'order ms':>9s} {'jets ms':>8s} {'total ms':>9s}"
          f" {'exact':>6s} {'max fit err':>12s} {'rounds':>6s} {'samples':>7s}")
    for name, make in CASES.items():
        pairs = make()
        t_order, ordered = _median_ms(lambda: holes.order_hole(pairs), args.repeat)
        with single_threaded():       # as api.fill_hole runs it (BLAS threads inflate CPU time)
            t_total, hole = _median_ms(lambda: jets.engine_hole(pairs, continuity=CONTINUITY),
                                        args.repeat)
        exact = sum(s.exact for s in hole.sides)
        err = max(float(np.max(s.fit_error)) for s in hole.sides)
        rounds, samples = _rounds_and_samples(pairs)
        print(f"{name:38s} {hole.n:5d} {t_order:9.2f} {t_total - t_order:8.2f} {t_total:9.2f}"
              f" {exact:3d}/{hole.n:<2d} {err:12.2e} {rounds:6d} {samples:7d}")


if __name__ == "__main__":
    main()
