# One Makefile for people and CI. `make demo` and `make test` work from a clean clone: they
# create the project-local virtual environment .venv and build the Rust core into it.
SHELL := /bin/bash
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.coham-installed
RUST_SRC := $(shell find crates -name '*.rs' -o -name 'Cargo.toml') Cargo.toml Cargo.lock
CC ?= cc
SAN := -fsanitize=address,undefined -fno-omit-frame-pointer

.PHONY: all install install-capi capi-install-check browser demo test rust-test c-example c-serve-example fuzz fuzz-ci py-test lint fmt bench bench-rust bench-py bench-sim bench-latency bench-filters bench-bound bench-instructions bench-solvers bench-serve bench-ramp bench-sweep bench-batch bench-corpus bench-cli corpus golden header snapshots test-env fuzz-py clean

all: test

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip==25.3

$(STAMP): $(BIN)/python pyproject.toml constraints.txt $(RUST_SRC)
	@echo "building coham into $(VENV) (Rust core in release mode; a few minutes the first time)"
	$(BIN)/python -m pip install -q -c constraints.txt -e '.[dev]'
	cargo build --release -q -p coham-serve
	install -m 755 target/release/coham-serve $(BIN)/coham-serve
	@touch $@

install: $(STAMP)

demo: install
	$(BIN)/coham demo

test: install browser rust-test c-example c-serve-example capi-install-check fuzz-ci py-test

# The report test loads the HTML in headless Chromium (Debian's package); installed here as root.
browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ]; then echo "installing chromium (Debian package) for the report test"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; \
	  else echo "the report test needs headless Chromium: sudo apt-get install chromium"; exit 1; fi; }

rust-test:
	cargo test --workspace --exclude coham-py

c-example:
	cargo build --release -p coham-capi
	@mkdir -p examples/c/build
	$(CC) -std=c11 -Wall -Wextra -Werror -O1 -g $(SAN) -Icrates/coham-capi/include \
		examples/c/replay.c target/release/libcoham.a -lm -lpthread -ldl -o examples/c/build/replay
	ASAN_OPTIONS=detect_leaks=1 examples/c/build/replay testdata/golden

# The C library, its headers and a pkg-config file under PREFIX (docs/c-abi.md).
PREFIX ?= /usr/local
install-capi:
	cargo build --release -q -p coham-capi
	install -d $(PREFIX)/lib/pkgconfig $(PREFIX)/include
	install -m 644 target/release/libcoham.a $(PREFIX)/lib/
	install -m 755 target/release/libcoham.so $(PREFIX)/lib/
	install -m 644 crates/coham-capi/include/coham.h crates/coham-serve/include/coham_wire.h $(PREFIX)/include/
	printf 'prefix=%s\nlibdir=$${prefix}/lib\nincludedir=$${prefix}/include\n\nName: coham\nDescription: Real-time centrifuge motion cueing (coham core, C ABI)\nVersion: %s\nCflags: -I$${includedir}\nLibs: -L$${libdir} -lcoham\nLibs.private: -lm -lpthread -ldl\n' \
		"$(abspath $(PREFIX))" "$$(sed -n 's/^version = "\(.*\)"/\1/p' Cargo.toml | head -1)" > $(PREFIX)/lib/pkgconfig/coham.pc

# The installed library, used as a host would: pkg-config, static link, the replay example.
capi-install-check:
	$(MAKE) -s install-capi PREFIX=examples/c/build/prefix
	$(CC) -std=c11 -Wall -Wextra -Werror -O1 examples/c/replay.c \
		$$(PKG_CONFIG_PATH=examples/c/build/prefix/lib/pkgconfig pkg-config --static --cflags coham) \
		examples/c/build/prefix/lib/libcoham.a \
		$$(PKG_CONFIG_PATH=examples/c/build/prefix/lib/pkgconfig pkg-config --static --libs-only-l coham | sed 's/-lcoham//') \
		-o examples/c/build/replay_installed
	examples/c/build/replay_installed testdata/golden > /dev/null && echo "installed C ABI: replay passed"

# The wire-format client in C against the real server (lockstep), under the sanitizers.
c-serve-example:
	cargo build --release -q -p coham-serve
	@mkdir -p examples/c/build
	$(CC) -std=c11 -D_DEFAULT_SOURCE -Wall -Wextra -Werror -O1 -g $(SAN) -Icrates/coham-serve/include \
		examples/c/serve_client.c -lm -o examples/c/build/serve_client
	@target/release/coham-serve --listen 127.0.0.1:47820 --send 127.0.0.1:47821 --report-s 0 & pid=$$!; \
	  sleep 0.3; examples/c/build/serve_client 47820 47821; rc=$$?; kill $$pid; wait $$pid 2>/dev/null; exit $$rc

