# PolarFill: make deps | test | demo | install | uninstall | bench
#
# Every recipe uses Debian's interpreter explicitly: the `python3` found on
# PATH may be another interpreter without numpy or FreeCAD.
PY         := /usr/bin/python3
FREECADCMD := freecadcmd
ROOT       := $(abspath $(dir $(lastword $(MAKEFILE_LIST))))
MODDIR     := $(HOME)/.local/share/FreeCAD/Mod
PYTEST     := $(PY) -m pytest -q -r fEs
BENCH_ARGS ?= --out bench/RESULTS.md

RUNTIME_PKGS := freecad python3-numpy python3-scipy
TEST_PKGS    := python3-pytest python3-hypothesis xvfb xauth
BENCH_PKGS   := python3-matplotlib

.PHONY: deps deps-test test test-engine test-freecad test-freecadcmd test-gui \
        demo install uninstall bench

deps:
	@$(ROOT)/scripts/deps.sh $(RUNTIME_PKGS)

deps-test:
	@$(ROOT)/scripts/deps.sh $(RUNTIME_PKGS) $(TEST_PKGS)

# All four stages run (-k); any failure fails `make test`.
test: deps-test
	@$(MAKE) --no-print-directory -k -C $(ROOT) test-engine test-freecad test-freecadcmd test-gui

# Engine tests without FreeCAD (tests/engine/conftest.py strips it from
# sys.path and checks `import FreeCAD` fails).  No test collected (exit 5) fails.
test-engine:
	@echo "== engine tests (no FreeCAD) =="
	@cd $(ROOT) && env -u PYTHONPATH $(PYTEST) tests/engine; rc=$$?; \
	  if [ $$rc -eq 5 ]; then echo "tests/engine: no tests collected" >&2; fi; exit $$rc

test-freecad:
	@echo "== FreeCAD tests under pytest =="
	@cd $(ROOT) && env -u PYTHONPATH $(PYTEST) tests/freecad

test-freecadcmd:
	@echo "== freecadcmd -t TestPolarFill =="
	@$(ROOT)/scripts/freecadcmd_tests.sh $(FREECADCMD)

# GUI tests under Xvfb; an empty tests/gui is fine (skipped).
test-gui:
	@echo "== GUI tests (xvfb) =="
	@cd $(ROOT) && if ls tests/gui/test_*.py >/dev/null 2>&1; then \
	  env -u PYTHONPATH QTWEBENGINE_CHROMIUM_FLAGS=--no-sandbox xvfb-run -a $(PYTEST) tests/gui; \
	  rc=$$?; if [ $$rc -eq 5 ]; then echo "tests/gui: no tests collected (ok)"; rc=0; fi; exit $$rc; \
	else echo "tests/gui: no tests, skipped"; fi

demo: deps
	@cd $(ROOT) && env -u PYTHONPATH $(PY) -m freecad_polarfill.demo

install:
	@mkdir -p "$(MODDIR)"
	@if [ -e "$(MODDIR)/PolarFill" ] && [ ! -L "$(MODDIR)/PolarFill" ]; then \
	  echo "$(MODDIR)/PolarFill exists and is not a symlink; remove it first" >&2; exit 1; fi
	@ln -sfn "$(ROOT)" "$(MODDIR)/PolarFill"
	@echo "installed: $(MODDIR)/PolarFill -> $(ROOT) (restart FreeCAD)"

uninstall:
	@if [ -L "$(MODDIR)/PolarFill" ]; then rm "$(MODDIR)/PolarFill"; echo "removed $(MODDIR)/PolarFill"; \
	elif [ -e "$(MODDIR)/PolarFill" ]; then echo "$(MODDIR)/PolarFill is not our symlink; left alone" >&2; exit 1; \
	else echo "not installed"; fi

bench: deps
	@$(ROOT)/scripts/deps.sh $(BENCH_PKGS)
	@cd $(ROOT) && if [ -f bench/run.py ]; then env -u PYTHONPATH $(PY) bench/run.py $(BENCH_ARGS); \
	else for f in bench/bench_*.py; do echo "== $$f"; env -u PYTHONPATH $(PY) $$f || exit 1; done; fi
