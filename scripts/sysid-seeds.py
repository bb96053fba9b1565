#!/usr/bin/env python3
"""How many of the 15 drive parameters 30 s of `--profile sysid` identifies, on sim legs drawn
with seeds no test uses (issue 13: "at least 12 of 15 within 5 % on unseen seeds").

For each seed: `recorder --profile sysid --duration 30 --seed S` on the sim leg (the profile's
default amplitude, the duty limit, unless `--amplitude` is given), then `analyzer fit` with the
plant's link masses given (as weighed; read from the file's `sim_truth`), and the count the
plant tests use (tests/plant/test_fit.py `drive_accuracy`): a parameter counts when the fit calls
it identifiable and it is within 5 % of the plant's value. Prints one row per seed with each
miss, then the distribution.

    scripts/sysid-seeds.py [--seeds 11-20] [--amplitude A] [--sim-friction LEVEL]
                           [--sim-delay-s S] [--bin-dir DIR] [-- extra analyzer-fit options]

Files go to target/sysid-seeds/ (recordings reused when present). Needs the release binaries
(`cargo build --release -p analyzer -p recorder`) or `--bin-dir`, and the PyPI `mcap` reader.
Each seed takes 15–30 s at `coulomb_viscous`, a few minutes with `--friction auto`.
"""
import argparse
import json
import os
import statistics
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "plant"))
# The plant tests' own count, runner and masses file.
from test_fit import drive_accuracy, run, truth, write_masses  # noqa: E402


def seeds(text):
    first, _, last = text.partition("-")
    return list(range(int(first), int(last or first) + 1))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=seeds, default=seeds("11-20"), help="first-last (default 11-20)")
    ap.add_argument("--amplitude", help="sysid amplitude (default: the profile's, the duty limit)")
    ap.add_argument("--sim-friction", default="coulomb_viscous")
    ap.add_argument("--sim-delay-s")
    ap.add_argument("--bin-dir", type=Path,
                    default=Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target")) / "release")
    ap.add_argument("fit_args", nargs="*", help="after --: passed on to analyzer fit")
    args = ap.parse_args()
    work = REPO / "target" / "sysid-seeds"
    work.mkdir(parents=True, exist_ok=True)
    record_args = ["--profile", "sysid", "--duration", "30", "--sim-friction", args.sim_friction]
    if args.amplitude:
        record_args += ["--amplitude", args.amplitude]
    if args.sim_delay_s:
        record_args += ["--sim-delay-s", args.sim_delay_s]
    tag = "-".join(a.lstrip("-") for a in record_args[2:])
    counts = []
    for seed in args.seeds:
        recording = work / f"seed{seed}-{tag}.mcap"
        if not recording.exists():
            run(args.bin_dir / "recorder", "--backend", "sim", "--sim-fast", "--quiet",
                "--seed", seed, "--out", recording, *record_args)
        t = truth(recording)
        masses = write_masses(t, work / f"seed{seed}.masses.toml")
        result = json.loads(run(args.bin_dir / "analyzer", "fit", recording, "--params", masses,
                                "--out", work / f"seed{seed}.params.toml", "--json",
                                *args.fit_args))
        good, errors = drive_accuracy(result, t)
        counts.append(good)
        misses = ", ".join(f"{k} {e:+.1f} %{'' if ok else ' (not identifiable)'}"
                           for k, (e, ok) in errors.items() if not (ok and abs(e) < 5.0))
        print(f"seed {seed}: {good}/15 within 5 %; misses: {misses or 'none'}", flush=True)
    print(f"{len(counts)} seeds: {sorted(counts)}; median {statistics.median(counts)}, "
          f"min {min(counts)}; {sum(c >= 12 for c in counts)} of {len(counts)} reach 12")


if __name__ == "__main__":
    main()
