"""Benchmark runner: PolarFill's methods beside Surface::Filling, same holes, same run.

Usage (Debian's interpreter; FreeCAD's lib folder is added to sys.path)::

    /usr/bin/python3 bench/run.py [--repeat 5] [--cases box_corner,sphere_4] [--out bench/RESULTS.md]

For every case of ``bench/cases.py`` and every method (polar, coons, piegl,
Surface::Filling with BoundaryOrder 1 = G1 and 3 = G2) it prints one row:
median time of ``--repeat`` runs, ratio to Surface::Filling G1, and the
metrics of ``api.continuity`` (the one yardstick).  With ``--out`` the printed
table is also written, verbatim, into RESULTS.md.
"""
import argparse
import os
import statistics
import sys
import time
import traceback

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))
sys.path.insert(0, HERE)
for lib in ("/usr/lib/freecad-python3/lib", "/usr/lib/freecad/lib"):
    if os.path.isdir(lib) and lib not in sys.path:
        sys.path.append(lib)

import FreeCAD  # noqa: E402
import Part  # noqa: E402

from freecad_polarfill import api  # noqa: E402

METHODS = ("polar", "coons", "piegl", "filling_g1", "filling_g2")
COLUMNS = ("case", "method", "ms", "ratio", "G0", "G1deg", "G2rel", "G2mid80", "pole",
           "truth", "minW", "ctrl", "valid", "fold")


def median_time(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def element_name(shape, sub, kind):
    items = shape.Edges if kind == "Edge" else shape.Faces
    for i, x in enumerate(items):
        if x.isSame(sub):
            return f"{kind}{i + 1}"
    raise LookupError(f"{kind} not found in the shape")


def run_filling(doc, feat, hole, order, repeat):
    """Surface::Filling on the same hole; returns (median seconds, faces)."""
    import Surface  # noqa: F401  (registers Surface::Filling)
    fill = doc.addObject("Surface::Filling", f"Filling{order}")
    fill.BoundaryEdges = [(feat, element_name(feat.Shape, e, "Edge")) for e, _ in hole]
    fill.BoundaryFaces = [element_name(feat.Shape, f, "Face") for _, f in hole]
    fill.BoundaryOrder = [order] * len(hole)

    def once():
        fill.touch()
        doc.recompute()
        return fill.Shape

    seconds, shape = median_time(once, repeat)
    if shape.isNull() or not shape.Faces:
        raise RuntimeError("Surface::Filling produced no face")
    return seconds, list(shape.Faces)


def pole_figure(report):
    """Pole spread at the rings 1e-2 / 1e-3 / 1e-4 (max over faces with a pole), or None."""
    rel = report.get("pole_spread_rel")
    if not rel:
        return None
    return "/".join(f"{rel[r]:.2g}" for r in sorted(rel, reverse=True))


def row_for(case, method, seconds, base, faces, report):
    ctrl = sum(f.Surface.NbUPoles * f.Surface.NbVPoles for f in faces
               if isinstance(f.Surface, Part.BSplineSurface))
    return dict(case=case, method=method, ms=1e3 * seconds,
                ratio=seconds / base if base else None,
                G0=report.get("g0_max"), G1deg=report.get("g1_max_deg"),
                G2rel=report.get("g2_max_rel"),
                G2mid80=max((e.get("g2_mid80_max_rel", 0) for e in report.get("edges", [])),
                            default=None),
                pole=pole_figure(report), truth=report.get("truth_max"),
                minW=report.get("min_weight"), ctrl=ctrl,
                valid=all(f.isValid() for f in faces),
                fold=(report.get("fold") or {}).get("deg"))


def fmt(v):
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "NO"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


def print_table(rows, stream=sys.stdout):
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    for r in rows:
        lines.append("| " + " | ".join(fmt(r.get(c)) for c in COLUMNS) + " |")
    text = "\n".join(lines)
    print(text, file=stream, flush=True)
    return text


def bench_case(name, shape, truth, repeat, rows, failures):
    doc = FreeCAD.newDocument("bench_" + name)
    feat = doc.addObject("Part::Feature", "Holed")
    feat.Shape = shape
    doc.recompute()
    holes = api.find_holes(feat.Shape)
    if len(holes) != 1:
        failures.append(f"{name}: {len(holes)} holes found")
        return
    hole = holes[0]
    results = {}
    for order, key in ((1, "filling_g1"), (3, "filling_g2")):
        try:
            results[key] = run_filling(doc, feat, hole, order, repeat)
        except Exception as exc:
            failures.append(f"{name} {key}: {exc}")
    base = results.get("filling_g1", (None,))[0]
    for method in ("polar", "coons", "piegl"):
        try:
            seconds, r = median_time(lambda: api.fill_hole(hole, method=method), repeat)
            results[method] = (seconds, r.faces)
        except Exception as exc:
            failures.append(f"{name} {method}: {type(exc).__name__}: {exc}")
            if os.environ.get("BENCH_TRACE"):
                traceback.print_exc()
    for method in METHODS:
        if method in results:
            seconds, faces = results[method]
            report = api.continuity(faces, hole, truth=truth)
            rows.append(row_for(name, method, seconds, base, faces, report))
    FreeCAD.closeDocument(doc.Name)


def main(argv=None):
    import cases as bench_cases
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--cases", default="")
    ap.add_argument("--out", default="")
    args = ap.parse_args(argv)
    wanted = set(filter(None, args.cases.split(",")))
    rows, failures = [], []
    for case in bench_cases.all_cases():
        name, shape, truth = case[0], case[1], case[3] if len(case) > 3 else None
        if wanted and name not in wanted:
            continue
        print(f"# {name} ...", file=sys.stderr, flush=True)
        bench_case(name, shape, truth, args.repeat, rows, failures)
    print(f"FreeCAD {'.'.join(FreeCAD.Version()[:3])}, median of {args.repeat} runs, "
          f"ms = milliseconds per fill, ratio = time / Surface::Filling G1\n")
    text = print_table(rows)
    if failures:
        print("\nFailures:\n" + "\n".join("- " + f for f in failures))
    if args.out:
        with open(args.out, "w") as fh:
            fh.write("# Benchmark results\n\nPrinted by `make bench` (`bench/run.py`) in one run on "
                     f"{time.strftime('%Y-%m-%d')}; do not edit by hand.\n\n")
            fh.write(f"Median of {args.repeat} runs; ratio = time / Surface::Filling G1 "
                     "(BoundaryOrder 1) on the same hole in the same run. Metrics from "
                     "`api.continuity` (DESIGN.md); fold = largest turn (degrees) of a fill's "
                     "normal between neighbouring interior samples (near 180 where a face "
                     "folds).\n\n")
            fh.write(text + "\n")
            if failures:
                fh.write("\nFailures:\n\n" + "\n".join("- " + f for f in failures) + "\n")
    if args.out:  # pictures beside RESULTS.md (skipped without matplotlib)
        import charts
        charts.make_charts(os.path.join(HERE, "img"), results_md=args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
