# make demo  - build everything needed and run the demo on the bundled sample data
# make test  - all Rust and Python tests
# make bench - benchmarks against scipy, numpy-quaternion and BVH readers (not part of test)
# make accuracy - errors of kinemath and scipy against mpmath, writes docs/accuracy.md (not part of test)
# make fuzz  - mutation fuzzing of the BVH reader (FUZZ_SECONDS, default 300; not part of test)
# Every target installs what it needs into .venv by itself and is idempotent.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
DEPS   := $(VENV)/.deps-installed

FUZZ_SECONDS ?= 300

.PHONY: all build demo test test-rust test-python bench accuracy fuzz clean

all: test

$(PY):
	$(PYTHON) -m venv $(VENV)

$(DEPS): requirements-dev.txt | $(PY)
	$(PY) -m pip install -q -r requirements-dev.txt
	touch $@

build: $(DEPS)
	VIRTUAL_ENV=$(abspath $(VENV)) PATH=$(abspath $(VENV))/bin:$$PATH $(VENV)/bin/maturin develop --release -q

demo: build
	$(VENV)/bin/kinemath demo

test-rust:
	cargo test -p kinemath -q

test-python: build
	$(PY) -m pytest -p no:cacheprovider

test: test-rust test-python

bench: build
	$(PY) bench/compare.py
	$(PY) bench/interp_rigid.py
	$(PY) bench/fk_bvh.py

accuracy: build
	$(PY) bench/accuracy.py

fuzz:
	cargo run -q --release -p kinemath --example fuzz_bvh -- $(FUZZ_SECONDS)

clean:
	rm -rf $(VENV) target python/kinemath/_core*.so
