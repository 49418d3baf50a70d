#!/usr/bin/env bash
# From a fresh clone to passing tests in one command (what CI runs, `.ci/run`):
#   1. installs what the tests need: the DejaVu font (PNG charts), chromium-headless-shell
#      (the report test opens its index.html in it) and, for a system Python
#      without it, python3-venv, through apt (as root, or with passwordless sudo); a Python
#      virtual environment `.venv/` with mpmath (the reference scripts), the repository's
#      Python package with its test extras (`pip install ./python[test]`: mcap, numpy, pandas,
#      pytest, xarray) and matplotlib (its example);
#   2. checks formatting and lints: `cargo fmt --all --check`, `cargo clippy --workspace
#      --all-targets -- -D warnings`;
#   3. builds the binaries and runs every test: `cargo build --release --workspace --bins`,
#      `cargo test --release --workspace`;
#   4. runs the Python package's tests (pytest python/tests) against the binaries just built.
# It needs no input, is safe to re-run (installed pieces are skipped), and stops at the first
# failure. The tests find the venv's interpreter through GRANULAR_PYTHON.
set -euo pipefail
cd "$(dirname "$0")/../.."

step() { printf '\n== %s\n' "$*"; }

# --- 1. system packages --------------------------------------------------------------------
need=()
if [ ! -f /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf ] \
  && ! { command -v fc-list >/dev/null && fc-list 2>/dev/null | grep -qi 'DejaVu Sans'; }; then
  need+=(fonts-dejavu-core)
fi
# a real headless browser: the report test opens index.html in it
if ! command -v chromium-headless-shell >/dev/null && ! command -v chromium >/dev/null; then
  need+=(chromium-headless-shell)
fi
if ! command -v python3 >/dev/null; then
  need+=(python3 python3-venv)
elif [ ! -x .venv/bin/python3 ] && ! python3 -c 'import ensurepip, venv' 2>/dev/null; then
  need+=(python3-venv)
fi
if ((${#need[@]})); then
  step "apt-get install ${need[*]}"
  if [ "$(id -u)" -eq 0 ]; then
    sudo=()
  elif command -v sudo >/dev/null && sudo -n true 2>/dev/null; then
    sudo=(sudo -n)
  else
    echo "error: missing system packages: ${need[*]}; install them (as root: apt-get install ${need[*]}) and re-run" >&2
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  "${sudo[@]}" apt-get update -qq </dev/null
  "${sudo[@]}" apt-get install -y -qq "${need[@]}" </dev/null >/dev/null
fi

# --- 1b. the Python environment ------------------------------------------------------------
if [ ! -x .venv/bin/python3 ]; then
  step "python3 -m venv .venv"
  python3 -m venv .venv
fi
if ! .venv/bin/python3 -c 'import mcap, numpy, mpmath, pandas, pytest, xarray, matplotlib, granular' 2>/dev/null; then
  step "pip install mpmath matplotlib ./python[test] (into .venv: the package with mcap, numpy, pandas, pytest, xarray)"
  .venv/bin/python3 -m pip install --quiet --disable-pip-version-check mpmath matplotlib "./python[test]" </dev/null
fi
GRANULAR_PYTHON="$(pwd)/.venv/bin/python3"
export GRANULAR_PYTHON

# --- 2. formatting and lints ---------------------------------------------------------------
step "cargo fmt --all --check"
cargo fmt --all --check
step "cargo clippy --release --workspace --all-targets -- -D warnings"
cargo clippy --release --workspace --all-targets -- -D warnings

# --- 3. build and test ---------------------------------------------------------------------
step "cargo build --release --workspace --bins && cargo test --release --workspace"
cargo build --release --workspace --bins
cargo test --release --workspace

# --- 4. the Python package against the binaries just built ---------------------------------
step "pytest python/tests (the Python package against files the binary writes)"
# PYTHONPATH: the checkout's package, not the copy pip installed (which may be older)
PYTHONPATH="$(pwd)/python" GRANULAR_BIN="$(pwd)/target/release" .venv/bin/python3 -m pytest -q python/tests

# --- 5. the fault and bad-input sweep, quick form (every bad-input case, one fault of each kind)
step "scripts/ci/fault_sweep.py --quick"
# the whole table goes to target/fault-sweep.txt; the failures and the summary are printed
if .venv/bin/python3 scripts/ci/fault_sweep.py --quick >target/fault-sweep.txt 2>&1; then
  tail -n 1 target/fault-sweep.txt
else
  grep -E "FAIL|cases \(" target/fault-sweep.txt || tail -n 40 target/fault-sweep.txt
  exit 1
fi
