"""PolarFill's FreeCAD tests as a unittest module, for ``freecadcmd -t TestPolarFill``.

Init.py registers this module in ``FreeCAD.__unit_test__``, so the Test
workbench lists it too.  The tests themselves are the pytest-style modules
``tests/freecad/test_*.py``; this module adapts them to unittest:

* every ``test_*`` function (and ``test_*`` method of a ``Test*`` class)
  becomes one ``_Cases.PytestFunctionCase``;
* ``@pytest.mark.parametrize`` (stacked: the Cartesian product) expands to
  one case per parameter set; ``skip`` / ``skipif`` / ``xfail`` marks are
  honoured; ``pytest.skip()`` inside a test is a unittest skip and
  ``pytest.fail()`` a failure;
* fixtures: ``tmp_path``, ``tmp_path_factory``, ``tmpdir``, ``monkeypatch``,
  ``request`` (``getfixturevalue``, ``addfinalizer``), ``capsys``/``capfd`` (Python-level),
  and any fixture function of the test module or ``tests/freecad/conftest.py``
  (function scope gets a fresh value per test; wider scopes are cached for the
  run; generator fixtures are torn down).  A test needing any other fixture is
  skipped with the fixture's name;
* ``POLARFILL_TEST_FILTER=text1,text2`` keeps only the tests whose name
  (``module.py::test[params]``) contains one of the texts;
* a test module that fails to import becomes a failing test, and finding no
  test at all is a failure too, so ``freecadcmd -t TestPolarFill`` exits
  non-zero whenever something is wrong (FreeCAD 0.20.2 returns 1 when a test
  fails).
"""
import atexit
import importlib.util
import inspect
import itertools
import os
import pathlib
import shutil
import sys
import tempfile
import unittest

ROOT = os.path.dirname(os.path.abspath(__file__))
TEST_DIR = os.path.join(ROOT, "tests", "freecad")

try:
    import pytest
except ImportError:  # the adapter still runs plain tests without pytest
    pytest = None

_SKIP_EXC = (pytest.skip.Exception,) if pytest else ()
_FAIL_EXC = (pytest.fail.Exception,) if pytest else ()
_WIDE_CACHE = {}      # (module name, fixture name) -> value, for non-function scopes
_WIDE_TEARDOWN = []   # generators of wide-scope fixtures


class _Cases:
    """Namespace holding the TestCase class, so that unittest's loader does not
    try to instantiate it as a module-level TestCase."""

    class PytestFunctionCase(unittest.FunctionTestCase):
        """A FunctionTestCase named ``module::test[params]``."""

        def __init__(self, func, name):
            super().__init__(func)
            self._name = name

        def id(self):
            return self._name

        def __str__(self):
            return self._name

        def shortDescription(self):
            return None


def _load_module(path, name):
    """Import ``path`` as module ``name`` (pytest's basename convention)."""
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def _marks(obj):
    marks = getattr(obj, "pytestmark", [])
    return list(marks) if isinstance(marks, (list, tuple)) else [marks]


def _fixture_info(obj):
    """(name, scope, function) of a pytest fixture object, or None."""
    marker = getattr(obj, "_pytestfixturefunction", None) or getattr(obj, "_fixture_function_marker", None)
    if marker is None:
        return None
    wrapped = getattr(obj, "__pytest_wrapped__", None)
    func = wrapped.obj if wrapped is not None else getattr(obj, "_fixture_function", None)
    func = func or getattr(obj, "__wrapped__", obj)
    scope = marker.scope if isinstance(marker.scope, str) else "function"
    return marker.name or func.__name__, scope, func


def _fixtures_of(*modules):
    """All fixture definitions of ``modules``, later ones overriding earlier ones."""
    found = {}
    for module in modules:
        for obj in vars(module).values():
            info = _fixture_info(obj)
            if info is not None:
                found[info[0]] = info
    return found


class _Missing(Exception):
    """A fixture the adapter cannot provide."""


