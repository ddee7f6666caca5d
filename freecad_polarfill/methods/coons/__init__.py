"""Rational Coons filling (Yang 2006 on Piegl & Tiller 1999), one module per section.

prepare (§2) -> boundary (§3) -> center (§4) -> inner (§5) -> cross (§6)
-> compat (§7.1, §7.2) -> patch (§8) -> fill.
"""
