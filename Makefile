# One entry point for everything. On a fresh Debian machine `make test` and `make demo`
# install what they need (libclang-dev for bindgen, a pinned Python venv).

SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
CARGO ?= cargo
FMU_DIR := target/fmu
FMUS := $(FMU_DIR)/DrillStringPlant.fmu $(FMU_DIR)/DrillStringController.fmu
export PYTHONPATH := $(CURDIR)/python

.PHONY: all deps venv fmus xml readme test test-rust test-python lint demo bench sweep clean

all: fmus

# libclang is needed by bindgen (fmi-sys); install it when missing (CI runs as root)
deps:
	@if ! dpkg -s libclang-dev >/dev/null 2>&1; then \
	  echo "installing libclang-dev (bindgen)"; \
	  apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q libclang-dev; \
	fi
	@# libtbb.so.12: needed by ecospy's libecosc.so (importer tests, issue 7)
	@if ! dpkg -s libtbb12 >/dev/null 2>&1; then \
	  echo "installing libtbb12 (Ecos)"; \
	  apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q libtbb12; \
	fi

$(VENV)/.stamp: requirements.txt
	python3 -m venv $(VENV)
	$(VENV)/bin/pip install -q -r requirements.txt
	@# the ecospy wheel ships its ecos/proxyfmu executables without the exec bit
	chmod +x $(VENV)/lib/python3*/site-packages/ecospy/binaries/ecos \
	  $(VENV)/lib/python3*/site-packages/ecospy/binaries/proxyfmu
	touch $@

venv: deps $(VENV)/.stamp

fmus: deps
	$(CARGO) run --release --locked -p fmu_build

xml: deps
	$(CARGO) run --release --locked -p fmu_build -- --xml-only

readme: deps
	$(CARGO) run --release --locked -p fmu_build -- --readme

lint: deps
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets --locked -- -D warnings
	$(CARGO) run --release --locked -p fmu_build -- --readme --check

test-rust: fmus
	$(CARGO) test --workspace --release --locked

test-python: fmus venv
	$(PY) -m pytest -q tests/python

test: lint test-rust test-python

demo: fmus venv
	$(PY) -m drillsim.demo --out out

bench: fmus venv
	$(CARGO) bench --locked -p drillstring
	$(PY) -m drillsim.bench --out out

# robustness study on Dask (issue 9): sweeps/default.json, 2000 cases, resumable; e.g.
# SWEEP_ARGS="--scheduler tcp://host:8786" or SWEEP_ARGS="--sample 400"
SWEEP ?= sweeps/default.json
SWEEP_OUT ?= out/sweep
sweep: fmus venv
	$(PY) -m drillsim.sweep $(SWEEP) --out $(SWEEP_OUT)/$(basename $(notdir $(SWEEP))).parquet $(SWEEP_ARGS)
	$(PY) -m drillsim.sweep_report $(SWEEP_OUT)/$(basename $(notdir $(SWEEP))).parquet --out $(SWEEP_OUT)

clean:
	rm -rf target out $(VENV)
