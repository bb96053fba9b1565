#!/usr/bin/env python3
"""The MuJoCo leg in the recorder's loop: `recorder --sim-plant 'python3 plant_server.py …'`.

    recorder --sim-fast --profile sysid --duration 30 --out run.mcap \
             --sim-plant 'python3 tests/plant/plant_server.py --seed 11 --summary run.json'

The recorder's sim keeps its pins, encoders, clock and noise, and asks this process for the
leg's angles at every encoder read, so its soft limits and current guard act on this plant's state
(re-running a file's duties open loop with mujoco_leg.py cannot: those duties answered another
plant). The plant is mujoco_leg.py's, drawn with the same options, stepped by the same code
(leg_plant.LegStepper): re-running the file this writes open loop gives its angles to the bit.

Protocol (recorder/src/sim/plant_process.rs), one line each way:
- in: a JSON hello {"protocol": 1, "robot": {…}, "pwm_frequency_hz": …, "initial_q_rad": […]};
  out: the `plant_truth` record as a JSON string map (`stop_contact_s` is not known yet: it goes
  to `--summary`);
- in: `<read_nanos> <d0> <d1> <d2>` at each encoder read, the duties the bridges held since the
  previous read; they reach the motors `delay_s` after that read (the first line starts the
  clock). Out: `<q0> <q1> <q2>`, rad, at the read;
- end of input: the run is over; `--summary` gets steps, ticks and each joint's time against a
  stop, and the process exits 0.

Errors go to stderr as one `plant_server: error: …` line, exit 1 (the recorder then stops with
an error naming this command).
"""

import argparse
import json
import sys
import time
from pathlib import Path

import mujoco

sys.path.insert(0, str(Path(__file__).resolve().parent))

import leg_plant  # noqa: E402
import log_io  # noqa: E402
import mujoco_leg  # noqa: E402
import plant_params as pp  # noqa: E402

PROTOCOL = 1


def parse_args(argv):
    ap = argparse.ArgumentParser(prog="plant_server.py", description=__doc__.split("\n\n")[0])
    mujoco_leg.add_plant_options(ap)
    ap.add_argument("--summary", type=Path,
                    help="at the end, write steps, ticks and stop contact (JSON) here")
    return ap.parse_args(argv)


def hello_line(line):
    try:
        hello = json.loads(line)
        if hello["protocol"] != PROTOCOL:
            raise log_io.LogError(f"hello: protocol {hello['protocol']!r}, this plant speaks "
                                  f"{PROTOCOL}")
        q0 = [float(q) for q in hello["initial_q_rad"]]
        return hello["robot"], float(hello["pwm_frequency_hz"]), q0
    except (ValueError, KeyError, TypeError) as e:
        raise log_io.LogError(f"hello line {line[:200]!r}: {type(e).__name__} {e}") from None


def serve(args, stdin, stdout):
    first = stdin.readline()
    if not first:
        raise log_io.LogError("no hello line (input closed)")
    robot, pwm_hz, q0 = hello_line(first)
    p = mujoco_leg.plant_parameters(args, {"robot": robot}, pwm_hz, "the hello's robot record")
    plant = leg_plant.LegPlant(p)
    truth = pp.truth_record(p, f"mujoco {mujoco.__version__}", args.seed, q0, [0.0] * pp.JOINTS)
    for j in range(pp.JOINTS):
        truth.pop(pp.joint_key(j, "stop_contact_s"))
    truth["model"] = ("tests/plant/plant_server.py in the recorder's loop (--sim-plant): "
                      + truth["model"].split(": ", 1)[1])
    # The encoders are the recorder's: it writes its own encoder_noise_std_counts.
    stdout.write(json.dumps(truth) + "\n")
    stdout.flush()

    delay = plant.delay_nanos()
    t0 = previous = None
    ticks = 0
    # Counts are the recorder's (its sim quantises the angles); the stepper's are not used.
    with leg_plant.LegStepper(plant, q0, [1.0] * pp.JOINTS, [False] * pp.JOINTS) as leg:
        for n, line in enumerate(stdin, start=2):
            fields = line.split()
            try:
                read_nanos, duty = int(fields[0]), [float(x) for x in fields[1:]]
                if len(duty) != pp.JOINTS:
                    raise ValueError(f"{len(duty)} duties")
            except (ValueError, IndexError) as e:
                raise log_io.LogError(f"input line {n} {line.strip()[:200]!r}: expected "
                                      f"`<read_nanos> <d0> <d1> <d2>` ({e})") from None
            if t0 is None:
                t0 = read_nanos
            elif read_nanos <= previous:
                raise log_io.LogError(f"input line {n}: read time {read_nanos} ns is not after "
                                      f"the previous {previous} ns")
            else:
                leg.schedule(previous - t0 + delay, duty)
            q, _, _ = leg.read(read_nanos - t0)
            stdout.write(f"{q[0]!r} {q[1]!r} {q[2]!r}\n")
            stdout.flush()
            previous = read_nanos
            ticks += 1
    return {"ticks": ticks, "steps": leg.steps, "delay_s": p["delay_s"],
            "stop_contact_s": leg.contact, "seed": args.seed}


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    started = time.perf_counter()
    try:
        summary = serve(args, sys.stdin, sys.stdout)
    except (log_io.LogError, ValueError) as e:
        print(f"plant_server: error: {e}", file=sys.stderr)
        return 1
    except BrokenPipeError:
        return 1
    summary["wall_s"] = time.perf_counter() - started
    if args.summary is not None:
        args.summary.write_text(json.dumps(summary, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
