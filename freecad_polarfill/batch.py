"""Batch mode: fill every hole of the shapes in an FCStd or STEP file.

Usage::

    /usr/bin/python3 -m freecad_polarfill.batch input.FCStd|input.step \\
        [--method polar|coons|piegl] [--continuity 2] [--out out/] [--no-step]

or inside FreeCAD / ``freecadcmd``::

    freecadcmd -c "from freecad_polarfill import batch; batch.main(['in.FCStd', '--out', 'out'])"

Every shape (each ``Part::Feature`` of an FCStd that no other feature uses;
the whole shape of a STEP file) is searched with :func:`api.find_holes`; each
hole is filled with :func:`api.fill_hole`, progress printed one line per hole.
Written into ``--out`` (created if needed), for an input ``name.ext``:

* ``name_filled.FCStd``: each source shape and, per filled hole, a
  ``Part::Feature`` with the fill faces;
* ``name_filled.step``: the same shapes as one compound (unless ``--no-step``);
* ``name_report.json``: per hole the source, edge count, method, seconds,
  G0 / G1 / G2 / pole / weight figures (``api.continuity``), validity,
  or the error message;
* ``name_report.txt``: the same as a table (also printed at the end).

Exit status: 0 when every hole was filled, 1 when some failed, 2 when the
input cannot be read.  A failing hole never stops the batch.
"""
import argparse
import json
import os
import sys
import time

_FREECAD_LIBS = ("/usr/lib/freecad-python3/lib", "/usr/lib/freecad/lib")


def _import_freecad():
    """Import FreeCAD and Part, adding Debian's FreeCAD lib folder to sys.path if needed."""
    try:
        import FreeCAD  # noqa: F401
    except ImportError:
        for lib in _FREECAD_LIBS:
            if os.path.isdir(lib) and lib not in sys.path:
                sys.path.append(lib)
    import FreeCAD
    import Part
    return FreeCAD, Part


#: report keys copied into each hole's summary (all from api.fill_hole's report)
SUMMARY_KEYS = ("g0_max", "g1_max_deg", "g2_max_rel", "g2_mid80_max_rel", "pole_spread_rel",
                "min_weight", "valid", "seconds", "corner_mismatch_max")


