#!/usr/bin/env bash
# The main job on the embedded default: 5 s of the simulated leg (a sine sweep on every joint),
# recorded to MCAP, then analysed against the nominal model and shown in Rerun (or saved next to
# the recording when no viewer can start).
#
# Usage: scripts/demo.sh [OUT.mcap]        record (default target/demo/run.mcap) and analyse
#        scripts/demo.sh --sample [NAME]   analyse sample_logs/NAME.mcap (default sine), no recording
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${CARGO_TARGET_DIR:-target}/release"
python3 -c 'import rerun' 2>/dev/null || python3 -m pip install -q --disable-pip-version-check "rerun-sdk==0.36.3"
if [[ "${1:-}" == "--sample" ]]; then
    file="sample_logs/${2:-sine}.mcap"
    if [[ ! -f "$file" ]]; then
        echo "demo: no $file; the samples are: $(cd sample_logs && ls -- *.mcap | sed 's/\.mcap$//' | tr '\n' ' ')" >&2
        exit 2
    fi
    # Analysed as a copy in target/demo/: a saved .rrd lands beside it, not in sample_logs/.
    mkdir -p target/demo
    cp "$file" target/demo/
    cargo build --release -q -p analyzer
    exec "$bin/analyzer" "target/demo/$(basename "$file")"
fi
out="${1:-target/demo/run.mcap}"
mkdir -p "$(dirname "$out")"
cargo build --release -q -p recorder -p analyzer
"$bin/recorder" --out "$out" --backend sim --sim-fast --duration 5 --profile sine --amplitude 0.4 --frequency 1
"$bin/analyzer" "$out"
