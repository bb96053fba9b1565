#!/usr/bin/env bash
# Bytes on disk per tick and what each field costs (issue 15's goal: a moving recording at the
# defaults, <= 64 B per tick with message indexes). Records SECS (default 20) of `--profile sine
# --amplitude 0.4` at the default 500 Hz in real time on the sim leg (release build), then
# re-encodes it without each field and with the other variants, and times the writer's MCAP + zstd
# per zstd level (recorder/benches/bytes_per_tick.rs).
#
#   scripts/bytes-per-tick.sh [SECS] [RUN.mcap]     (an existing RUN.mcap is measured as it is)
set -euo pipefail
cd "$(dirname "$0")/.."
secs="${1:-20}"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
file="${2:-}"
if [ -z "$file" ]; then
    # Without the rerun feature (the file is the same; rerun is the heaviest build).
    cargo build --release -q -p recorder --no-default-features --features live --bin recorder
    dir="$CARGO_TARGET_DIR/bench-bytes"
    mkdir -p "$dir"
    file="$dir/sine-500hz-${secs}s.mcap"
    rm -f "$file"
    "$CARGO_TARGET_DIR/release/recorder" --backend sim --quiet --profile sine --amplitude 0.4 \
        --duration "$secs" --out "$file"
fi
# Without the rerun feature: the bench needs none of it, and it is the heaviest build.
cargo bench -q -p recorder --no-default-features --features live --bench bytes_per_tick -- "$(realpath "$file")"