class _FixtureScope:
    """Values and teardowns of the fixtures of one test call."""

    def __init__(self, module, fixtures):
        self.module, self.fixtures = module, fixtures
        self.values, self.teardown = {}, []

    def get(self, name):
        if name in self.values:
            return self.values[name]
        value = self._builtin(name) if name not in self.fixtures else self._user(name)
        self.values[name] = value
        return value

    def _builtin(self, name):
        if name in ("tmp_path", "tmpdir"):
            path = tempfile.mkdtemp(prefix="polarfill-test-")
            self.teardown.append(lambda: shutil.rmtree(path, ignore_errors=True))
            return pathlib.Path(path) if name == "tmp_path" else _py_path(path)
        if name == "tmp_path_factory":
            return _TmpPathFactory(self.teardown)
        if name == "request":
            return _Request(self)
        if name in ("capsys", "capfd"):
            cap = _Capture()
            self.teardown.append(cap.stop)
            return cap
        if name == "monkeypatch" and pytest is not None:
            mp = pytest.MonkeyPatch()
            self.teardown.append(mp.undo)
            return mp
        raise _Missing(name)

    def _user(self, name):
        _, scope, func = self.fixtures[name]
        key = (self.module.__name__, name)
        if scope != "function" and key in _WIDE_CACHE:
            return _WIDE_CACHE[key]
        kwargs = {p: self.get(p) for p in inspect.signature(func).parameters}
        if inspect.isgeneratorfunction(func):
            gen = func(**kwargs)
            value = next(gen)
            (self.teardown if scope == "function" else _WIDE_TEARDOWN).append(
                lambda g=gen: next(g, None))
        else:
            value = func(**kwargs)
        if scope != "function":
            _WIDE_CACHE[key] = value
        return value

    def close(self):
        for fn in reversed(self.teardown):
            fn()


class _Capture:
    """pytest's capsys: sys.stdout/sys.stderr into buffers, ``readouterr()``."""

    def __init__(self):
        import io
        self._io, self._saved = io, (sys.stdout, sys.stderr)
        sys.stdout, sys.stderr = io.StringIO(), io.StringIO()

    def readouterr(self):
        out, err = sys.stdout.getvalue(), sys.stderr.getvalue()
        sys.stdout, sys.stderr = self._io.StringIO(), self._io.StringIO()
        return _CaptureResult(out, err)

    def stop(self):
        sys.stdout, sys.stderr = self._saved


def _CaptureResult(out, err):
    import collections
    return collections.namedtuple("CaptureResult", "out err")(out, err)


class _Request:
    """The part of pytest's ``request`` fixture that tests use."""

    def __init__(self, scope):
        self._scope = scope

    def getfixturevalue(self, name):
        return self._scope.get(name)

    def addfinalizer(self, fn):
        self._scope.teardown.append(fn)


def _py_path(path):
    try:
        import py
        return py.path.local(path)
    except ImportError:
        return pathlib.Path(path)


class _TmpPathFactory:
    """The part of pytest's tmp_path_factory that tests use: mktemp()."""

    def __init__(self, teardown):
        self._teardown = teardown

    def mktemp(self, basename, numbered=True):
        path = tempfile.mkdtemp(prefix=f"polarfill-{basename}-")
        self._teardown.append(lambda: shutil.rmtree(path, ignore_errors=True))
        return pathlib.Path(path)

    def getbasetemp(self):
        return pathlib.Path(tempfile.gettempdir())


def _skip_reason(marks, module):
    """The reason to skip, from skip/skipif marks, or None."""
    for m in marks:
        if m.name == "skip":
            return m.kwargs.get("reason", m.args[0] if m.args else "skipped")
        if m.name == "skipif":
            cond = m.args[0] if m.args else m.kwargs.get("condition", False)
            if isinstance(cond, str):
                cond = eval(cond, dict(vars(module), os=os, sys=sys))
            if cond:
                return m.kwargs.get("reason", str(cond))
    return None


def _param_sets(marks):
    """Expand parametrize marks into a list of (id, {argname: value}, extra marks)."""
    combos = [("", {}, [])]
    for m in reversed([m for m in marks if m.name == "parametrize"]):
        names = m.args[0] if m.args else m.kwargs["argnames"]
        values = m.args[1] if len(m.args) > 1 else m.kwargs["argvalues"]
        names = [n.strip() for n in names.split(",")] if isinstance(names, str) else list(names)
        expanded = []
        for i, v in enumerate(values):
            vmarks = list(getattr(v, "marks", ()))
            if hasattr(v, "values") and hasattr(v, "marks"):   # pytest.param(...)
                v = v.values if len(names) > 1 else v.values[0]
            vals = dict(zip(names, v)) if len(names) > 1 else {names[0]: v}
            expanded.append((f"{'-'.join(map(str, vals.values()))}", vals, vmarks))
        combos = [(f"{a}-{b}".strip("-"), {**da, **db}, ma + mb)
                  for (a, da, ma), (b, db, mb) in itertools.product(combos, expanded)]
    return combos


