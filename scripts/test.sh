#!/usr/bin/env bash
# The one test command (README, .ci/run): installs what the tests need, runs every test of the
# workspace, then cross-builds the recorder for the Pi and runs its tests under qemu-user.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
export CARGO_TERM_COLOR="${CARGO_TERM_COLOR:-never}"
# A clean CI build gains nothing from incremental state and would write gigabytes of it.
if [[ "${CI:-}" == true ]]; then
    export CARGO_INCREMENTAL="${CARGO_INCREMENTAL:-0}"
fi

scripts/setup.sh
echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo test --workspace"
cargo test --workspace --locked
echo "== recorder for the Pi (cross-build, tests under qemu-user)"
scripts/cross-pi.sh
