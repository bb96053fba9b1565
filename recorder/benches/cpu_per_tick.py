#!/usr/bin/env python3
"""CPU per tick of the recorder at a loop rate, against the floor of an idle loop.

Runs, alternating, N times each for SECS seconds at RATE Hz (real time, sim backend):
  baseline  the `idle_loop` example: the recorder's clock sleeping to absolute deadlines, no work;
  recorder  `recorder --backend sim` (loop + sim plant + writer thread + zstd + fdatasync + watchdog).
CPU time is user + system of the child (getrusage), so no perf is needed. Prints medians, the
ratio recorder / baseline and the recorder's CPU above the floor, in % of one core.

  cargo build --release -p recorder --example idle_loop --bin recorder
  python3 recorder/benches/cpu_per_tick.py [--rate 1000] [--secs 10] [--runs 3]
"""
import argparse, os, resource, statistics, subprocess, sys, tempfile

def cpu_secs(cmd):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)

def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rate", type=float, default=1000.0)
    ap.add_argument("--secs", type=float, default=10.0)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--target-dir", default=os.environ.get("CARGO_TARGET_DIR", "target"))
    ap.add_argument("--watchdog-secs", type=float, default=0.1,
                    help="the config's watchdog timeout (0.1 = the default; a loaded machine may need more)")
    a = ap.parse_args()
    rel = os.path.join(a.target_dir, "release")
    idle, rec = os.path.join(rel, "examples", "idle_loop"), os.path.join(rel, "recorder")
    for exe in (idle, rec):
        if not os.path.exists(exe):
            sys.exit(f"{exe} not found: cargo build --release -p recorder --example idle_loop --bin recorder")
    tmp = tempfile.mkdtemp()
    out, config = os.path.join(tmp, "cpu.mcap"), os.path.join(tmp, "leg.toml")
    default = subprocess.run([rec, "default-config"], check=True, capture_output=True, text=True).stdout
    with open(config, "w") as f:
        f.write("\n".join(f"watchdog_timeout_secs = {a.watchdog_secs}" if l.startswith("watchdog_timeout_secs")
                          else l for l in default.splitlines()) + "\n")
    base, ours = [], []
    for _ in range(a.runs):
        base.append(cpu_secs([idle, str(a.rate), str(a.secs)]) / a.secs)
        ours.append(cpu_secs([rec, "--backend", "sim", "--quiet", "--config", config, "--rate", str(a.rate),
                              "--duration", str(a.secs), "--profile", "chirp", "--out", out]) / a.secs)
    b, o = statistics.median(base), statistics.median(ours)
    ticks = a.rate
    print(f"rate {a.rate:g} Hz, {a.secs:g} s x {a.runs} runs, watchdog {a.watchdog_secs:g} s (medians; % of one core)")
    print(f"  idle loop (floor): {100*b:.2f} %  runs {', '.join(f'{100*x:.2f}' for x in base)}")
    print(f"  recorder:          {100*o:.2f} %  runs {', '.join(f'{100*x:.2f}' for x in ours)}")
    print(f"  recorder / floor:  {o/b:.2f}x")
    print(f"  above the floor:   {100*(o-b):.2f} % = {1e6*(o-b)/ticks:.1f} us per tick")

if __name__ == "__main__":
    main()
