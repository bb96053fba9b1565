#!/usr/bin/env python3
"""The analyzer on an hour at 1 kHz (issue 15's goal), end to end, against the Python baseline.

Makes (or reuses) the 1 h, 1 kHz `--profile sine` recording with the release recorder
(`recorder --backend sim --sim-fast --quiet --rate 1000 --duration 3600 --profile sine`), then
RUNS times, in this order each time, on the same file:
  json    `analyzer FILE --no-rerun --json -v`
  save    `analyzer FILE --save FILE.rrd -v`
  floor   `analyzer FILE --no-rerun --json -v --state-fit 0`: every k-step window predicted from
          the readings at rest, with no state fit. Its report does not measure the model; its
          time is what the pipeline costs without the state fits (reading, the predictions
          themselves, the metrics), so python / floor bounds the ratio any state fit could leave.
  python  `analyzer/benches/read_align_baseline.py FILE` (PyPI mcap + protobuf decoder, numpy
          interp onto a common grid: read and align only)
Wall time (perf_counter around the child) and peak RSS (the child's getrusage via wait4) of each;
prints medians, the ratios python / analyzer and the goals (json <= 2.5 s and >= 20x the
baseline, save <= 5 s and <= 512 MB), and the per-stage table from the `stage_secs name=...`
lines of `-v` (medians; "other" = wall minus the stages: start-up, exit).

Then the scaling: one run of json and save at each of --lengths (seconds of recording at 1 kHz,
default 1 min, 10 min, 1 h, 4 h), with ticks/s and peak RSS per tick.

    scripts/bench-hour.py [--runs 3] [--secs 3600] [--lengths 60,600,3600,14400] [--no-build]

Files go to target/bench-hour/ (reused when present: delete them after a format change).
`--bin-dir DIR` runs the binaries in DIR instead. `--before DIR` also runs DIR's analyzer (an
earlier build) beside this one's (after it in odd runs, before it in even ones), json and save,
in every run, and prints the ratios
this / before of each run's neighbouring pair and their medians: on a machine whose speed drifts
between runs, only neighbours compare. The python / this ratio is likewise taken per run (the
baseline runs right after the analyzer), then the median.
"""
import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

LAST_CPU = 0.0
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
STAGE = re.compile(r"stage_secs (\w+)=([0-9.]+)")
# Inside simulate_align_metrics: open loop and k-step run side by side (their times overlap).
DETAIL = re.compile(r"detail_secs (\w+)=([0-9.]+)")


def run(cmd):
    """(wall s, peak RSS MiB, stdout, stderr) of one child; fails loudly on a non-zero exit. The
    child's CPU time (user + system, s) is kept in LAST_CPU."""
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        start = time.perf_counter()
        child = subprocess.Popen(cmd, stdout=out, stderr=err, text=True)
        _, status, usage = os.wait4(child.pid, 0)
        wall = time.perf_counter() - start
        child.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        stdout, stderr = out.read(), err.read()
    if child.returncode != 0:
        sys.exit(f"{' '.join(cmd)} exited with {child.returncode}:\n{stderr[-2000:]}")
    global LAST_CPU
    LAST_CPU = usage.ru_utime + usage.ru_stime
    return wall, usage.ru_maxrss / 1024.0, stdout, stderr


def recording(target, secs, directory):
    path = os.path.join(directory, f"sine-1khz-{secs}s.mcap")
    if not os.path.exists(path):
        os.makedirs(os.path.dirname(path), exist_ok=True)
        # The default config with a 2 s watchdog: on the virtual clock the loop waits for the
        # writer (backpressure), and an fdatasync on a disk other processes share can take longer
        # than the 0.1 s watchdog, which then stops the run.
        config = os.path.join(directory, "watchdog-2s.toml")
        default = subprocess.run([os.path.join(target, "recorder"), "default-config"], check=True,
                                 capture_output=True, text=True).stdout
        with open(config, "w") as f:
            f.write(re.sub(r"(?m)^watchdog_timeout_secs\s*=.*$", "watchdog_timeout_secs = 2.0",
                           default))
        wall, rss, _, _ = run([os.path.join(target, "recorder"), "--config", config, "--backend",
                               "sim", "--sim-fast", "--quiet", "--rate", "1000", "--duration",
                               str(secs), "--profile", "sine", "--out", path])
        print(f"made {path}: {secs} s at 1 kHz in {wall:.1f} s (recorder peak {rss:.0f} MiB)")
    return path


