"""Benchmark runner: PolarFill's methods beside Surface::Filling, same holes, same run.

Usage (Debian's interpreter; FreeCAD's lib folder is added to sys.path)::

    /usr/bin/python3 bench/run.py [--repeat 11] [--cases box_corner,sphere_4] [--out bench/RESULTS.md]

For every case of ``bench/cases.py`` and every method (polar, coons, piegl,
Surface::Filling with BoundaryOrder 1 = G1 and 3 = G2) it prints one row:
median time of ``--repeat`` runs (all methods timed round-robin in one loop,
see ``interleaved_times``), ratio to Surface::Filling G1, and the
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


def interleaved_times(fns, repeat):
    """Median seconds of every callable, timed round-robin in one loop.

    Each callable runs once untimed (warm-up), then ``repeat`` rounds call
    every callable once, in the same order, so that all methods see the same
    machine load (a loaded 2-core machine drifts by up to 2x within a
    minute; timing the methods one after the other would put that drift into
    the ratios).  A callable that raises is dropped and its exception returned.

    Parameters
    ----------
    fns : dict of str -> callable
    repeat : int

    Returns
    -------
    medians : dict of str -> float
    outputs : dict of str -> object (last return value)
    errors : dict of str -> Exception
    """
    times, outputs, errors = {k: [] for k in fns}, {}, {}
    for rnd in range(repeat + 1):
        for key, fn in fns.items():
            if key in errors:
                continue
            try:
                t0 = time.perf_counter()
                outputs[key] = fn()
                dt = time.perf_counter() - t0
            except Exception as exc:  # reported as a failure row by the caller
                errors[key] = exc
                continue
            if rnd:
                times[key].append(dt)
    medians = {k: statistics.median(v) for k, v in times.items() if k not in errors}
    return medians, outputs, errors


def element_name(shape, sub, kind):
    items = shape.Edges if kind == "Edge" else shape.Faces
    for i, x in enumerate(items):
        if x.isSame(sub):
            return f"{kind}{i + 1}"
    raise LookupError(f"{kind} not found in the shape")


def filling_callable(doc, feat, hole, order):
    """A callable that recomputes a Surface::Filling on the same hole and
    returns its shape (the object is added once)."""
    import Surface  # noqa: F401  (registers Surface::Filling)
    fill = doc.addObject("Surface::Filling", f"Filling{order}")
    fill.BoundaryEdges = [(feat, element_name(feat.Shape, e, "Edge")) for e, _ in hole]
    fill.BoundaryFaces = [element_name(feat.Shape, f, "Face") for _, f in hole]
    fill.BoundaryOrder = [order] * len(hole)

    def once():
        fill.touch()
        doc.recompute()
        shape = fill.Shape
        if shape.isNull() or not shape.Faces:
            raise RuntimeError("Surface::Filling produced no face")
        return shape

    return once


def run_filling(doc, feat, hole, order, repeat):
    """Surface::Filling on the same hole alone; returns (median seconds, faces)."""
    medians, outputs, errors = interleaved_times(
        {"filling": filling_callable(doc, feat, hole, order)}, repeat)
    if errors:
        raise errors["filling"]
    return medians["filling"], list(outputs["filling"].Faces)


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
    fns = {"filling_g1": filling_callable(doc, feat, hole, 1),
           "filling_g2": filling_callable(doc, feat, hole, 3)}
    for method in ("polar", "coons", "piegl"):
        fns[method] = (lambda m: lambda: api.fill_hole(hole, method=m))(method)
    medians, outputs, errors = interleaved_times(fns, repeat)
    for key, exc in errors.items():
        failures.append(f"{name} {key}: {type(exc).__name__}: {exc}")
        if os.environ.get("BENCH_TRACE"):
            traceback.print_exception(exc)
    base = medians.get("filling_g1")
    for method in METHODS:
        if method in medians:
            out = outputs[method]
            faces = list(out.Faces) if method.startswith("filling") else out.faces
            report = api.continuity(faces, hole, truth=truth)
            rows.append(row_for(name, method, medians[method], base, faces, report))
    FreeCAD.closeDocument(doc.Name)


def main(argv=None):
    import cases as bench_cases
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=11)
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
          f"timed round-robin, ms = milliseconds per fill, ratio = time / Surface::Filling G1\n")
    text = print_table(rows)
    if failures:
        print("\nFailures:\n" + "\n".join("- " + f for f in failures))
    if args.out:
        with open(args.out, "w") as fh:
            fh.write("# Benchmark results\n\nPrinted by `make bench` (`bench/run.py`) in one run on "
                     f"{time.strftime('%Y-%m-%d')}; do not edit by hand.\n\n")
            fh.write(f"Median of {args.repeat} runs; ratio = time / Surface::Filling G1 "
                     "(BoundaryOrder 1) on the same hole in the same run, every method timed "
                     "round-robin in one loop after one untimed warm-up call. Metrics from "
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
