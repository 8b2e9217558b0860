# newton_euler_ros — every target bootstraps .venv on a fresh machine and is idempotent; nothing
# outside the project folder changes unless `make kdl` is asked for by name.
#   make demo    node on the embedded default robot (Panda) fed by a trajectory source
#                (installs requirements.txt only: the runtime, no test stack)
#   make check   the fast deterministic tier: unit, reference and property tests (no DDS, no
#                wall-clock assertion; under 2 min on 2 cores: its slow tests and most
#                hypothesis examples are left to make test)
#   make test    the whole test suite, tier by tier: check, DDS (real nodes), lint
#                (adds requirements-dev.txt: Pinocchio, sympy, hypothesis, ...)
#   make bench   performance table against Pinocchio (and KDL), written to benchmarks/results.md
#   make kdl     opt-in Orocos KDL cross-check: links Debian's python3-pykdl into the venv (as
#                root it apt-get installs python3-pykdl first); its tests skip without it
#   make venv    just the runtime virtual environment
SHELL := /bin/bash
.SHELLFLAGS := -o pipefail -c
QUIET := 2>&1 | { grep -v 'is ignored' || true; }
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip --disable-pip-version-check
RUNTIME_STAMP := $(VENV)/.runtime-installed
DEV_STAMP := $(VENV)/.dev-installed
RUN := bash scripts/ros_env.sh

.PHONY: venv dev check test demo bench soak kdl clean

venv: $(RUNTIME_STAMP)

dev: $(DEV_STAMP)

# the runtime: what the node, the library and the demo need
$(RUNTIME_STAMP): requirements.txt setup.py package.xml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip setuptools wheel $(QUIET)
	@echo "make: installing the runtime into $(VENV) (ROS 2 Jazzy wheels: rclpy, messages; numpy, xacro):" \
	  "35 s on a 2-core machine with pip's cache warm, a few minutes on the first download"
	$(PIP) install -q -r requirements.txt $(QUIET)
	$(PIP) install -q --no-deps --no-build-isolation -e . $(QUIET)
	$(PY) -c "import rclpy, numpy, yaml, urdf_parser_py, xacro"
	touch $@

# the test and benchmark stack on top (KDL stays opt-in: make kdl)
$(DEV_STAMP): $(RUNTIME_STAMP) requirements-dev.txt
	@echo "make: installing the test stack into $(VENV) (numba, Pinocchio, MuJoCo, cvxpy, sympy, hypothesis," \
	  "ament linters): 70 s on a 2-core machine with pip's cache warm, several minutes on the first download"
	$(PIP) install -q -r requirements-dev.txt $(QUIET)
	$(PY) -c "import numba, sympy, pinocchio, matplotlib, hypothesis, pytest"
	touch $@

# Orocos KDL (reference library for tests/bench) comes from Debian's python3-pykdl,
# built for Debian's python3.11; link its extension module into the venv.
kdl: $(DEV_STAMP)
	@if ! ls /usr/lib/python3/dist-packages/PyKDL*.so >/dev/null 2>&1; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    (apt-get install -y -q python3-pykdl >/dev/null 2>&1 || (apt-get update -q >/dev/null 2>&1 && apt-get install -y -q python3-pykdl >/dev/null 2>&1)) || echo "kdl: python3-pykdl not installable; KDL checks will be skipped"; \
	  else \
	    echo "kdl: install python3-pykdl (sudo apt-get install python3-pykdl), then run make kdl again"; \
	  fi; \
	fi
	@site=$$($(PY) -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])'); \
	for so in /usr/lib/python3/dist-packages/PyKDL*.so; do [ -e "$$so" ] && ln -sf "$$so" "$$site/"; done; \
	$(PY) -c "import PyKDL; print('kdl: PyKDL', PyKDL.__file__)" 2>/dev/null || echo "kdl: PyKDL not importable in the venv"

# the tiers of make test, one pytest run each: name|paths|what it is
# (check: every test outside test/ros and the linters -- test/unit, test/reference, test/properties)
CHECK_TIER := test --ignore=test/ros --ignore=test/test_flake8.py --ignore=test/test_pep257.py
TIERS := "check|$(CHECK_TIER)|unit, reference and property tests, no DDS (make check runs its fast part)" \
	"dds|test/ros|real nodes over DDS; the timing tests scale to this machine" \
	"lint|test/test_flake8.py test/test_pep257.py|flake8 and pep257 (ament rules)"

# make check: the check tier without its slow tests (test/conftest.py SLOW), hypothesis
# properties at 10 examples instead of 40 (30 for the reliability ones)
check: $(DEV_STAMP)
	NER_HYPOTHESIS_EXAMPLES=10 $(RUN) $(PY) -m pytest -q -p no:cacheprovider -m "not soak and not slow" $(CHECK_TIER)

# every tier runs, each one's failures are reported; the exit code is non-zero if any failed
test: $(DEV_STAMP)
	@rc=0; n=0; for tier in $(TIERS); do \
	  n=$$((n + 1)); IFS='|' read -r name paths what <<< "$$tier"; \
	  echo; echo "==== make test: tier $$n of 3, $$name: $$what"; \
	  $(RUN) $(PY) -m pytest -q -p no:cacheprovider $$paths || rc=1; \
	done; \
	echo; if [ $$rc = 0 ]; then echo "==== make test: every tier passed"; \
	else echo "==== make test: a tier failed (see above)"; fi; exit $$rc

demo: $(RUNTIME_STAMP)
	$(RUN) $(PY) -m newton_euler_ros.node.ros.demo $(DEMO_ARGS)

bench: $(DEV_STAMP)
	$(RUN) $(PY) benchmarks/run.py

soak: $(DEV_STAMP)
	$(RUN) $(PY) -m pytest -q -p no:cacheprovider -m soak test

clean:
	rm -rf $(VENV) build install log .pytest_cache
