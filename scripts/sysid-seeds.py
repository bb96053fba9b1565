#!/usr/bin/env python3
"""How many of the 15 drive parameters 30 s of `--profile sysid` identifies, on sim legs drawn
with seeds no test uses (issue 13: "at least 12 of 15 within 5 % on unseen seeds"), or on the
MuJoCo leg drawn with those seeds, in the recorder's loop (`--plant mujoco`).

For each seed: `recorder --profile sysid --duration 30 --seed S` on the sim leg (the profile's
default amplitude, the duty limit, unless `--amplitude` is given), then `analyzer fit` with the
plant's link masses given (as weighed; read from the file's `sim_truth` or `plant_truth`), and
the count the
plant tests use (tests/plant/test_fit.py `drive_accuracy`): a parameter counts when the fit calls
it identifiable and it is within 5 % of the plant's value. Prints one row per seed with each
miss, then the distribution.

    scripts/sysid-seeds.py [--seeds 11-20] [--amplitude A] [--sim-friction LEVEL]
                           [--sim-delay-s S] [--plant sim|mujoco] [--plant-set KEY=VALUE]
                           [--bin-dir DIR]
                           [-- extra analyzer-fit options]

With `--plant mujoco` the recorder runs `--sim-plant 'python3 tests/plant/plant_server.py --seed
S'`: the MuJoCo leg of tests/plant in the loop, so the recorder's soft limits hold it as they hold
the sim leg (its dry friction has a breakaway: pass `-- --friction auto` to fit the ladder). A row
then also gives the time each joint spent against a hard stop (from the plant's summary).

Files go to target/sysid-seeds/ (recordings reused when present). Needs the release binaries
(`cargo build --release -p analyzer -p recorder`) or `--bin-dir`, and the PyPI `mcap` reader.
Each seed takes 15–30 s at `coulomb_viscous`, a few minutes with `--friction auto`.
"""
import argparse
import json
import os
import shlex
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
    ap.add_argument("--plant", choices=("sim", "mujoco"), default="sim",
                    help="the recorder's sim leg (default) or the MuJoCo leg in its loop")
    ap.add_argument("--plant-set", action="append", default=[], metavar="KEY=VALUE",
                    help="with --plant mujoco: a plant parameter (plant_server.py --set)")
    ap.add_argument("--bin-dir", type=Path,
                    default=Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target")) / "release")
    ap.add_argument("fit_args", nargs="*", help="after --: passed on to analyzer fit")
    args = ap.parse_args()
    work = REPO / "target" / "sysid-seeds"
    work.mkdir(parents=True, exist_ok=True)
    record_args = ["--profile", "sysid", "--duration", "30"]
    if args.plant == "sim":
        record_args += ["--sim-friction", args.sim_friction]
        if args.sim_delay_s:
            record_args += ["--sim-delay-s", args.sim_delay_s]
    if args.amplitude:
        record_args += ["--amplitude", args.amplitude]
    tag = "-".join([args.plant, *(a.lstrip("-") for a in record_args[2:]), *args.plant_set])
    counts = []
    for seed in args.seeds:
        recording = work / f"seed{seed}-{tag}.mcap"
        summary = recording.with_suffix(".plant.json")
        plant_args = []
        if args.plant == "mujoco":
            server = REPO / "tests" / "plant" / "plant_server.py"
            plant_args = ["--sim-plant", f"{shlex.quote(sys.executable)} {shlex.quote(str(server))}"
                          f" --seed {seed} --summary {shlex.quote(str(summary))}"
                          + "".join(f" --set {shlex.quote(kv)}" for kv in args.plant_set)]
        if not recording.exists():
            run(args.bin_dir / "recorder", "--backend", "sim", "--sim-fast", "--quiet",
                "--seed", seed, "--out", recording, *record_args, *plant_args)
        t = truth(recording)
        masses = write_masses(t, work / f"seed{seed}-{tag}.masses.toml")
        stdout = run(args.bin_dir / "analyzer", "fit", recording, "--params", masses,
                     "--out", work / f"seed{seed}-{tag}.params.toml", "--json", *args.fit_args)
        (work / f"seed{seed}-{tag}.fit.json").write_text(stdout)  # every level, to look at
        result = json.loads(stdout)
        good, errors = drive_accuracy(result, t)
        counts.append(good)
        misses = ", ".join(f"{k} {e:+.1f} %{'' if ok else ' (not identifiable)'}"
                           for k, (e, ok) in errors.items() if not (ok and abs(e) < 5.0))
        stops = ""
        if args.plant == "mujoco":
            contact = json.loads(summary.read_text())["stop_contact_s"]
            stops = f" (against a stop {'/'.join(f'{c:.3g}' for c in contact)} s)"
        level = result["ladder"]["chosen"]
        print(f"seed {seed}: {good}/15 within 5 % at {level}{stops}; misses: {misses or 'none'}",
              flush=True)
    print(f"{len(counts)} seeds: {sorted(counts)}; median {statistics.median(counts)}, "
          f"min {min(counts)}; {sum(c >= 12 for c in counts)} of {len(counts)} reach 12")


if __name__ == "__main__":
    main()
