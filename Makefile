# relsph: `make demo` sets everything up and runs the default simulation;
#         `make test` sets everything up and runs the test suite.
# Works as root on a fresh Debian machine (apt packages + a virtual environment in .venv).
PYTHON ?= python3
VENV   ?= .venv
PY      = $(VENV)/bin/python
APT_PACKAGES = build-essential cmake libeigen3-dev libgsl-dev python3 python3-dev python3-venv python3-pip

.PHONY: demo test check setup system-packages install benchmark clean

demo: install
	$(VENV)/bin/relsph run input/gubser_ideal.yaml --output relsph_output.h5

test: install
	$(PY) -m pytest -q

# The fast layers (tests/conftest.py): unit and io without the slow marks, under 2 minutes.
check: install
	$(PY) -m pytest -q -m "not slow" tests/unit tests/io

setup: install

system-packages:
	@missing=$$(for p in $(APT_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages: $$missing"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing; \
	fi

$(PY): | system-packages
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip

install: system-packages $(PY)
	$(PY) -m pip install -q ".[test,ensemble]"

benchmark: install
	$(PY) benchmarks/gubser_scaling.py

clean:
	rm -rf build $(VENV) relsph_output.h5
