# Entry points. README's two commands are `make paper` and `make test`.
# Everything installs itself: Rust crates from crates.io, a pinned Python venv from PyPI.

VENV   := .venv
PY     := $(VENV)/bin/python
FMU    := dist/RoadAdhesionEstimator.fmu
CARGO  ?= cargo
# Platforms packed by `make fmu`; `make dist` adds win64 (needs the cross toolchain, docs/windows.md).
FMU_PLATFORMS ?= linux64

.PHONY: all fmu dist venv paper test test-rust test-python lint calibrate bench clean

all: fmu

# Package the FMU (release cdylib + modelDescription.xml + resources + documentation).
fmu:
	$(CARGO) run --release -p build-fmu -- --out $(FMU) --platforms $(FMU_PLATFORMS)

# The same FMU with linux64 and win64 binaries.
dist:
	$(MAKE) fmu FMU_PLATFORMS=linux64,win64

$(VENV)/.installed: requirements.txt pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip==23.2.1
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) -m pip install --quiet --no-deps -e .
	touch $@

venv: $(VENV)/.installed

# The main job: build the FMU, run the paper's scenarios under fmpy, print the table.
paper: fmu venv
	$(PY) examples/paper_scenarios.py --fmu $(FMU) --out results

# Every test: Rust unit and integration tests, then the Python tests against the FMU.
test: test-rust test-python

# The cdylib is built first: a test checks its exported symbols with nm.
test-rust:
	$(CARGO) build --lib
	$(CARGO) test --workspace --no-fail-fast

test-python: fmu venv
	$(PY) -m pytest -q tests/python --fmu $(FMU)

# Regenerate the shipped rack-force table from the plant (see CONTRIBUTING.md, Regenerate).
calibrate: fmu venv
	$(PY) -m roadsim.calibrate --plant roadsim.plants.default:make --fmu $(FMU) --out resources/rack_table.json

bench:
	$(CARGO) bench --bench estimator

# The lint gate (CI runs it before the tests).
lint: venv
	$(CARGO) fmt --all --check
	$(CARGO) clippy --workspace --all-targets -- -D warnings
	$(VENV)/bin/ruff check python tests examples tools

clean:
	$(CARGO) clean
	rm -rf dist $(VENV)