def _make_call(module, fixtures, func, params, marks, owner=None):
    """The zero-argument callable that runs one test with its fixtures."""
    def call():
        reason = _skip_reason(marks, module)
        if reason:
            raise unittest.SkipTest(reason)
        scope = _FixtureScope(module, fixtures)
        try:
            target = func
            if owner is not None:
                inst = owner()
                if hasattr(inst, "setup_method"):
                    inst.setup_method(func)
                target = getattr(inst, func.__name__)
            names = [p for p in inspect.signature(target).parameters if p not in params]
            try:
                kwargs = {n: scope.get(n) for n in names}
            except _Missing as exc:
                raise unittest.SkipTest(f"fixture {exc} is not supported by TestPolarFill")
            xfail = [m for m in marks if m.name == "xfail"]
            try:
                target(**params, **kwargs)
            except _SKIP_EXC as exc:
                raise unittest.SkipTest(str(exc))
            except (Exception,) + _FAIL_EXC as exc:  # pytest's Failed is a BaseException
                if any(_xfail_matches(m, exc) for m in xfail):
                    raise unittest.SkipTest(f"xfail: {exc}")
                if _FAIL_EXC and isinstance(exc, _FAIL_EXC):
                    raise AssertionError(str(exc))
                raise
            else:
                if any(m.kwargs.get("strict", False) for m in xfail):
                    raise AssertionError(f"XPASS(strict): {xfail[0].kwargs.get('reason', '')}")
            if owner is not None and hasattr(inst, "teardown_method"):
                inst.teardown_method(func)
        finally:
            scope.close()
    call.__name__ = func.__name__
    return call


def _xfail_matches(mark, exc):
    """Whether ``exc`` is the failure an xfail mark expects (its ``raises``, if any), as pytest."""
    raises = mark.kwargs.get("raises")
    return raises is None or isinstance(exc, raises)


def _cases_of(module, fixtures):
    """All PytestFunctionCases of one imported test module."""
    base = os.path.basename(module.__file__)
    module_marks = _marks(module)
    items = []
    for name, obj in vars(module).items():
        if name.startswith("test_") and inspect.isfunction(obj) and obj.__module__ == module.__name__:
            items.append((name, obj, None))
        elif name.startswith("Test") and inspect.isclass(obj) and obj.__module__ == module.__name__:
            items += [(f"{name}::{m}", f, obj) for m, f in vars(obj).items()
                      if m.startswith("test_") and inspect.isfunction(f)]
    cases = []
    for name, func, owner in items:
        marks = module_marks + (_marks(owner) if owner else []) + _marks(func)
        for pid, params, pmarks in _param_sets(marks):
            label = f"{base}::{name}" + (f"[{pid}]" if pid else "")
            cases.append(_Cases.PytestFunctionCase(
                _make_call(module, fixtures, func, params, marks + pmarks, owner), label))
    return cases


def _failing_case(label, exc_text):
    def fail():
        raise AssertionError(exc_text)
    fail.__name__ = "collect"
    return _Cases.PytestFunctionCase(fail, label)


def suite(test_dir=TEST_DIR):
    """The unittest suite of every test in ``test_dir`` (tests/freecad)."""
    import traceback
    for p in (ROOT, test_dir):
        if p not in sys.path:
            sys.path.insert(0, p)
    out = unittest.TestSuite()
    conftest_mods = []
    conftest = os.path.join(test_dir, "conftest.py")
    if os.path.exists(conftest):
        try:
            conftest_mods.append(_load_module(conftest, "polarfill_freecad_conftest"))
        except Exception:
            out.addTest(_failing_case("conftest.py::collect", traceback.format_exc()))
            return out
    for path in sorted(pathlib.Path(test_dir).glob("test_*.py")):
        try:
            module = _load_module(str(path), path.stem)
        except BaseException:  # includes pytest's module-level skip
            text = traceback.format_exc()
            if _SKIP_EXC and isinstance(sys.exc_info()[1], _SKIP_EXC):
                continue
            out.addTest(_failing_case(f"{path.name}::collect", text))
            continue
        wanted = os.environ.get("POLARFILL_TEST_FILTER", "").split(",")
        out.addTests([c for c in _cases_of(module, _fixtures_of(*conftest_mods, module))
                      if any(w in str(c) for w in wanted)])
    if out.countTestCases() == 0:
        out.addTest(_failing_case("TestPolarFill::collect", f"no tests found in {test_dir}"))
    return out


def _close_wide_fixtures():
    for close in reversed(_WIDE_TEARDOWN):
        close()


atexit.register(_close_wide_fixtures)


def load_tests(loader, standard_tests, pattern):
    """unittest's load_tests protocol: used by ``freecadcmd -t TestPolarFill``."""
    standard_tests.addTests(suite())
    return standard_tests


if __name__ == "__main__":
    unittest.main()
