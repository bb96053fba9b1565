#!/usr/bin/env bash
# The main job on the embedded default: 5 s of the simulated leg (a sine sweep on every joint),
# recorded to MCAP, then analysed against the nominal model and shown in Rerun (or saved next to
# the recording when no viewer can start).
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-target/demo/run.mcap}"
mkdir -p "$(dirname "$out")"
python3 -c 'import rerun' 2>/dev/null || python3 -m pip install -q --disable-pip-version-check "rerun-sdk==0.36.3"
cargo build --release -q -p recorder -p analyzer
target/release/recorder --out "$out" --backend sim --sim-fast --duration 5 --profile sine --amplitude 0.4 --frequency 1
target/release/analyzer "$out"
