"""Shared pytest set-up: make the checkout importable, tame hypothesis.

The repository root is put first on ``sys.path`` so ``import freecad_polarfill``
and ``import bench.cases`` work from any working directory.  Hypothesis gets a
profile without deadlines (the test machine is shared and slow); tests that
need more or fewer examples say so with ``@settings``.
"""
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

try:
    from hypothesis import settings
except ImportError:  # hypothesis is a test-only extra
    pass
else:
    settings.register_profile("polarfill", deadline=None, print_blob=True)
    settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "polarfill"))
