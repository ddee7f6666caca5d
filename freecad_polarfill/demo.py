"""PolarFill demo: the benchmark holes, their sides, and both fills, headless.

Run ``make demo``, or ``/usr/bin/python3 -m freecad_polarfill.demo`` from the
checkout (options: ``--cases box_corner,sphere_5gon``, ``--methods polar``,
``--out out/demo.FCStd``).  For every case of ``bench/cases.py`` it prints the
hole's sides (edge type, length, neighbour face, interior corner angle), fills
the hole with ``method="polar"`` and ``method="coons"`` through
:func:`freecad_polarfill.api.fill_hole` (a failing case prints its error and
the demo goes on), prints one continuity table, and saves the shapes and the
fills as ``Part::Feature`` objects in an FCStd file.
"""
import argparse
import importlib.util
import math
import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
for _lib in ("/usr/lib/freecad-python3/lib", "/usr/lib/freecad/lib"):
    if os.path.isdir(_lib) and _lib not in sys.path:
        sys.path.append(_lib)
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

import FreeCAD  # noqa: E402
import Part  # noqa: E402

METHODS = ("polar", "coons")
COLUMNS = ("case", "method", "sides", "g0_max", "g1_max_deg", "g2_max_rel", "min_weight",
           "seconds", "status")


def load_cases():
    """The module bench/cases.py of this checkout."""
    path = os.path.join(ROOT, "bench", "cases.py")
    spec = importlib.util.spec_from_file_location("polarfill_bench_cases", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _api():
    """freecad_polarfill.api, or None when it cannot be imported."""
    try:
        from freecad_polarfill import api
        return api
    except Exception as exc:  # the demo still shows the holes
        print(f"(freecad_polarfill.api not usable: {type(exc).__name__}: {exc})")
        return None


def find_hole(shape, cases, api):
    """The hole of ``shape``: list of (Part.Edge, Part.Face).

    Uses ``api.find_holes`` when available, else the free-edge loop of
    ``bench/cases.py`` with each edge's one face.
    """
    if api is not None:
        holes = api.find_holes(shape)
        if len(holes) != 1:
            raise RuntimeError(f"find_holes found {len(holes)} holes, expected 1")
        return list(holes[0])
    loop = cases.free_loops(shape)[0]
    return [(e, shape.ancestorsOfType(e, Part.Face)[0]) for e in loop]


def _face_name(shape, face):
    for i, f in enumerate(shape.Faces):
        if f.isSame(face):
            return f"Face{i + 1}"
    return "?"


def describe_hole(name, shape, pairs, cases):
    """Print the hole's sides: index, edge type, length, neighbour, corner angle."""
    edges = [e for e, _ in pairs]
    wire = Part.Wire(edges)
    ordered = wire.OrderedEdges
    angles = cases.corner_angles(edges)
    print(f"\n{name}: {len(ordered)} side(s), perimeter {wire.Length:.4g}")
    print(f"  {'side':>4}  {'edge type':<13} {'length':>9}  {'neighbour':<9} {'end corner':>10}")
    for k, e in enumerate(ordered):
        nb = next((_face_name(shape, f) for x, f in pairs if x.isSame(e)), "?")
        print(f"  {k:>4}  {cases.edge_kind(e):<13} {e.Length:>9.4f}  {nb:<9} {angles[k]:>9.2f}°")


def _fmt(value):
    if value is None:
        return "-"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return f"{value:.3g}" if abs(value) >= 1e-3 or value == 0 else f"{value:.2e}"
    return str(value)


def fill_case(api, pairs, method):
    """Fill one hole; returns (FillResult or None, row dict of the table)."""
    row = dict(method=method)
    t0 = time.perf_counter()
    try:
        result = api.fill_hole(pairs, method=method)
    except Exception as exc:  # report and go on: the demo never crashes
        msg = str(exc).splitlines()[0] if str(exc) else ""
        row.update(seconds=time.perf_counter() - t0, status=f"{type(exc).__name__}: {msg}"[:90])
        return None, row
    rep = result.report
    row.update({k: rep.get(k) for k in ("g0_max", "g1_max_deg", "g2_max_rel", "min_weight")})
    row.update(seconds=rep.get("seconds", time.perf_counter() - t0), status="ok")
    return result, row


def print_table(rows):
    """Print ``rows`` (dicts keyed by COLUMNS) as an aligned text table."""
    cells = [[_fmt(r.get(c)) for c in COLUMNS] for r in rows]
    widths = [max([len(c)] + [len(line[i]) for line in cells]) for i, c in enumerate(COLUMNS)]
    last = len(COLUMNS) - 1
    fmt_row = lambda vals: "  ".join(  # noqa: E731
        v if i == last else v.ljust(w) if i in (0, 1) else v.rjust(w)
        for i, (v, w) in enumerate(zip(vals, widths)))
    print(fmt_row(COLUMNS))
    print("  ".join("-" * w for w in widths[:last] + [len(COLUMNS[last])]))
    for line in cells:
        print(fmt_row(line))


def save_document(path, shapes):
    """Save ``shapes`` (list of (name, Part.Shape)) as Part::Feature objects in ``path``."""
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    doc = FreeCAD.newDocument("PolarFillDemo")
    try:
        for name, shape in shapes:
            obj = doc.addObject("Part::Feature", name)
            obj.Shape = shape
        doc.recompute()
        doc.saveAs(os.path.abspath(path))
    finally:
        FreeCAD.closeDocument(doc.Name)
    return os.path.abspath(path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="", help="comma-separated case names (default: all)")
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument("--out", default=os.path.join("out", "demo.FCStd"))
    args = ap.parse_args(argv)
    cases = load_cases()
    api = _api()
    can_fill = api is not None and hasattr(api, "fill_hole")
    wanted = set(filter(None, args.cases.split(",")))
    methods = [m for m in args.methods.split(",") if m]
    rows, shapes = [], []
    for case in cases.all_cases():
        if wanted and case.name not in wanted:
            continue
        shapes.append((case.name, case.shape))
        try:
            pairs = find_hole(case.shape, cases, api)
            describe_hole(case.name, case.shape, pairs, cases)
        except Exception as exc:
            print(f"\n{case.name}: cannot find its hole: {type(exc).__name__}: {exc}")
            rows.append(dict(case=case.name, status=f"no hole: {exc}"[:90]))
            continue
        for method in methods if can_fill else []:
            result, row = fill_case(api, pairs, method)
            row.update(case=case.name, sides=len(pairs))
            rows.append(row)
            if result is not None:
                shapes.append((f"{case.name}_{method}", Part.Compound(result.faces)))
    print("\nContinuity (g0 = max gap, g1 = max normal angle in degrees, g2 = relative "
          "normal-curvature error, seconds = fill_hole time)\n")
    if can_fill:
        print_table(rows)
    else:
        print("freecad_polarfill.api.fill_hole is not available: no fills")
    try:
        print(f"\nsaved {save_document(args.out, shapes)}")
    except Exception as exc:
        print(f"\ncould not save {args.out}: {type(exc).__name__}: {exc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
