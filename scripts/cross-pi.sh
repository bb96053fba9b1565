#!/usr/bin/env bash
# Cross-build the recorder with `--no-default-features --features rpi,live` for 64- and 32-bit Raspberry
# Pi OS and run its tests under qemu-user. Installs what it needs; safe to
# re-run. Usage: scripts/cross-pi.sh [--no-test]
set -euo pipefail
cd "$(dirname "$0")/.."

TARGETS=(aarch64-unknown-linux-gnu armv7-unknown-linux-gnueabihf)
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
RUN_TESTS=1
[[ "${1:-}" == "--no-test" ]] && RUN_TESTS=0

need_apt=()
for pkg in gcc-aarch64-linux-gnu gcc-arm-linux-gnueabihf qemu-user libc6-dev-arm64-cross libc6-dev-armhf-cross; do
    dpkg -s "$pkg" >/dev/null 2>&1 || need_apt+=("$pkg")
done
if ((${#need_apt[@]})); then
    echo "cross-pi: installing ${need_apt[*]}"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need_apt[@]}" >/dev/null
fi
installed_targets="$(rustup target list --installed)"
for t in "${TARGETS[@]}"; do
    grep -qx "$t" <<<"$installed_targets" || rustup target add "$t"
done

# cc-rs (zstd-sys) finds the target-prefixed gcc; say it explicitly anyway.
export CC_aarch64_unknown_linux_gnu=aarch64-linux-gnu-gcc
export CC_armv7_unknown_linux_gnueabihf=arm-linux-gnueabihf-gcc

# The Pi build: GPIO and the Foxglove live server, never the desktop-only `rerun` feature.
PI_FEATURES=(--no-default-features --features rpi,live)

for t in "${TARGETS[@]}"; do
    echo "cross-pi: building recorder ${PI_FEATURES[*]} for $t"
    cargo build -p recorder "${PI_FEATURES[@]}" --release --target "$t"
    # rerun and polars must never reach the Pi build.
    if cargo tree -p recorder "${PI_FEATURES[@]}" --target "$t" -e normal --prefix none \
        | grep -Eq '^(rerun|re_[a-z_]+|polars[a-z_-]*) '; then
        echo "cross-pi: rerun/polars in the recorder's dependency tree" >&2
        exit 1
    fi
    file "$CARGO_TARGET_DIR/$t/release/recorder" 2>/dev/null || true
    if ((RUN_TESTS)); then
        case "$t" in
            aarch64-*) runner="qemu-aarch64 -L /usr/aarch64-linux-gnu" ;;
            armv7-*) runner="qemu-arm -L /usr/arm-linux-gnueabihf" ;;
        esac
        echo "cross-pi: testing recorder ${PI_FEATURES[*]} for $t under $runner"
        # Tests that spawn the recorder binary run it through the same qemu.
        # One test at a time: several emulated real-time loops on 2 cores
        # would measure the emulator, not the recorder.
        RECORDER_TEST_RUNNER="$runner" cargo test -p recorder "${PI_FEATURES[@]}" --target "$t" -- --test-threads=1
    fi
done
echo "cross-pi: OK"