# Random valid configurations and faulty inputs through the C ABI; every output checked against
# the drive's limits (crates/coham-capi/examples/fuzz.rs). `make fuzz`: 10^8 steps (1-2.5 min on
# 2 cores); `make test` runs 10^6.
FUZZ_STEPS ?= 1e8
fuzz: install
	cargo run --release -q -p coham-capi --example fuzz -- --steps $(FUZZ_STEPS)
	$(MAKE) -s fuzz-py

# The Python property tests with random draws and 25x the examples (Hypothesis profile "fuzz";
# `make test` runs the derandomised profile "ci", the same examples on every machine).
fuzz-py: install
	HYPOTHESIS_PROFILE=fuzz $(BIN)/pytest -q -p no:cacheprovider tests/test_cueing.py tests/test_filters.py \
		-k "any_sample_stream or never_beyond_caz or drive_limits_on_every_preset or inside_the_caz_where"

fuzz-ci:
	cargo run --release -q -p coham-capi --example fuzz -- --steps 1e6 --seed 7

py-test: install
	$(BIN)/pytest -q

lint: install
	cargo fmt --all --check
	cargo clippy --workspace --all-targets -- -D warnings
	$(BIN)/ruff check python tests tools benchmarks
	$(BIN)/ruff format --check python tests tools benchmarks
	$(BIN)/python -m mypy.stubtest coham._core --mypy-config-file pyproject.toml

fmt: install
	cargo fmt --all
	$(BIN)/ruff format python tests tools benchmarks
	$(BIN)/ruff check --fix python tests tools benchmarks

bench: bench-rust bench-latency bench-py bench-sim bench-filters bench-bound

bench-rust:
	cargo bench -p coham-core --bench step

# coham sweep on a local Dask cluster, 1 and 2 workers (10^4 runs; BENCH_SWEEP_RUNS to change).
BENCH_SWEEP_RUNS ?= 10000
bench-batch: install
	$(BIN)/python benchmarks/bench_batch.py

bench-sweep: install
	$(BIN)/python benchmarks/bench_sweep.py --runs $(BENCH_SWEEP_RUNS)

# The live server on loopback, UDP in to command out: every filter at 100 Hz and 1 kHz, idle
# and with the other core loaded by another process (BENCHMARKS.md); the ramp's evidence.
bench-serve:
	cargo build --release -q -p coham-serve --bins --examples
	target/release/examples/latency

bench-ramp:
	cargo run --release -q -p coham-serve --example ramp_evidence

# Per-step latency percentiles of every filter, core and C ABI, at 100 Hz and 1 kHz.
bench-latency:
	cargo bench -p coham-capi --bench latency

# Instruction counts of 200 000 steps per filter (deterministic, unlike timings on a shared VM).
bench-instructions:
	cargo build --release -p coham-core --example steps
	@for f in $$(target/release/examples/steps --names); do \
	  valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/examples/steps $$f 2>&1 \
	    | awk -v f=$$f '/Collected/ {printf "%-13s %8.0f instructions/step\n", f, $$4 / 200000}'; done

# Every filter and the acausal bound on five flights, ideal and Desdemona (BENCHMARKS.md).
bench-filters: install
	$(BIN)/python benchmarks/bench_filters.py

# predictive's horizon solver against the Clarabel crate on the same problems (a stand-alone
# crate outside the workspace, so that CI does not build Clarabel).
bench-solvers:
	cd benchmarks/solver_compare && cargo run --release

# Every filter and the bound over the corpus of realistic logs (BENCHMARKS.md, docs/corpus.md).
bench-corpus: install
	$(BIN)/python benchmarks/bench_corpus.py

# The corpus of realistic logs in out/corpus (deterministic; docs/corpus.md).
corpus: install
	$(BIN)/coham corpus make out/corpus

# The bound on a 1 h log at 100 Hz: time and memory.
bench-bound: install
	$(BIN)/python benchmarks/bench_bound.py

bench-sim: install
	$(BIN)/python benchmarks/bench_sim.py

bench-py: install
	$(BIN)/python benchmarks/bench_cue.py

# The command line's fixed cost: `coham --version`, `--help`, `cue`/`summary` on a tiny log.
bench-cli: install
	$(BIN)/python benchmarks/bench_cli_startup.py

golden: install
	$(BIN)/python tools/gen_golden.py

# Bless a change of the numbers: rewrite testdata/golden/snapshots.csv (the hash of every output
# column of the golden cases) from the core; commit it with the reason. The Rust, C ABI, server
# and Python tests check the file.
snapshots:
	COHAM_BLESS=1 cargo test -q -p coham-core --test snapshots
	@git diff --stat -- testdata/golden/snapshots.csv

# The Python tests again where machines differ: long TMPDIR, COLUMNS unset/40/200, then the whole
# suite as another user with a read-only home, C locale, no network (needs root; .ci/run runs it).
test-env: install
	tools/ci_environments.sh

header:
	COHAM_BLESS=1 cargo test -p coham-capi --test header

clean:
	rm -rf $(VENV) target examples/c/build out
