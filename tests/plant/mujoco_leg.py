#!/usr/bin/env python3
"""Re-runs a recorder file's logged duties on a MuJoCo model of the leg — a plant that is not our
`dynamics` crate — and writes what its encoders would have logged, in the recorder's log format.

    python3 tests/plant/mujoco_leg.py IN.mcap OUT.mcap --seed N [--delay-s X] [--set KEY=VALUE ...]

IN: a recording of an open-loop profile (any `--profile`; not `--hold`, whose duties came from
feedback on the other plant's angles). OUT: IN with every `/leg/joints` tick's counts, q_rad and
sample offsets from the MuJoCo leg (read at each log time, quantised with IN's `calibration`;
the sample time is the plant's own last count change before the read), `/tf` from those angles, every metadata
record but `sim_truth`, and a `plant_truth` record with this plant's parameters. See
tests/plant/README.md for the model, the parameters and their ranges.

Exit status: 0 done; 1 with one `mujoco_leg: error: …` line (bad input, unwritable output);
2 for a bad command line.
"""

import argparse
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import leg_plant  # noqa: E402
import log_io  # noqa: E402
import plant_params as pp  # noqa: E402

LOG_FORMAT_VERSION = "3"
LIBRARY = f"minibot tests/plant/mujoco_leg.py (mujoco {mujoco.__version__})"


def add_plant_options(ap):
    """The plant's options, shared with plant_server.py (the same plant in the recorder's loop)."""
    ap.add_argument("--seed", type=int, required=True,
                    help="seed of the plant's parameter draw (README: the ranges)")
    ap.add_argument("--delay-s", type=float,
                    help="actuation delay, s: duty of tick k reaches the motor at its log time "
                    "+ this (default: drawn from 0.2–0.8 ms)")
    ap.add_argument("--friction", choices=pp.FRICTION_LAWS,
                    help="dry: MuJoCo frictionloss with breakaway (default); smooth: the "
                    "recorder's F·tanh(q̇/ω_s), for cross-checks")
    ap.add_argument("--no-stops", action="store_true", help="no hard stops (joint ranges off)")
    ap.add_argument("--timestep-s", type=float, help=f"MuJoCo timestep (default "
                    f"{pp.DEFAULT_TIMESTEP_S} s; below 1 ms)")
    ap.add_argument("--integrator", choices=pp.INTEGRATORS,
                    help=f"MuJoCo integrator (default {pp.DEFAULT_INTEGRATOR})")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override one parameter by its plant_truth key, e.g. "
                    "joint1.friction.coulomb_nm=0.03 or joint2.range_rad=none (after the options "
                    "above; repeatable)")


def parse_args(argv):
    ap = argparse.ArgumentParser(
        prog="mujoco_leg.py",
        description="Re-simulate a recorder file's duties on a MuJoCo leg; write the result in "
        "the log format.",
    )
    ap.add_argument("input", type=Path, help="recorder file (MCAP) of an open-loop profile")
    ap.add_argument("output", type=Path, help="file to write (MCAP, log format 2)")
    add_plant_options(ap)
    ap.add_argument("--match-sim-truth", action="store_true",
                    help="take masses, drives and friction from IN's sim_truth with the smooth "
                    "friction law, no delay, no stops, no breakaway and the straight-line bridge "
                    "drop: the recorder's own plant, in MuJoCo (a cross-check of the two)")
    ap.add_argument("--save-xml", type=Path, help="also write the MJCF model to this file")
    ap.add_argument("--quiet", action="store_true", help="no summary line on stderr")
    return ap.parse_args(argv)


def need(metadata, name, path):
    if name not in metadata:
        raise log_io.LogError(f"{path}: no `{name}` metadata record")
    return metadata[name]


def check_recording(metadata, path):
    """Refuses what cannot be re-simulated open loop; each refusal names the record and key."""
    rec = need(metadata, "recorder", path)
    if log_io.META_PLANT_TRUTH in metadata:
        raise log_io.LogError(f"{path}: already has a `{log_io.META_PLANT_TRUTH}` record (a "
                              "plant's output, not a recording)")
    version = rec.get("log_format_version", "1")
    if version != LOG_FORMAT_VERSION:
        raise log_io.LogError(f"{path}: `recorder.log_format_version` = {version!r}; this plant "
                              f"reads version {LOG_FORMAT_VERSION}")
    semantics = rec.get("duty_semantics", "")
    if not semantics.startswith(log_io.DUTY_SEMANTICS):
        raise log_io.LogError(f"{path}: `recorder.duty_semantics` = {semantics!r}; this plant "
                              f"implements {log_io.DUTY_SEMANTICS!r}")
    words = rec.get("command_line", "").split()
    if any(w == "--hold" or w.startswith("--hold=") for w in words):
        raise log_io.LogError(
            f"{path}: recorded with --hold (`recorder.command_line` = "
            f"{rec['command_line']!r}): its duties are PID feedback on the recording plant's "
            "angles, and replaying them open loop on another plant is not that run; record an "
            "open-loop profile instead")
    part = metadata.get("part")
    if part is not None and part.get("index", "0") != "0":
        raise log_io.LogError(f"{path}: part {part.get('index')} of a split recording starts "
                              "mid-run from an unknown state; `analyzer join` the parts first")
    try:
        pwm_hz = float(rec["pwm_frequency_hz"])
    except (KeyError, ValueError):
        raise log_io.LogError(f"{path}: `recorder.pwm_frequency_hz` missing or not a number") \
            from None
    return pwm_hz


