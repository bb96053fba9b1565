#!/usr/bin/env bash
# Soak: one long recording of the sim leg at 1 kHz, the recorder's resident memory sampled
# throughout, then the file read back by `analyzer info` to count what reached the disk.
#
#   scripts/soak.sh                 # 1 h of ticks at 1 kHz on the virtual clock (--sim-fast): 3.6 M ticks
#   scripts/soak.sh --real-time     # the same hour in real time, as on the robot (drops are possible there)
#   scripts/soak.sh [--real-time] SECS [RATE_HZ] [OUT.mcap]
#   SOAK_CONFIG=leg.toml scripts/soak.sh --real-time   # e.g. a longer watchdog on a loaded machine
#   SOAK_SPLIT_SECS=600 scripts/soak.sh                # with --split-secs: parts of 10 min each
#
# Prints RSS (VmRSS, kB) at 5 %, 50 % and 100 % of the run and its peak (VmHWM), the ticks the
# recorder says it ran (run_end `ticks`), the ticks it counted as dropped (run_end
# `dropped_records`) and the ticks `analyzer info` reads from the file. Not part of CI (too long);
# tests/tests/system/reliability/soak.rs is the short variant that is.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"

mode=(--sim-fast)
if [ "${1:-}" = "--real-time" ]; then
    mode=()
    shift
fi
secs="${1:-3600}"
rate="${2:-1000}"
out="${3:-$CARGO_TARGET_DIR/soak/soak.mcap}"
mkdir -p "$(dirname "$out")"

# Without the viewer features: the soak measures the loop and the writer, which need neither.
cargo build --release -q -p recorder --no-default-features
cargo build -q -p analyzer
recorder="$CARGO_TARGET_DIR/release/recorder"
analyzer="$CARGO_TARGET_DIR/debug/analyzer"

samples="$out.rss"
: >"$samples"
start=$(date +%s.%N)
config=()
[ -n "${SOAK_CONFIG:-}" ] && config=(--config "$SOAK_CONFIG")
[ -n "${SOAK_SPLIT_SECS:-}" ] && config+=(--split-secs "$SOAK_SPLIT_SECS")
rm -f "${out%.mcap}"-[0-9][0-9][0-9][0-9]*.mcap
"$recorder" --backend sim "${mode[@]}" "${config[@]}" --quiet --duration "$secs" --rate "$rate" \
    --profile chirp --amplitude 0.4 --frequency 0.2 --chirp-to 5 --out "$out" 2>"$out.stderr" &
pid=$!
# One sample a second (the virtual-clock run is short: every 0.05 s).
period=1
[ ${#mode[@]} -gt 0 ] && period=0.05
while kill -0 "$pid" 2>/dev/null; do
    if rss=$(awk '/^VmRSS/ {print $2}' "/proc/$pid/status" 2>/dev/null) && [ -n "$rss" ]; then
        hwm=$(awk '/^VmHWM/ {print $2}' "/proc/$pid/status" 2>/dev/null || echo 0)
        echo "$(date +%s.%N) $rss $hwm" >>"$samples"
    fi
    sleep "$period"
done
status=0
wait "$pid" || status=$?
end=$(date +%s.%N)
cat "$out.stderr"
if [ "$status" -ne 0 ]; then
    echo "soak: recorder exited with $status" >&2
    exit 1
fi

# One file, or the parts of a split run (run_end of the last part has the run's totals).
files=("$out")
[ -n "${SOAK_SPLIT_SECS:-}" ] && files=("${out%.mcap}"-[0-9][0-9][0-9][0-9]*.mcap)
ticks_in_file=0
for f in "${files[@]}"; do
    info=$("$analyzer" info --all "$f")
    ticks_in_file=$((ticks_in_file + $(awk '/^ticks:/ {print $2}' <<<"$info")))
done
echo "soak: ${#files[@]} file(s)"
ran=$(awk '$1 == "ticks" && $2 == "=" {print $3}' <<<"$info")
dropped=$(awk '$1 == "dropped_records" && $2 == "=" {print $3}' <<<"$info")
overruns=$(awk '$1 == "overruns" && $2 == "=" {print $3}' <<<"$info")
late=$(awk '$1 == "worst_lateness_nanos" && $2 == "=" {print $3}' <<<"$info")
echo "soak: run_end overruns $overruns (ticks later than one period), worst lateness $late ns"
clock=real-time
[ ${#mode[@]} -gt 0 ] && clock=virtual
python3 - "$samples" "$start" "$end" "$secs" "$rate" "$ticks_in_file" "$ran" "$dropped" "$out" "$clock" <<'PY'
import sys
path, start, end, secs, rate, in_file, ran, dropped, out, clock = sys.argv[1:]
rows = [tuple(float(x) for x in l.split()) for l in open(path) if l.strip()]
if not rows:
    sys.exit("soak: no RSS samples")
def at(frac):
    i = min(len(rows) - 1, int(frac * (len(rows) - 1)))
    return int(rows[i][1])
expected = round(float(secs) * float(rate))
print(f"soak: {secs} s at {rate} Hz ({clock} clock), wall time {float(end) - float(start):.1f} s, {len(rows)} RSS samples")
print(f"soak: RSS kB at 5 % {at(0.05)}, 50 % {at(0.5)}, 100 % {at(1.0)}; peak (VmHWM) {int(max(r[2] for r in rows))}")
print(f"soak: ticks expected {expected}, run_end ticks {ran}, run_end dropped_records {dropped}, ticks read from the file {in_file}")
ok = int(ran) == expected and int(dropped) == 0 and int(in_file) == expected
print(f"soak: {'OK' if ok else 'FAILED'}: {'zero' if ok else 'some'} ticks lost; file {out}")
sys.exit(0 if ok else 1)
PY
