# ARAP++ UV — the two commands a user needs are `make demo` and `make test`.
# Every target installs what it needs, so they work on a fresh machine.

SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(VENV)/bin/pip
MESH ?=
OUT ?= out

.PHONY: demo demo-core test lint rust-test py-test deps venv sys-deps wheel develop extension bench compare clean demo-blender

## ---- set-up ---------------------------------------------------------------

# bpy needs X11/GL client libraries; install them when missing (root, Debian).
SYS_LIBS := libx11-6 libxrender1 libxfixes3 libxi6 libxkbcommon0 libsm6 libgl1
sys-deps:
	@missing=""; for p in $(SYS_LIBS); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing$$missing"; \
	  if [ "$$(id -u)" = 0 ]; then apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing; \
	  else sudo apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing; fi; \
	fi

$(VENV)/.stamp: requirements-dev.txt
	$(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip
	$(PIP) install -q -r requirements-dev.txt
	touch $@

venv: $(VENV)/.stamp

deps: sys-deps venv

## ---- Rust -----------------------------------------------------------------

rust-test:
	cargo test --release --workspace --exclude arappp-py

## ---- Python package (arappp) ----------------------------------------------

# abi3 wheel (CPython >= 3.11) tagged manylinux_2_28, as bpy's wheels are.
# zig (the ziglang wheel in requirements-dev.txt) links against glibc 2.28
# symbol versions, so the tag is true on this newer-glibc host; maturin's
# auditwheel check still verifies it. The zig build has its own target dir
# (target/x86_64-unknown-linux-gnu), so it never invalidates `cargo test`.
WHEEL_SOURCES := pyproject.toml Cargo.toml Cargo.lock \
	$(shell find rust/arappp-core/src rust/arappp-core/Cargo.toml rust/arappp-py python -type f -not -name '*.so' -not -path '*/__pycache__/*' 2>/dev/null)
WHEEL_STAMP := dist/.arappp-wheel

$(WHEEL_STAMP): $(VENV)/.stamp $(WHEEL_SOURCES)
	rm -f dist/arappp-*.whl
	PATH="$(abspath $(VENV))/bin:$$PATH" $(VENV)/bin/maturin build --release --zig \
	  --compatibility manylinux_2_28 --interpreter $(PY) --out dist
	touch $@

wheel: $(WHEEL_STAMP)

# Tests import the installed wheel, the artefact users get, not the source tree.
$(VENV)/.arappp-installed: $(WHEEL_STAMP)
	$(PIP) install -q --force-reinstall --no-deps dist/arappp-*.whl
	touch $@

develop: $(VENV)/.arappp-installed

# pytest exits 5 when it collects no test; that is not a failure of the build.
# PYTEST_ARGS passes options, e.g. PYTEST_ARGS='-m "not large"' leaves out the 1M-face test.
PYTEST_ARGS ?=
py-test: deps develop
	$(PY) -m pytest -ra tests/ $(PYTEST_ARGS); rc=$$?; if [ $$rc = 5 ]; then echo "pytest: no tests collected"; rc=0; fi; exit $$rc

## ---- lint -----------------------------------------------------------------

# Formatting (rustfmt.toml), clippy with warnings as errors on every target of the workspace (the fuzz crate
# is outside it), and ruff ([tool.ruff] in pyproject.toml) on all the Python. None of them rewrites code here.
lint: venv
	cargo fmt --all --check
	cargo clippy --release --workspace --all-targets -- -D warnings
	$(VENV)/bin/ruff check python addon blender_scripts tests

test: lint rust-test py-test

## ---- Blender extension ----------------------------------------------------

# Packs addon/ with the wheel inside, using Blender's own blender_ext.py (build, then validate) from
# the bpy wheel: writes dist/arap_pp_uv-<version>-linux_x64.zip.
extension: deps $(WHEEL_STAMP)
	$(PY) blender_scripts/build_extension.py --wheel-dir dist --output-dir dist

## ---- demo -----------------------------------------------------------------

# The main job: ARAP++ beside Blender's ANGLE_BASED and MINIMUM_STRETCH in headless Blender (the bpy
# module), on Blender's own Suzanne with the seams the demo marks, or on MESH=path (OBJ, OFF, PLY, glTF,
# .blend). Open $(OUT)/index.html first. AUTO_CUT=auto (default) cuts closed input with ARAP++'s auto_cut
# and gives every method that cut; AUTO_CUT=0 stops instead (exit 2); AUTO_CUT=1 is the same as auto.
demo: demo-blender

# The core alone, no Python: its command-line example on a bump it generates (or MESH=path, OBJ/OFF).
demo-core:
	mkdir -p $(OUT)
	cargo run --release -p arappp-core --example unwrap -- $(if $(MESH),$(MESH),@bump) $(OUT)/demo_core.obj

AUTO_CUT ?= auto
demo-blender: deps develop
	mkdir -p $(OUT)
	$(PY) blender_scripts/apps_demo.py $(if $(MESH),$(MESH),@demo) --out-dir $(OUT) --auto-cut $(AUTO_CUT)

## ---- proof: comparison and benchmark -------------------------------------------

# ARAP++ against Blender's three unwraps, xatlas and the baselines on ../shared/meshes (when present) and
# generated surfaces, plus the paper's Tables 1-4: out/compare/report.md, plots, UV layout pictures.
compare: deps develop
	$(PY) blender_scripts/compare.py --out $(OUT)/compare

# Seconds and peak memory from 10k to 1M faces, one process per cell, then every shared mesh against
# Blender's unwraps on the same cut with per-stage seconds, then files per minute of a library run
# (persistent workers against one process per file, and Ray): out/bench/bench.md + bench.png, and the
# report again as docs/BENCH.md (headed by the date and commit), the benchmark page the README links.
# BENCH_ARGS passes options, e.g. BENCH_ARGS="--sizes 10000 100000 --limit 60", "--tables real" or
# "--tables library --library-quick" (the library table on 7 small generated files, well under a minute).
BENCH_ARGS ?=
bench: deps develop
	$(PY) blender_scripts/bench.py --out $(OUT)/bench --docs docs/BENCH.md $(BENCH_ARGS)

