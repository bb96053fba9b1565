#!/usr/bin/env bash
# The analyzer on a generated 1-hour, 1 kHz, one-leg log (3.6 M ticks): end to end with --save
# (read, simulate, align, metrics, .rrd) with its peak memory, and the Python baseline (PyPI mcap
# reader + pandas, read and align only) on the same file, with the ratio.
#
#   analyzer/benches/hour_log.sh [SECONDS=3600]
set -euo pipefail
cd "$(dirname "$0")/../.."
secs="${1:-3600}"
dir=target/bench-hour
mkdir -p "$dir"
cargo build --release -q -p recorder -p analyzer
log="$dir/hour-${secs}s.mcap"
if [ ! -s "$log" ]; then
    echo "generating $log ($secs s at 1 kHz on the sim leg)"
    /usr/bin/time -f "recorder: %e s wall, %M KiB peak" target/release/recorder --out "$log" --backend sim --sim-fast \
        --rate 1000 --duration "$secs" --profile sine --amplitude 0.4 --frequency 0.5 --quiet
fi
ls -l "$log"
echo "== analyzer end to end (--save)"
/usr/bin/time -f "analyzer_wall_secs=%e analyzer_peak_kib=%M" target/release/analyzer "$log" --save "$dir/hour.rrd" -v 2>&1 \
    | tee "$dir/analyzer.out" | grep -vE '^\s*$'
ls -l "$dir/hour.rrd"
echo "== python baseline (read and align only)"
python3 analyzer/benches/read_align_baseline.py "$log" | tee "$dir/python.out"
rust_total=$(grep -o 'analyzer_wall_secs=[0-9.]*' "$dir/analyzer.out" | cut -d= -f2)
rust_read_align=$(grep -o "read=[0-9.]*" "$dir/analyzer.out" | head -1 | cut -d= -f2)
python=$(grep -o 'python_read_align_secs=[0-9.]*' "$dir/python.out" | cut -d= -f2)
python3 - "$rust_total" "$rust_read_align" "$python" <<'PY'
import sys
total, read_align, py = map(float, sys.argv[1:])
# The analyzer aligns while it simulates (Hermite interpolation inside the replay), so its nearest
# comparable stage is `read`; the end-to-end figure also contains the simulation, metrics and .rrd.
print(f"ratio python read+align / analyzer read: {py / read_align:.1f}x")
print(f"ratio python read+align / analyzer end to end: {py / total:.1f}x")
PY
