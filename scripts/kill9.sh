#!/usr/bin/env bash
# A longer kill -9 campaign than the test's 20 trials: the same test
# (tests/tests/system/reliability/kill9.rs) with more trials, each a real-time recording killed at a
# random moment and read back by the recorder's reader and the analyzer.
#
#   scripts/kill9.sh            # 200 trials (≈ 4 min)
#   scripts/kill9.sh 1000 42    # 1000 trials, seed 42 (a failure prints the seed to rerun with)
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
export MINIBOT_KILL9_TRIALS="${1:-200}"
[ -n "${2:-}" ] && export MINIBOT_KILL9_SEED="$2"
# The test runs the built binaries.
cargo build -q -p recorder -p analyzer
cargo test -q -p minibot-tests --test system -- reliability::kill9 --nocapture
