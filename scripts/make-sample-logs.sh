#!/usr/bin/env bash
# Regenerates every file in sample_logs/: the recordings of the simulated leg and, per file,
# <name>.summary.json written by the independent Python reader (tests/py/read_mcap.py, PyPI mcap),
# not by our Rust code. tests/tests/system/readers checks the files against those summaries.
#
# Deterministic: every run is on the sim's virtual clock (--sim-fast) with a fixed seed and a fixed
# start time (--sim-start-unix-nanos), and the recorder is called by name from inside the output
# folder, so the command line stored in the file does not depend on where the checkout is. Running
# it twice on one machine gives byte-identical files (`--check` does that and compares). Another
# machine's libm may round a sin/cos differently in the last bit; the summaries do not change then.
#
# Usage: scripts/make-sample-logs.sh [OUT_DIR]   (default sample_logs)
#        scripts/make-sample-logs.sh --check     (twice into temporary folders; must be identical)
set -euo pipefail
cd "$(dirname "$0")/.."
root="$PWD"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target}"

if [[ "${1:-}" == "--check" ]]; then
    tmp="$(mktemp -d)"
    trap 'rm -rf "$tmp"' EXIT
    "$0" "$tmp/a" >/dev/null
    "$0" "$tmp/b" >/dev/null
    diff -r "$tmp/a" "$tmp/b"
    echo "make-sample-logs: two runs gave identical files:"
    (cd "$tmp/a" && sha256sum ./*)
    exit 0
fi

out="${1:-sample_logs}"
mkdir -p "$out"
out="$(cd "$out" && pwd)"
cargo build -q -p recorder -p analyzer
bin="$CARGO_TARGET_DIR/debug"

# 2026-01-01T00:00:00Z: the wall-clock start of every sample run.
START_UNIX_NANOS=1767225600000000000

# record NAME SECONDS RECORDER-OPTIONS...: one sample run, seed 1, 500 Hz (the default config).
record() {
    local name="$1" secs="$2"
    shift 2
    (cd "$out" && PATH="$bin:$PATH" recorder --out "$name.mcap" --backend sim --sim-fast --quiet \
        --seed 1 --sim-start-unix-nanos "$START_UNIX_NANOS" --duration "$secs" "$@")
}

rm -f "$out"/*.mcap "$out"/*.summary.json

# A sine on every joint, a different frequency on each.
record sine 8 --profile sine --amplitude 0.4 --frequency 0.5,1,2
# Duty steps from 0 to 0.3 on every joint at 0.5 s.
record step 3 --profile step --amplitude 0.3 --step-time 0.5
# The paper's zero-torque drop (Table IV: q0 = (0, -pi, 0), planar) in the spatial convention:
# q0 = (0, pi/2, 0), every link horizontal, released at rest with zero duty (see sample_logs/README.md).
record zero_torque_drop 5 --profile zero --sim-initial-q 0,1.5707963267948966,0
# System identification: the recorder's sysid excitation (multisine per joint with rests), 20 s
# (four 5 s cycles at four levels), amplitude 0.5: what `analyzer fit` is tested on.
record sysid 20 --profile sysid --amplitude 0.5

# A crash mid-write: a real recording cut in the middle of the chunk that holds its middle byte
# (chunk offsets from the Python reader's chunk index, not from our code).
record truncated-source 3 --profile sine --amplitude 0.4 --frequency 1
python3 - "$out/truncated-source.mcap" "$out/truncated.mcap" <<'PY'
import sys
from mcap.reader import make_reader

src, dst = sys.argv[1], sys.argv[2]
with open(src, "rb") as f:
    data = f.read()
    f.seek(0)
    chunks = sorted(make_reader(f).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset)
middle = len(data) // 2
chunk = next(c for c in chunks if c.chunk_start_offset + c.chunk_length > middle)
cut = chunk.chunk_start_offset + chunk.chunk_length // 2
with open(dst, "wb") as f:
    f.write(data[:cut])
print(f"truncated.mcap: {cut} of {len(data)} bytes, cut in chunk {chunks.index(chunk) + 1} of {len(chunks)}")
PY
rm "$out/truncated-source.mcap"

for file in "$out"/*.mcap; do
    python3 "$root/tests/py/read_mcap.py" "$file" --out "${file%.mcap}.summary.json"
done
du -cb "$out"/*.mcap "$out"/*.summary.json | tail -1 | awk '{print "make-sample-logs: " $1 " bytes in all"}'