def analyzer(target, path, mode):
    exe = os.path.join(target, "analyzer")
    if mode == "json":
        cmd = [exe, path, "--no-rerun", "--json", "-v"]
    elif mode == "floor":
        cmd = [exe, path, "--no-rerun", "--json", "-v", "--state-fit", "0"]
    else:
        cmd = [exe, path, "--save", path[:-5] + ".rrd", "-v"]
    wall, rss, _, stderr = run(cmd)
    stages = {name: float(secs) for name, secs in STAGE.findall(stderr)}
    stages["other"] = wall - sum(stages.values())
    stages.update({f"  {name}": float(secs) for name, secs in DETAIL.findall(stderr)})
    # User + system CPU of the child: on a shared machine the wall time swings with the load.
    stages["cpu (user+sys)"] = LAST_CPU
    return wall, rss, stages


def python_baseline(path):
    wall, rss, stdout, _ = run([sys.executable, os.path.join(ROOT, "analyzer", "benches",
                                                             "read_align_baseline.py"), path])
    return wall, rss, stdout.strip().splitlines()[0], LAST_CPU


def med(values):
    return statistics.median(values)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--secs", type=int, default=3600, help="length of the main recording")
    ap.add_argument("--lengths", default="60,600,3600,14400",
                    help="recording lengths for the scaling, s (empty: skip)")
    ap.add_argument("--no-build", action="store_true")
    ap.add_argument("--bin-dir", help="take recorder and analyzer from here (e.g. a copy of an "
                    "earlier build, for a before/after; implies --no-build)")
    ap.add_argument("--before", help="an earlier build's bin dir, run beside this one in every "
                    "run (per-run ratios this / before)")
    ap.add_argument("--dir", default=os.path.join(ROOT, "target", "bench-hour"),
                    help="where the recordings go (one per length, reused)")
    a = ap.parse_args()
    target_dir = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    target = a.bin_dir or os.path.join(target_dir, "release")
    if not (a.no_build or a.bin_dir):
        subprocess.run(["cargo", "build", "--release", "-q", "-p", "recorder", "-p", "analyzer",
                        "--bins"], cwd=ROOT, check=True)

    path = recording(target, a.secs, a.dir)
    ticks = a.secs * 1000
    size = os.path.getsize(path)
    print(f"{path}: {size / 1e6:.1f} MB, {size / ticks:.1f} B/tick, {a.runs} runs "
          f"(json, save, floor, python in turn); load average {os.getloadavg()[0]:.1f}")
    results = {"json": [], "save": [], "floor": [], "python": []}
    before = {"json": [], "save": []}
    for i in range(a.runs):
        for mode in ("json", "save"):
            # With --before, the pair's order alternates between runs: the first command after
            # the Python baseline (1.5 GB) finds less of the file in the page cache.
            if a.before and i % 2 == 1:
                before[mode].append(analyzer(a.before, path, mode))
            results[mode].append(analyzer(target, path, mode))
            if a.before and i % 2 == 0:
                before[mode].append(analyzer(a.before, path, mode))
        results["floor"].append(analyzer(target, path, "floor"))
        wall, rss, line, cpu = python_baseline(path)
        results["python"].append((wall, rss, {"cpu (user+sys)": cpu}))
        j, s, f = results["json"][-1], results["save"][-1], results["floor"][-1]
        print(f"  run {i + 1}: json {j[0]:.2f} s {j[1]:.0f} MiB | save {s[0]:.2f} s {s[1]:.0f} MiB | "
              f"floor {f[0]:.2f} s | python {wall:.2f} s {rss:.0f} MiB ({line})")
        if a.before:
            bj, bs = before["json"][-1], before["save"][-1]
            print(f"         before: json {bj[0]:.2f} s {bj[1]:.0f} MiB | "
                  f"save {bs[0]:.2f} s {bs[1]:.0f} MiB")

    wall = {k: med([r[0] for r in v]) for k, v in results.items()}
    rss = {k: med([r[1] for r in v]) for k, v in results.items()}
    print(f"\nmedians of {a.runs} ({ticks} ticks):")
    print("| command | wall s | peak RSS MiB | Mticks/s | python / this |")
    print("|---|---|---|---|---|")
    for k in ("json", "save", "floor", "python"):
        print(f"| {k} | {wall[k]:.2f} | {rss[k]:.0f} | {ticks / wall[k] / 1e6:.2f} | "
              f"{wall['python'] / wall[k]:.1f}x |")
    per_run = {k: med([p[0] / r[0] for p, r in zip(results["python"], results[k])])
               for k in ("json", "save", "floor")}
    print(f"python / this per run, median: json {per_run['json']:.1f}x, save {per_run['save']:.1f}x, "
          f"floor (no state fits) {per_run['floor']:.1f}x")
    shares = [1 - f[0] / j[0] for f, j in zip(results["floor"], results["json"])]
    print(f"the state fits' share of the json wall time, per run: "
          f"{', '.join(f'{x:.2f}' for x in shares)} (median {med(shares):.2f})")
    if a.before:
        print(f"this / before ({a.before}), per run, json and save right after each other:")
        print("| command | wall ratios | median | CPU ratios | median |")
        print("|---|---|---|---|---|")
        for k in ("json", "save"):
            walls = [r[0] / b[0] for r, b in zip(results[k], before[k])]
            cpus = [r[2]["cpu (user+sys)"] / b[2]["cpu (user+sys)"]
                    for r, b in zip(results[k], before[k])]
            print(f"| {k} | {', '.join(f'{x:.3f}' for x in walls)} | {med(walls):.3f} "
                  f"| {', '.join(f'{x:.3f}' for x in cpus)} | {med(cpus):.3f} |")
    goals = [
        ("json <= 2.5 s", wall["json"] <= 2.5),
        ("json >= 20x python", per_run["json"] >= 20),
        ("save <= 5 s", wall["save"] <= 5),
        ("save <= 512 MB", rss["save"] * 1024 * 1024 <= 512e6),
    ]
    print("goals: " + ", ".join(f"{g} {'met' if ok else 'NOT met'}" for g, ok in goals))
    print(f"without the state fits (floor): python / floor {per_run['floor']:.1f}x, so 20x is "
          f"{'within' if per_run['floor'] >= 20 else 'beyond'} reach of the pipeline's other work")

    names = []
    for mode in ("json", "save", "floor"):
        for r in results[mode]:
            names += [n for n in r[2] if n not in names]
    print("\nper stage (analyzer -v `stage_secs`, medians, s):")
    print("| stage | json | save | floor | python |")
    print("|---|---|---|---|---|")
    columns = ("json", "save", "floor", "python")
    for n in names:
        cells = [med([r[2].get(n, 0.0) for r in results[m]]) for m in columns]
        print("| " + n + " | " + " | ".join(f"{c:.3f}" for c in cells) + " |")

    lengths = [int(x) for x in a.lengths.split(",") if x.strip()]
    if lengths:
        print("\nscaling (one run each):")
        print("| length | ticks | file MB | json s | json Mticks/s | json MiB | json B/tick "
              "| read s | save s | save MiB | save B/tick |")
        print("|---|---|---|---|---|---|---|---|---|---|---|")
        for secs in lengths:
            p = recording(target, secs, a.dir)
            n = secs * 1000
            jw, jr, js = analyzer(target, p, "json")
            sw, sr, _ = analyzer(target, p, "save")
            print(f"| {secs} s | {n} | {os.path.getsize(p) / 1e6:.1f} | {jw:.2f} | {n / jw / 1e6:.2f} "
                  f"| {jr:.0f} | {jr * 1048576 / n:.0f} | {js.get('read', 0):.2f} | {sw:.2f} | {sr:.0f} "
                  f"| {sr * 1048576 / n:.0f} |")


if __name__ == "__main__":
    main()
