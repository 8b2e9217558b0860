# newton_euler_ros — every target bootstraps .venv on a fresh machine and is idempotent.
#   make demo    node on the embedded default robot (Panda) fed by a trajectory source
#   make test    the whole test suite (library, reference libraries, real nodes over DDS)
#   make bench   performance table against Pinocchio (and KDL), written to benchmarks/results.md
#   make venv    just the virtual environment
SHELL := /bin/bash
.SHELLFLAGS := -o pipefail -c
QUIET := 2>&1 | { grep -v 'is ignored' || true; }
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip --disable-pip-version-check
STAMP := $(VENV)/.installed
RUN := bash scripts/ros_env.sh

.PHONY: venv test demo bench soak kdl clean

venv: $(STAMP)

$(STAMP): requirements.txt requirements-dev.txt setup.py package.xml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip setuptools wheel $(QUIET)
	$(PIP) install -q -r requirements-dev.txt $(QUIET)
	$(PIP) install -q --no-deps --no-build-isolation -e . $(QUIET)
	$(PY) -c "import rclpy, numpy, numba, sympy, pinocchio, urdf_parser_py, matplotlib, hypothesis"
	-$(MAKE) --no-print-directory kdl
	touch $(STAMP)

# Orocos KDL (reference library for tests/bench) comes from Debian's python3-pykdl,
# built for Debian's python3.11; link its extension module into the venv.
kdl:
	@if ! [ -e /usr/lib/python3/dist-packages/PyKDL.cpython-311-x86_64-linux-gnu.so ] && ! ls /usr/lib/python3/dist-packages/PyKDL*.so >/dev/null 2>&1; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    (apt-get install -y -q python3-pykdl >/dev/null 2>&1 || (apt-get update -q >/dev/null 2>&1 && apt-get install -y -q python3-pykdl >/dev/null 2>&1)) || echo "kdl: python3-pykdl not installable; KDL checks will be skipped"; \
	  fi; \
	fi
	@site=$$($(PY) -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])'); \
	for so in /usr/lib/python3/dist-packages/PyKDL*.so; do [ -e "$$so" ] && ln -sf "$$so" "$$site/"; done; \
	$(PY) -c "import PyKDL; print('kdl: PyKDL', PyKDL.__file__)" 2>/dev/null || echo "kdl: PyKDL not importable in the venv"

test: venv
	$(RUN) $(PY) -m pytest -q -p no:cacheprovider test

demo: venv
	$(RUN) $(PY) -m newton_euler_ros.node.ros.demo $(DEMO_ARGS)

bench: venv
	$(RUN) $(PY) benchmarks/run.py

soak: venv
	$(RUN) $(PY) -m pytest -q -p no:cacheprovider -m soak test

clean:
	rm -rf $(VENV) build install log .pytest_cache