def calibration(metadata, path):
    cal = need(metadata, "calibration", path)
    cpr, inverted = [], []
    for j in range(pp.JOINTS):
        key = pp.joint_key(j, "counts_per_rad")
        try:
            value = float(cal[key])
        except (KeyError, ValueError):
            raise log_io.LogError(f"{path}: `calibration.{key}` missing or not a number") \
                from None
        if not value > 0.0:
            raise log_io.LogError(f"{path}: `calibration.{key}` = {value!r} must be positive")
        cpr.append(value)
        flag = cal.get(pp.joint_key(j, "encoder_inverted"))
        if flag not in ("true", "false"):
            raise log_io.LogError(f"{path}: `calibration.{pp.joint_key(j, 'encoder_inverted')}` "
                                  f"= {flag!r}, expected true or false")
        inverted.append(flag == "true")
    return np.array(cpr), inverted


def initial_q(metadata, ticks, cpr, path):
    """sim_truth's start pose when there is one, else the first tick's angles (the leg at rest)."""
    truth = metadata.get(log_io.META_SIM_TRUTH)
    if truth is not None and "initial_q_rad" in truth:
        try:
            q0 = [float(x) for x in truth["initial_q_rad"].split(",")]
        except (ValueError, SyntaxError, TypeError):
            q0 = []
        if len(q0) != pp.JOINTS:
            raise log_io.LogError(f"{path}: `sim_truth.initial_q_rad` = "
                                  f"{truth['initial_q_rad']!r}, expected three angles")
        return np.array(q0), "sim_truth.initial_q_rad"
    return ticks.counts[0] / cpr, "first tick's counts"


def plant_parameters(args, metadata, pwm_hz, source=None):
    """The plant drawn around `metadata`'s `robot` record with `args`' options; errors name
    `source` (default: the input file)."""
    source = args.input if source is None else source
    robot = need(metadata, "robot", source)
    try:
        p = pp.draw(robot, pwm_hz, args.seed)
        if getattr(args, "match_sim_truth", False):
            pp.match_sim_truth(p, need(metadata, log_io.META_SIM_TRUTH, source))
        if args.friction is not None:
            p["friction_law"] = args.friction
        if args.no_stops:
            for j in range(pp.JOINTS):
                p[pp.joint_key(j, "range_rad")] = "none"
        for key, value in (("delay_s", args.delay_s), ("timestep_s", args.timestep_s),
                           ("integrator", args.integrator)):
            if value is not None:
                p[key] = value
        for assignment in args.set:
            pp.apply_override(p, assignment)
        pp.validate(p)
    except pp.ParamError as e:
        raise log_io.LogError(f"{source}: {e}") from None
    return p


def run(args):
    started = time.perf_counter()
    metadata, ticks = log_io.read_ticks(args.input)
    pwm_hz = check_recording(metadata, args.input)
    cpr, inverted = calibration(metadata, args.input)
    q0, q0_source = initial_q(metadata, ticks, cpr, args.input)
    p = plant_parameters(args, metadata, pwm_hz)

    log_times = ticks.log_time_nanos
    if np.any(np.diff(log_times) <= 0):
        row = int(np.nonzero(np.diff(log_times) <= 0)[0][0]) + 1
        raise log_io.LogError(f"{args.input}: {log_io.TOPIC_JOINTS} tick {ticks.tick[row]}: "
                              "log time not after the previous tick's")
    duration_s = (log_times[-1] - log_times[0]) * 1e-9

    plant = leg_plant.LegPlant(p)
    if args.save_xml is not None:
        args.save_xml.write_text(plant.xml)
    result = plant.run(log_times, ticks.duty, q0, cpr, inverted)
    truth = pp.truth_record(p, f"mujoco {mujoco.__version__}", args.seed, q0,
                            result.stop_contact_s)
    truth["initial_q_source"] = q0_source
    truth["steps"] = str(result.steps)
    truth["encoder_noise_std_counts"] = "0"
    # OUT keeps IN's tick times and encoder resolution, so these still describe it.
    for key in ("timing_jitter_std_nanos", "ideal"):
        if key in metadata.get(log_io.META_SIM_TRUTH, {}):
            truth[key] = metadata[log_io.META_SIM_TRUTH][key]
    log_io.write_out(args.input, args.output, ticks, result.counts, result.sample_offset_nanos,
                     cpr, truth, LIBRARY)
    if not args.quiet:
        contact = "/".join(f"{c:.3g}" for c in result.stop_contact_s)
        print(f"mujoco_leg: {len(ticks.tick)} ticks, {duration_s:.3f} s re-simulated in "
              f"{result.steps} steps of ≤ {p['timestep_s'] * 1e3:g} ms ({p['integrator']}), "
              f"delay {p['delay_s'] * 1e3:.3f} ms, stop contact {contact} s, "
              f"{time.perf_counter() - started:.1f} s wall -> {args.output}", file=sys.stderr)


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        run(args)
    except log_io.LogError as e:
        print(f"mujoco_leg: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
