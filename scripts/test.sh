#!/usr/bin/env bash
# The one test command (README, .ci/run): installs what the tests need, runs every test of the
# workspace, then cross-builds the recorder for the Pi and runs its tests under qemu-user.
set -euo pipefail
# Each section's banner starts with the seconds since the start (where CI's 90 minutes go).
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
export CARGO_TERM_COLOR="${CARGO_TERM_COLOR:-never}"
# A clean CI build gains nothing from incremental state and would write gigabytes of it.
if [[ "${CI:-}" == true ]]; then
    export CARGO_INCREMENTAL="${CARGO_INCREMENTAL:-0}"
fi

# Free disk before and after: a cold build writes ~4.5 GB to target/ (CI once ran out of disk).
df -h . | tail -n 1 | awk '{print "== disk: " $4 " free of " $2 " before the build"}' || true
scripts/setup.sh
echo "== [${SECONDS} s] cargo fmt --check"
cargo fmt --all -- --check
echo "== [${SECONDS} s] cargo clippy (every target, warnings are errors)"
cargo clippy --workspace --all-targets --locked -- -D warnings
echo "== [${SECONDS} s] cargo clippy of the Pi build's features (rppal, gpiocdev; no rerun)"
cargo clippy -p recorder --no-default-features --features rpi,live --all-targets --locked -- -D warnings
echo "== [${SECONDS} s] no import cycle between the top-level modules of a crate (docs/ARCHITECTURE.md)"
python3 scripts/module-cycles.py
echo "== [${SECONDS} s] the fuzz crate builds (its own workspace; fuzzing itself is scripts/fuzz.sh)"
cargo check --manifest-path fuzz/Cargo.toml --locked
echo "== [${SECONDS} s] cargo test --workspace"
cargo test --workspace --locked
echo "== [${SECONDS} s] tests/plant: the MuJoCo plant's own validation (uses target/debug/recorder)"
python3 tests/plant/test_plant.py
echo "== [${SECONDS} s] tests/plant: analyzer fit against MuJoCo plant draws (issue 13's criteria; ~25 min on two cores)"
python3 tests/plant/test_fit.py
echo "== [${SECONDS} s] recorder for the Pi (cross-build, tests under qemu-user)"
scripts/cross-pi.sh
echo "== [${SECONDS} s] done"
df -h . | tail -n 1 | awk '{print "== disk: " $4 " free after the build"}' || true
