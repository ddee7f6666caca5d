"""Plain-text form of a fill report (the "Continuity report" command, macros).

No GUI imports, so it is tested headless.
"""


def format_report(label, rep):
    """Per-edge table of a report dict, as plain text."""
    lines = [f"{label}: G0 {rep.get('g0_max', float('nan')):.3g}, "
             f"G1 {rep.get('g1_max_deg', float('nan')):.3g} deg, "
             f"G2 {rep.get('g2_max_rel', float('nan')):.3g}",
             f"{'edge':<14}{'G0':>11}{'G1 deg':>11}{'G2 rel':>11}"]
    for e in rep.get("edges", []):
        lines.append(f"{str(e.get('name', '?')):<14}{e.get('g0_max', 0):>11.3g}"
                     f"{e.get('g1_max_deg', 0):>11.3g}{e.get('g2_max_rel', 0):>11.3g}")
    if rep.get("pole_spread"):
        lines.append(f"pole spread: {rep['pole_spread']}")
    unmet = rep.get("unmet")
    if unmet:
        lines.append("not met:")
        lines += [f"  {e['text']}" for e in unmet]
    elif unmet is not None:
        lines.append("every promise met")
    return "\n".join(lines)