def jsonable(x):
    """``x`` with numpy arrays/scalars, tuples and non-str keys made JSON-serialisable."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if hasattr(x, "tolist"):
        return jsonable(x.tolist())
    if isinstance(x, float) and x != x:
        return None
    if isinstance(x, (str, int, float, bool)) or x is None:
        return x
    return str(x)


def load_shapes(path):
    """(label, Part.Shape) pairs of an FCStd or STEP file.

    Raises
    ------
    PolarFillError
        If the file is missing or not .FCStd / .step / .stp.
    """
    from .errors import PolarFillError
    FreeCAD, Part = _import_freecad()
    if not os.path.isfile(path):
        raise PolarFillError(f"input file {path!r} does not exist; give an .FCStd or .step file")
    ext = os.path.splitext(path)[1].lower()
    if ext in (".step", ".stp"):
        shape = Part.Shape()
        shape.read(path)
        return [(os.path.splitext(os.path.basename(path))[0], shape)]
    if ext != ".fcstd":
        raise PolarFillError(f"input {path!r}: unsupported extension {ext!r}; use .FCStd, "
                             ".step or .stp")
    doc = FreeCAD.openDocument(path)
    try:
        feats = [o for o in doc.Objects if o.isDerivedFrom("Part::Feature")
                 and not o.Shape.isNull() and o.Shape.Faces]
        used = {id(o) for f in feats for o in f.OutList}
        return [(f.Label, f.Shape.copy()) for f in feats if id(f) not in used]
    finally:
        FreeCAD.closeDocument(doc.Name)


def fill_all(shapes, method="polar", continuity=2, samples=101, log=print):
    """Fill every hole of every shape; a failure is recorded, never raised.

    Returns
    -------
    list of dict
        One per hole: ``source``, ``hole``, ``edges``, ``method``, ``ok``,
        ``error``, ``faces`` (list of Part.Face, [] on failure), ``summary``,
        ``report`` (the full fill report).
    """
    _import_freecad()
    from . import api
    from .errors import PolarFillError
    found = []
    for label, shape in shapes:
        try:
            holes = api.find_holes(shape)
        except PolarFillError as exc:
            log(f"{label}: cannot search holes: {exc}")
            continue
        log(f"{label}: {len(holes)} hole(s)")
        found += [(label, k, h) for k, h in enumerate(holes)]
    results = []
    for i, (label, k, hole) in enumerate(found):
        entry = dict(source=label, hole=k, edges=len(hole), method=method, ok=False, error="",
                     faces=[], summary={}, report={})
        t0 = time.perf_counter()
        try:
            r = api.fill_hole(hole, method=method, continuity=continuity, samples=samples)
            entry.update(ok=True, faces=list(r.faces), report=r.report,
                         summary={key: r.report.get(key) for key in SUMMARY_KEYS})
            state = (f"ok {time.perf_counter() - t0:.2f} s, G1 {r.report.get('g1_max_deg'):.3g} deg,"
                     f" G2 {r.report.get('g2_max_rel'):.3g}")
        except PolarFillError as exc:
            entry["error"] = str(exc)
            state = f"FAILED: {exc}"
        log(f"[{i + 1}/{len(found)}] {label} hole {k} ({len(hole)} edges): {state}")
        results.append(entry)
    return results


def write_outputs(shapes, results, out_dir, stem, step=True):
    """Write the FCStd, STEP, JSON and text outputs; returns their paths (dict)."""
    FreeCAD, Part = _import_freecad()
    os.makedirs(out_dir, exist_ok=True)
    paths = {"fcstd": os.path.join(out_dir, f"{stem}_filled.FCStd"),
             "json": os.path.join(out_dir, f"{stem}_report.json"),
             "txt": os.path.join(out_dir, f"{stem}_report.txt")}
    doc = FreeCAD.newDocument("PolarFillBatch")
    try:
        for label, shape in shapes:
            obj = doc.addObject("Part::Feature", "Source")
            obj.Label, obj.Shape = label, shape
        for r in results:
            if r["ok"]:
                obj = doc.addObject("Part::Feature", "Fill")
                obj.Label = f"{r['source']}_fill{r['hole']}_{r['method']}"
                obj.Shape = Part.Compound(r["faces"])
        doc.recompute()
        doc.saveAs(paths["fcstd"])
    finally:
        FreeCAD.closeDocument(doc.Name)
    if step:
        paths["step"] = os.path.join(out_dir, f"{stem}_filled.step")
        parts = [s for _, s in shapes] + [f for r in results for f in r["faces"]]
        Part.Compound(parts).exportStep(paths["step"])
    data = [dict({k: r[k] for k in ("source", "hole", "edges", "method", "ok", "error")},
                 faces=len(r["faces"]), summary=r["summary"], report=r["report"])
            for r in results]
    with open(paths["json"], "w") as fh:
        json.dump(jsonable(data), fh, indent=1)
    with open(paths["txt"], "w") as fh:
        fh.write(text_report(results) + "\n")
    return paths


def _fmt(v):
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "NO"
    return f"{v:.3g}" if isinstance(v, float) else str(v)


def text_report(results):
    """A markdown table: one row per hole."""
    cols = ("source", "hole", "edges", "method", "ok", "seconds", "g0_max", "g1_max_deg",
            "g2_max_rel", "min_weight", "valid")
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in results:
        vals = [r["source"], r["hole"], r["edges"], r["method"], r["ok"]] + \
            [r["summary"].get(c) for c in cols[5:]]
        lines.append("| " + " | ".join(_fmt(v) for v in vals) + " |")
    errors = [f"- {r['source']} hole {r['hole']}: {r['error']}" for r in results if not r["ok"]]
    return "\n".join(lines + ([""] + errors if errors else []))


def main(argv=None):
    """Command-line entry point; returns the exit status (see the module docstring)."""
    from .errors import PolarFillError
    ap = argparse.ArgumentParser(prog="python -m freecad_polarfill.batch",
                                 description="Fill every hole of an FCStd or STEP file.")
    ap.add_argument("input")
    ap.add_argument("--method", default="polar", choices=("polar", "coons", "piegl"))
    ap.add_argument("--continuity", type=int, default=2, choices=(1, 2))
    ap.add_argument("--samples", type=int, default=101, help="samples per edge for the metrics")
    ap.add_argument("--out", default="out")
    ap.add_argument("--no-step", action="store_true", help="do not write the STEP file")
    args = ap.parse_args(argv)
    try:
        shapes = load_shapes(args.input)
    except PolarFillError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    log = lambda msg: print(msg, flush=True)  # noqa: E731
    log(f"{args.input}: {len(shapes)} shape(s), method {args.method}")
    results = fill_all(shapes, args.method, args.continuity, args.samples, log)
    stem = os.path.splitext(os.path.basename(args.input))[0]
    paths = write_outputs(shapes, results, args.out, stem, step=not args.no_step)
    log(text_report(results))
    for kind, p in paths.items():
        log(f"wrote {kind}: {p}")
    return 0 if all(r["ok"] for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
