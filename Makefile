# make demo  - build everything needed and run the demo on the bundled sample data
# make test  - all Rust and Python tests
# make lint  - rustfmt, clippy (warnings are errors), the stubs of the extension against
#              the built module (mypy stubtest) and the golden file against its generator
# make golden-check - tests/python/golden/rotations.json is what make_golden.py writes
# make bench - benchmarks against scipy, numpy-quaternion and BVH readers (not part of test)
# make accuracy - errors of kinemath and scipy against mpmath, writes docs/accuracy.md (not part of test)
# make fuzz  - libFuzzer targets in fuzz/ (FUZZ_SECONDS each, default 300) and the mutation
#              fuzzer of the BVH reader (FUZZ_MUTATION_SECONDS, default 30); not part of test
# make browser - Debian's chromium for the viewer's browser tests (run by test-python)
# make vendor-three - refresh python/kinemath/vendor/three from the npm package three
# Every target installs what it needs into .venv by itself and is idempotent.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
DEPS   := $(VENV)/.deps-installed

# The property tests draw from a fixed seed, so CI runs are reproducible; `make
# test-rust PROPTEST_SEED=...` (or plain `cargo test`) explores other inputs.
PROPTEST_SEED ?= 20261216
FUZZ_SECONDS ?= 300
FUZZ_MUTATION_SECONDS ?= 30
FUZZ_TARGETS := bvh_read rotation_kernels motion_kernels
FUZZ_FLAGS ?= -max_len=32768 -timeout=10 -rss_limit_mb=4096

.PHONY: all build browser vendor-three demo test test-rust test-python lint lint-fmt lint-clippy lint-stubs golden-check bench accuracy fuzz clean

all: test

$(PY):
	$(PYTHON) -m venv $(VENV)

$(DEPS): requirements-dev.txt | $(PY)
	$(PY) -m pip install -q -r requirements-dev.txt
	touch $@

# The extension is rebuilt when a Rust source or a build file is newer than the last
# build (the Python sources are installed editable); `make build` always rebuilds.
EXT         := $(VENV)/.extension-built
EXT_SOURCES := $(shell find crates -name '*.rs') $(wildcard crates/*/Cargo.toml) Cargo.toml Cargo.lock pyproject.toml
MATURIN     := VIRTUAL_ENV=$(abspath $(VENV)) PATH=$(abspath $(VENV))/bin:$$PATH $(VENV)/bin/maturin develop --release -q

build: $(DEPS)
	$(MATURIN)
	touch $(EXT)

$(EXT): $(DEPS) $(EXT_SOURCES)
	$(MATURIN)
	touch $@

demo: $(EXT)
	$(VENV)/bin/kinemath demo

test-rust:
	PROPTEST_RNG_SEED=$(PROPTEST_SEED) cargo test -p kinemath -q

test-python: $(EXT) browser
	$(PY) -m pytest -p no:cacheprovider

test: test-rust test-python

# The viewer's browser tests (tests/python/test_viewer.py) drive Debian's chromium with
# Playwright. Installed here when missing (as root, with apt-get); where it cannot be,
# this says so and those tests skip.
CHROMIUM := /usr/bin/chromium
browser:
	@if [ ! -x $(CHROMIUM) ] && [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	  echo "installing chromium (apt-get) for the viewer's browser tests"; \
	  export DEBIAN_FRONTEND=noninteractive; \
	  apt-get install -y -q chromium >/dev/null 2>&1 || \
	    { apt-get update -q >/dev/null && apt-get install -y -q chromium >/dev/null; } || true; \
	fi
	@if [ ! -x $(CHROMIUM) ]; then \
	  echo "!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!"; \
	  echo "!!! $(CHROMIUM) is missing and could not be installed (needs root and apt-get):"; \
	  echo "!!! the browser tests of tests/python/test_viewer.py will be SKIPPED."; \
	  echo "!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!"; \
	fi

THREE_VERSION ?= $(shell cat python/kinemath/vendor/three/VERSION)
vendor-three:
	tools/vendor_three.sh $(THREE_VERSION)

# `make -k lint` runs every check and reports each failure.
lint: lint-fmt lint-clippy lint-stubs golden-check

lint-fmt:
	cargo fmt --all --check

# With the virtual env's Python, build.rs finds numpy's distributions library, so the
# code that calls it (cfg(npyrandom)) is linted too.
lint-clippy: $(DEPS)
	KINEMATH_PYTHON=$(abspath $(PY)) cargo clippy --workspace --all-targets -- -D warnings

# The stubs are checked against the extension as built, so this needs the extension.
lint-stubs: $(EXT)
	$(PY) -m mypy.stubtest kinemath._core --allowlist tests/stubtest-allowlist.txt

golden-check: $(DEPS)
	$(PY) tests/python/golden/make_golden.py --check

bench: build
	$(PY) bench/compare.py
	$(PY) bench/single.py
	$(PY) bench/interp_rigid.py
	$(PY) bench/fk_bvh.py
	$(PY) bench/bvh_io.py
	$(PY) bench/motion.py
	$(PY) bench/ik.py
	$(PY) bench/render.py
	$(PY) bench/viewer.py
	$(PY) bench/memory.py

accuracy: build
	$(PY) bench/accuracy.py

# One target at a time, one process each; the BVH corpus starts from the sample clips.
# A crash or hang stops the run and leaves the input in fuzz/artifacts/TARGET/.
fuzz:
	command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked
	mkdir -p $(addprefix fuzz/corpus/,$(FUZZ_TARGETS))
	cp python/kinemath/data/bvh/*.bvh fuzz/corpus/bvh_read/
	for t in $(FUZZ_TARGETS); do \
	  cargo +nightly fuzz run --fuzz-dir fuzz $$t fuzz/corpus/$$t -- \
	    -max_total_time=$(FUZZ_SECONDS) $(FUZZ_FLAGS) || exit 1; \
	done
	cargo run -q --release -p kinemath --example fuzz_bvh -- $(FUZZ_MUTATION_SECONDS)

clean:
	rm -rf $(VENV) target python/kinemath/_core*.so
