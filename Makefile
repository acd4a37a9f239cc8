# One entry point for everything. On a fresh Debian machine `make test` and `make demo`
# install what they need (libclang-dev for bindgen, the Rust target x86_64-pc-windows-gnu and
# MinGW-w64 for the Windows binaries, wine64 for testing them, a pinned Python venv, chromium
# for the report test).

SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
CARGO ?= cargo
FMU_DIR := target/fmu
FMUS := $(FMU_DIR)/DrillStringPlant.fmu $(FMU_DIR)/DrillStringController.fmu
export PYTHONPATH := $(CURDIR)/python
WIN64_TARGET := x86_64-pc-windows-gnu
# bindgen (fmi-sys) parses the FMI headers for the Windows target against the MinGW headers;
# those need clang's own include directory (stddef.h, ...), which libclang does not add for a
# foreign target by itself (expanded when a recipe runs, after `deps` installed it)
export BINDGEN_EXTRA_CLANG_ARGS_x86_64_pc_windows_gnu = -I$(lastword $(sort $(wildcard /usr/lib/llvm-*/lib/clang/*/include)))

.PHONY: all deps browser venv fmus runner xml readme refs goldens test test-rust test-python lint demo bench sweep clean fuzz

all: fmus

# libclang is needed by bindgen (fmi-sys); install it when missing (CI runs as root)
deps:
	@if ! dpkg -s libclang-dev >/dev/null 2>&1; then \
	  echo "installing libclang-dev (bindgen)"; \
	  apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q libclang-dev; \
	fi
	@# valgrind: the leak check of FMU states freed with their instance (tests/reliability.rs)
	@if ! dpkg -s valgrind >/dev/null 2>&1; then \
	  echo "installing valgrind (leak check)"; \
	  apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q valgrind; \
	fi
	@# libtbb.so.12: needed by ecospy's libecosc.so (importer tests)
	@if ! dpkg -s libtbb12 >/dev/null 2>&1; then \
	  echo "installing libtbb12 (Ecos)"; \
	  apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q libtbb12; \
	fi
	@# the Windows binaries: linker and C compiler (MinGW-w64), and wine64 to run them in tests
	@if ! dpkg -s gcc-mingw-w64-x86-64 wine64 >/dev/null 2>&1; then \
	  echo "installing gcc-mingw-w64-x86-64 and wine64 (win64 binaries)"; \
	  apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q \
	    gcc-mingw-w64-x86-64 wine64; \
	fi
	@# the Rust standard library for Windows (no fallback: without it there is no win64 binary)
	@if ! rustup target list --installed | grep -qx '$(WIN64_TARGET)'; then \
	  echo "installing the Rust target $(WIN64_TARGET)"; \
	  rustup target add $(WIN64_TARGET); \
	fi

# Debian's chromium: tests/python/test_report_html.py opens out/report.html in it (headless)
browser:
	@if ! command -v chromium >/dev/null 2>&1; then \
	  echo "installing chromium (headless browser for the report test)"; \
	  apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium; \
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

# the native closed-loop runner (runner/): target/release/drillsim-run, used by the sweep
runner: deps
	$(CARGO) build --release --locked -p drillsim-runner

xml: deps
	$(CARGO) run --release --locked -p fmu_build -- --xml-only

readme: deps
	$(CARGO) run --release --locked -p fmu_build -- --readme

lint: deps
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets --locked -- -D warnings
	$(CARGO) run --release --locked -p fmu_build -- --readme --check

# the reference results of each FMU's default experiment, fmus/<id>/<id>_in.csv and
# <id>_ref.csv (python/drillsim/refs.py); tests/python/test_reference_results.py compares them
refs: fmus venv
	$(PY) -m drillsim.refs

# the golden model states (tests/golden/) and the api_sequence fuzz regression corpus
# (fuzz/regressions/api_sequence/), written by harness::golden; tests/state_golden.rs and
# tests/fuzz_regressions.rs check that what is checked in is what it writes
goldens: deps
	$(CARGO) run --release --locked -p drillstring-harness --bin goldens

test-rust: fmus
	$(CARGO) test --workspace --release --locked

test-python: fmus runner venv browser
	$(PY) -m pytest -q tests/python

test: lint test-rust test-python

demo: fmus runner venv
	$(PY) -m drillsim.demo --out out

bench: fmus runner venv
	$(CARGO) bench --locked -p drillstring
	$(PY) -m drillsim.bench --out out

# robustness study on Dask: sweeps/default.json, 2000 cases, resumable; e.g.
# SWEEP_ARGS="--scheduler tcp://host:8786" or SWEEP_ARGS="--sample 400"
SWEEP ?= sweeps/default.json
SWEEP_OUT ?= out/sweep
sweep: fmus runner venv
	$(PY) -m drillsim.sweep $(SWEEP) --out $(SWEEP_OUT)/$(basename $(notdir $(SWEEP))).parquet $(SWEEP_ARGS)
	$(PY) -m drillsim.sweep_report $(SWEEP_OUT)/$(basename $(notdir $(SWEEP))).parquet --out $(SWEEP_OUT)

# libFuzzer targets (fuzz/, nightly + cargo-fuzz; not part of `make test`): each target runs
# FUZZ_SECONDS from its corpus plus the checked-in reproducers in fuzz/regressions/<target>;
# all targets run, the make fails if any found a crash or a timeout (artifacts in fuzz/artifacts)
FUZZ_SECONDS ?= 60
FUZZ_TARGETS := deserialize_state api_sequence
fuzz: deps
	@rustup toolchain list | grep -q '^nightly' || { echo "make fuzz needs the nightly toolchain (libFuzzer instrumentation)"; exit 1; }
	@command -v cargo-fuzz >/dev/null || $(CARGO) install cargo-fuzz --locked --version 0.13.2
	@cd fuzz && fail=0; for t in $(FUZZ_TARGETS); do \
	  mkdir -p corpus/$$t regressions/$$t; \
	  echo "== cargo fuzz $$t ($(FUZZ_SECONDS) s)"; \
	  cargo +nightly fuzz run -O -s none $$t corpus/$$t regressions/$$t -- \
	    -max_total_time=$(FUZZ_SECONDS) -timeout=10 -max_len=2048 -rss_limit_mb=4096 \
	    -print_final_stats=1 2>&1 | grep -E '^(#[0-9]+[[:space:]]+DONE|stat::|SUMMARY|==[0-9]+== ERROR|thread .* panicked)' \
	    ; test $${PIPESTATUS[0]} -eq 0 || { echo "FUZZ FAILURE: $$t"; fail=1; }; \
	done; exit $$fail

clean:
	rm -rf target out $(VENV)
