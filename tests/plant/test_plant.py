#!/usr/bin/env python3
"""Validation of the MuJoCo plant (tests/plant/README.md, "Validation").

    python3 tests/plant/test_plant.py          # plain: runs every test_* here, exit 1 on a failure
    python3 -m pytest tests/plant              # the same tests under pytest, when it is installed

Every check runs the real recorder (sim backend, virtual clock) for its input and the real
mujoco_leg.py CLI on it; files are read back with PyPI `mcap` + `mcap-protobuf-support`, not with
the plant's own reader. The recorder binary is $RECORDER, else $CARGO_TARGET_DIR/debug/recorder or
target/debug/recorder (built with `cargo build -p recorder --no-default-features --features live`
when none is there).
"""

import atexit
import functools
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from mcap_ros2.decoder import DecoderFactory as Ros2DecoderFactory  # /robot_description
from scipy.interpolate import CubicSpline
from scipy.optimize import minimize_scalar

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
PLANT = HERE / "mujoco_leg.py"
WORK = Path(tempfile.mkdtemp(prefix="mujoco-plant-"))
if not os.environ.get("PLANT_TEST_KEEP"):  # PLANT_TEST_KEEP=1 keeps the files to look at
    atexit.register(shutil.rmtree, WORK, ignore_errors=True)
sys.path.insert(0, str(HERE))

import l298n  # noqa: E402
import plant_params  # noqa: E402


# --- running things -------------------------------------------------------------------------


@functools.lru_cache(maxsize=1)
def recorder_binary():
    if os.environ.get("RECORDER"):
        return Path(os.environ["RECORDER"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    binary = target / "debug" / "recorder"
    if not binary.exists():
        subprocess.run(["cargo", "build", "-p", "recorder", "--no-default-features", "--features",
                        "live"], cwd=REPO, check=True)
    return binary


# The recorder's sim leg as these cross-checks were written against: smooth Coulomb friction
# (tanh) and no actuation delay. Its defaults now stick and delay the duty (docs/model.md);
# `--match-sim-truth` and the creep, calibration and round-trip checks compare with that plant.
SIM_PLANT = ("--sim-friction", "coulomb_viscous", "--sim-delay-s", "0")


def record(name, *args):
    """A sim recording on the virtual clock (repeatable), cached by name."""
    out = WORK / f"{name}.mcap"
    if not out.exists():
        subprocess.run([str(recorder_binary()), "--sim-fast", "--quiet", "--out", str(out),
                        *SIM_PLANT, *args], check=True, capture_output=True, cwd=WORK)
    return out


def plant(src, name, *args, expect_rc=0):
    out = WORK / f"{name}.mcap"
    done = subprocess.run([sys.executable, str(PLANT), str(src), str(out), "--quiet", *args],
                          capture_output=True, text=True)
    assert done.returncode == expect_rc, (done.returncode, done.stderr)
    return out if expect_rc == 0 else done.stderr


# --- reading (independently of the plant's log_io) ------------------------------------------


class Log:
    def __init__(self, path):
        with open(path, "rb") as f:
            reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory(), Ros2DecoderFactory()])
            self.summary = reader.get_summary()
            self.header = reader.get_header()
            self.metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
            self.attachments = {a.name: a for a in reader.iter_attachments()}
            self.joints, self.tf, self.loop, self.robot_description = [], [], [], []
            for schema, channel, message in reader.iter_messages():
                if channel.topic == "/robot_description":  # ros2msg; copied byte for byte
                    self.robot_description.append((message.log_time, message.data))
            for schema, channel, message, decoded in reader.iter_decoded_messages(
                    topics=["/leg/joints", "/tf", "/leg/loop"]):
                entry = (message.log_time, message.publish_time, message.sequence, decoded)
                if channel.topic == "/leg/joints":
                    self.joints.append(entry)
                elif channel.topic == "/tf":
                    self.tf.append(entry)
                elif channel.topic == "/leg/loop":
                    self.loop.append((message.log_time, message.sequence, message.data))
        self.cpr = np.array([float(self.metadata["calibration"][f"joint{j}.counts_per_rad"])
                             for j in range(3)])
        self.counts = np.array([list(m.counts) for *_, m in self.joints], dtype=np.int64)
        self.offsets = np.array([list(m.sample_offset_nanos) for *_, m in self.joints],
                                dtype=np.int64)
        self.log_nanos = np.array([t for t, *_ in self.joints], dtype=np.int64)
        self.q = self.counts / self.cpr  # the exact angle the counts say
        self.t_s = np.array([t for t, *_ in self.joints], dtype=np.int64)
        self.t_s = (self.t_s - self.t_s[0]) * 1e-9

    def truth(self, key):
        return float(self.metadata["plant_truth"][key])


def gravity_torque_nm(q, truth):
    """G(q) of docs/model.md's spatial model, from a truth record's masses (an independent check
    of what the plant must hold)."""
    d, l2, l3 = (float(truth[k]) for k in ("leg.d_m", "leg.l2_m", "leg.l3_m"))
    m1, m2, m3 = (float(truth[k]) for k in ("leg.m1_kg", "leg.m2_kg", "leg.m3_kg"))
    g = float(truth["leg.gravity_m_s2"])
    q1, q2, q3 = q
    z2 = -(l2 / 2) * math.cos(q2)
    z3 = -l2 * math.cos(q2) - (l3 / 2) * math.cos(q2 + q3)
    dz2 = (l2 / 2) * math.sin(q2)
    dz3_2 = l2 * math.sin(q2) + (l3 / 2) * math.sin(q2 + q3)
    dz3_3 = (l3 / 2) * math.sin(q2 + q3)
    return np.array([
        g * ((m1 / 2 + m2 + m3) * d * math.cos(q1) - math.sin(q1) * (m2 * z2 + m3 * z3)),
        g * math.cos(q1) * (m2 * dz2 + m3 * dz3_2),
        g * math.cos(q1) * m3 * dz3_3,
    ])


# --- (a) the MuJoCo leg is our SpatialLeg ----------------------------------------------------


def test_a_zero_duty_drop_matches_spatial_leg():
    """The brief's drop, re-simulated with the recorder's own plant in MuJoCo (--match-sim-truth).

    Stepping as the recorder does (one RK4 step per 2 ms tick) the two must agree to the ideal
    encoder's resolution (2.9e-11 rad) plus rounding: any difference in geometry, inertia, gravity,
    armature or friction would show far above 1e-9 rad. At MuJoCo's own 0.25 ms step the
    difference is the recorder's 2 ms step error, which must be all of it: MuJoCo has converged
    there (0.25 vs 0.125 ms), so the same gap must appear between MuJoCo at 2 ms and at 0.25 ms.
    """
    src = record("drop", "--sim-ideal", "--profile", "zero", "--sim-initial-q", "0.3,0.5,-0.4",
                 "--duration", "2")
    ours = Log(src)
    assert ours.q[:, 0].min() < -1.5, "the drop must be a real swing, not a rest"
    at_2ms = Log(plant(src, "drop-2ms", "--seed", "1", "--match-sim-truth",
                       "--timestep-s", "0.002"))
    err_2ms = np.abs(at_2ms.q - ours.q).max()
    print(f"(a) zero-duty drop, MuJoCo RK4 at 2 ms vs recorder: max |dq| = {err_2ms:.2e} rad")
    assert err_2ms < 1e-9

    fine = Log(plant(src, "drop-fine", "--seed", "1", "--match-sim-truth"))
    finer = Log(plant(src, "drop-finer", "--seed", "1", "--match-sim-truth",
                      "--timestep-s", "0.000125"))
    converged = np.abs(fine.q - finer.q).max()
    err_fine = np.abs(fine.q - ours.q).max()
    step_error = np.abs(fine.q - at_2ms.q).max()
    print(f"(a) at 0.25 ms: max |dq| = {err_fine:.2e} rad vs recorder; 0.25 vs 0.125 ms "
          f"{converged:.1e}; the recorder's own 2 ms step error {step_error:.2e}")
    assert converged < 1e-7
    assert abs(err_fine - step_error) < 1e-8
    assert err_fine < 2e-5


def test_a_drive_matches_dynamics_actuator():
    """A duty profile (sine, all joints), same comparison: the L298N/motor model with the
    recorder's straight-line drop and averaged PWM must give the same leg to < 1e-9 rad at 2 ms."""
    src = record("sine", "--sim-ideal", "--profile", "sine", "--amplitude", "0.4,0.3,0.15",
                 "--frequency", "0.7,1.1,1.7", "--duration", "3")
    ours = Log(src)
    assert np.ptp(ours.q, axis=0).min() > 0.1, "every joint must move"
    mj = Log(plant(src, "sine-2ms", "--seed", "1", "--match-sim-truth", "--timestep-s", "0.002"))
    err = np.abs(mj.q - ours.q).max()
    print(f"(a) sine duty, MuJoCo RK4 at 2 ms vs recorder: max |dq| = {err:.2e} rad")
    assert err < 1e-9


# --- (b) dry friction holds ------------------------------------------------------------------


def test_b_frictionloss_holds_what_smooth_coulomb_lets_creep():
    """Thigh at 0.3 rad, hip_roll near its gravity balance, zero duty, 10 s. The recorder's
    tanh(q̇/0.05 rad/s) Coulomb friction has no sticking: the thigh creeps down. MuJoCo's
    frictionloss (with its stiff solref) must hold every joint whose gravity torque is below its
    static friction — checked as the premise for each plant draw — to 1e-5 rad over the 10 s."""
    q0 = (-1.0, 0.3, 0.0)
    src = record("hold-zero", "--sim-ideal", "--profile", "zero", "--sim-initial-q=-1.0,0.3,0",
                 "--duration", "10", "--seed", "7")
    ours = Log(src)
    creep = abs(ours.q[-1, 1] - ours.q[0, 1])
    print(f"(b) recorder's smooth Coulomb: thigh crept {creep:.3f} rad in 10 s")
    assert creep > 0.05
    for seed in (11, 12, 13):
        out = Log(plant(src, f"hold-zero-{seed}", "--seed", str(seed)))
        truth = out.metadata["plant_truth"]
        static = np.array([out.truth(f"joint{j}.frictionloss_static_nm") for j in range(3)])
        gravity = np.abs(gravity_torque_nm(q0, truth))
        assert np.all(gravity < static), (gravity, static)
        moved = np.abs(out.q - out.q[0]).max(axis=0)
        print(f"(b) plant seed {seed}: |G| {np.round(gravity, 3)} < static {np.round(static, 3)} "
              f"N·m; moved {moved} rad")
        assert moved.max() < 1e-5


# --- (c) hard stops --------------------------------------------------------------------------


def test_c_hard_stop_stops_a_driven_joint():
    """Knee driven at +0.4 and hip_pitch at −0.45 for 1.5 s, the recorder's soft limits moved
    past the stops (±20 rad, so far that its braking towards them never starts) so nothing cuts
    the duty: the plant's joints stop at its stops (2.6 and −2.3 rad), with the stiff limit's
    penetration under the stall torque (< 5 mrad), and stay there while driven. The recorder's own
    sim leg has hard stops at the same range; its angles only show the duty really drove both
    joints there."""
    csv = WORK / "into-stops.csv"
    csv.write_text("0,0,-0.45,0.4\n1.5,0,0,0\n")
    config = subprocess.run([str(recorder_binary()), "default-config"], capture_output=True,
                            text=True, check=True).stdout
    config = re.sub(r"(?m)^min_q_rad = .*$", "min_q_rad = -20.0", config)
    config = re.sub(r"(?m)^max_q_rad = .*$", "max_q_rad = 20.0", config)
    path = WORK / "no-soft-limits.toml"
    path.write_text(config)
    src = record("into-stops", "--sim-ideal", "--profile", f"csv:{csv}", "--config", str(path),
                 "--sim-initial-q=-1.0,0.3,0", "--duration", "2.5")
    ours = Log(src)
    assert all(m.limit_flags == 0 for *_, m in ours.joints), "the recorder's protection acted"
    assert ours.q[:, 2].max() > 2.55 and ours.q[:, 1].min() < -2.25, "not driven to the stops"
    for seed in (21, 22):
        out = Log(plant(src, f"into-stops-{seed}", "--seed", str(seed)))
        for j, bound in ((2, 2.6), (1, -2.3)):
            lo, hi = (float(x) for x in out.metadata["plant_truth"][f"joint{j}.range_rad"]
                      .split(","))
            assert bound in (lo, hi)
            side = np.sign(bound)
            q = out.q[:, j] * side
            overshoot = q.max() - abs(bound)
            first = int(np.argmax(q > abs(bound) - 0.01))
            driven = (out.t_s >= out.t_s[first]) & (out.t_s < 1.5)
            print(f"(c) seed {seed} joint {j}: stop {bound} rad, overshoot {overshoot * 1e3:.2f} "
                  f"mrad, reached at {out.t_s[first]:.3f} s, contact "
                  f"{out.truth(f'joint{j}.stop_contact_s'):.3f} s")
            assert first > 0 and out.t_s[first] < 1.2
            assert overshoot < 5e-3
            assert np.all(q[driven] > abs(bound) - 0.01)
            assert out.truth(f"joint{j}.stop_contact_s") > 0.2


# --- (d) the delay ---------------------------------------------------------------------------


def shift_estimate(reference, delayed, t_s, window):
    """The time shift τ minimising the RMS of delayed(t) − reference(t − τ) (cubic spline)."""
    spline = CubicSpline(t_s, reference, axis=0)
    w = (t_s > window[0]) & (t_s < window[1])

    def rms(tau):
        return float(np.sqrt(((delayed[w] - spline(t_s[w] - tau)) ** 2).mean()))

    best = minimize_scalar(rms, bounds=(0.0, 0.002), method="bounded",
                           options={"xatol": 1e-9})
    return best.x, rms


def test_d_delay_shifts_the_response():
    """Duty steps at 0.5, 1.0 and 1.5 s with the leg held by friction before them: with delay D
    the response is the delay-0 response D later. The shift fitted to the angles must be D within
    20 µs, and once shifted by D the two must agree to 2e-5 rad RMS (0.01 count), 5× better than
    unshifted. Not exactly D: the steps between events differ with D, and MuJoCo's stick/slip
    transitions move with the step size (up to 8 µs at 0.25 ms, 0.4 µs at 0.0625 ms, measured)."""
    csv = WORK / "steps.csv"
    csv.write_text("0,0,0,0\n0.5,0,0.2,0.12\n1.0,0,-0.2,-0.12\n1.5,0,0,0\n")
    src = record("steps", "--sim-ideal", "--profile", f"csv:{csv}",
                 "--sim-initial-q=-1.0,0.3,0", "--duration", "2")
    for seed in (31, 32):
        reference = Log(plant(src, f"steps-{seed}-0", "--seed", str(seed), "--delay-s", "0"))
        for delay_s in (0.0002, 0.0005, 0.0008):
            out = Log(plant(src, f"steps-{seed}-{delay_s}", "--seed", str(seed),
                            "--delay-s", str(delay_s)))
            assert out.truth("delay_s") == delay_s
            tau, rms = shift_estimate(reference.q, out.q, out.t_s, (0.45, 1.95))
            print(f"(d) seed {seed}: delay {delay_s * 1e3:.1f} ms, fitted shift "
                  f"{tau * 1e3:.4f} ms; RMS shifted {rms(delay_s):.1e} rad, unshifted "
                  f"{rms(0.0):.1e} rad")
            assert abs(tau - delay_s) < 2e-5
            assert rms(delay_s) < 2e-5 and rms(delay_s) * 5 < rms(0.0)


# --- (e) OUT round-trips ---------------------------------------------------------------------


def quaternion(axis, angle):
    s, c = math.sin(angle / 2), math.cos(angle / 2)
    return np.array([s, 0, 0, c] if axis == "x" else [0, s, 0, c])


def test_e_out_round_trips_every_tick():
    """A non-ideal chirp (quantised encoders, jittered ticks): OUT holds every tick of IN with the
    same tick, duty, lateness and times; counts/q_rad consistent; sample offsets the plant's own
    (≤ 0, sample times strictly increasing and after the previous read, 0 exactly when the count
    did not change since the previous tick); /tf from OUT's
    angles; /leg/loop, attachments and every metadata record but sim_truth copied; plant_truth
    with the keys the brief names; message indexes, zstd chunks and a summary."""
    src = record("chirp", "--profile", "chirp", "--amplitude", "0.3", "--frequency", "0.3",
                 "--chirp-to", "3", "--duration", "5", "--seed", "3")
    a, b = Log(src), Log(plant(src, "chirp-out", "--seed", "41"))
    assert len(a.joints) == len(b.joints) == 2500
    for (ta, pa, sa, ma), (tb, pb, sb, mb) in zip(a.joints, b.joints):
        assert (ta, pa, sa) == (tb, pb, sb)
        assert ma.tick == mb.tick
        assert list(ma.duty) == list(mb.duty)
        assert ma.lateness_micros == mb.lateness_micros
        assert ma.limit_flags == mb.limit_flags
        assert list(mb.q_rad) == [float(np.float32(c / k)) for c, k in zip(mb.counts, b.cpr)]
    assert np.any(a.counts != b.counts), "OUT's angles are the plant's, not IN's"
    sample = b.log_nanos[:, None] + b.offsets
    assert np.all(b.offsets <= 0)
    assert np.all(sample[1:] > b.log_nanos[:-1, None]), "after the previous read"
    assert np.all(np.diff(sample, axis=0) > 0)
    changed = np.diff(b.counts, axis=0) != 0
    assert np.array_equal(b.offsets[1:] != 0, changed), "offset < 0 exactly after a change"
    # /tf at the default viz_rate_hz, 25 Hz, for 5 s.
    assert [t for t, *_ in a.tf] == [t for t, *_ in b.tf] and len(b.tf) == 125
    q_at = {t: q for (t, *_), q in zip(b.joints, b.q)}
    for (t, _, _, ma), (_, _, _, mb) in zip(a.tf, b.tf):
        for j, (ra, rb) in enumerate(zip(ma.transforms, mb.transforms)):
            assert (ra.parent_frame_id, ra.child_frame_id) == (rb.parent_frame_id,
                                                              rb.child_frame_id)
            assert (ra.translation.x, ra.translation.y, ra.translation.z) == \
                   (rb.translation.x, rb.translation.y, rb.translation.z)
            assert (ra.timestamp.seconds, ra.timestamp.nanos) == (rb.timestamp.seconds,
                                                                  rb.timestamp.nanos)
            got = np.array([rb.rotation.x, rb.rotation.y, rb.rotation.z, rb.rotation.w])
            want = quaternion("x" if j == 0 else "y", q_at[t][j]) if j < 3 else [0, 0, 0, 1]
            assert np.abs(got - want).max() < 1e-12
    assert a.loop == b.loop
    assert set(b.metadata) == (set(a.metadata) - {"sim_truth"}) | {"plant_truth"}
    for name in a.metadata:
        if name != "sim_truth":
            assert a.metadata[name] == b.metadata[name], name
    truth = b.metadata["plant_truth"]
    assert truth["engine"].startswith("mujoco ") and truth["seed"] == "41"
    for key in ("delay_s", "timestep_s", "integrator", "initial_q_rad", "leg.m1_kg", "leg.d_m",
                "leg.gravity_m_s2"):
        assert key in truth, key
    for j in range(3):
        for field in ("motor.resistance_ohm", "motor.rotor_inertia_kg_m2", "motor.gear_ratio",
                      "driver.drop_offset_v", "driver.drop_resistance_ohm",
                      "driver.supply_voltage_v", "friction.coulomb_nm",
                      "friction.viscous_nm_s_per_rad", "frictionloss_nm", "armature_kg_m2",
                      "range_rad"):
            assert f"joint{j}.{field}" in truth, f"joint{j}.{field}"
    for name, att in a.attachments.items():
        other = b.attachments[name]
        assert (att.data, att.media_type, att.log_time, att.create_time) == \
               (other.data, other.media_type, other.log_time, other.create_time)
    s = b.summary
    assert len(b.robot_description) == 1 and b.robot_description == a.robot_description
    assert s.statistics.message_count == len(b.joints) + len(b.tf) + len(b.loop) + 1
    assert s.chunk_indexes and all(c.compression == "zstd" for c in s.chunk_indexes)
    assert all(c.message_index_offsets for c in s.chunk_indexes), "message indexes ON"
    assert [x.schema_id for x in a.summary.channels.values()] == \
           [x.schema_id for x in b.summary.channels.values()]
    assert {i: x.data for i, x in a.summary.schemas.items()} == \
           {i: x.data for i, x in b.summary.schemas.items()}
    checked = subprocess.run([sys.executable, str(REPO / "tests/py/read_mcap.py"),
                              str(WORK / "chirp-out.mcap")], capture_output=True, text=True)
    assert checked.returncode == 0, checked.stderr
    print(f"(e) {len(b.joints)} ticks, {len(b.tf)} /tf, {len(b.loop)} /leg/loop round-trip; "
          f"{len(s.chunk_indexes)} chunks with message indexes")


def test_e_counts_follow_the_calibration():
    """Inverted encoder on hip_pitch, inverted motor on the knee, a coarser knee encoder; the
    recorder's own plant in MuJoCo at its 2 ms step reproduces the angle to < 1e-9 rad (a), so
    OUT's quantised counts must equal IN's on every tick: floor on the wire, then negated for an
    inverted encoder (−floor(−q·counts/rad), not floor)."""
    config = subprocess.run([str(recorder_binary()), "default-config"], capture_output=True,
                            text=True, check=True).stdout
    blocks = config.split("[[joints]]")
    blocks[2] = blocks[2].replace("encoder_inverted = false", "encoder_inverted = true")
    blocks[3] = blocks[3].replace("motor_inverted = false", "motor_inverted = true")
    blocks[3] = blocks[3].replace("encoder_cycles_per_rev = 16", "encoder_cycles_per_rev = 12")
    path = WORK / "inverted.toml"
    path.write_text("[[joints]]".join(blocks))
    src = record("inverted", "--config", str(path), "--profile", "sine", "--amplitude",
                 "0.3,0.3,0.15", "--frequency", "0.7,1.1,1.7", "--duration", "3",
                 "--sim-jitter-us", "0")
    a = Log(src)
    assert a.metadata["calibration"]["joint1.encoder_inverted"] == "true"
    assert a.cpr[2] != a.cpr[1]
    b = Log(plant(src, "inverted-out", "--seed", "1", "--match-sim-truth",
                  "--timestep-s", "0.002"))
    mismatched = int((a.counts != b.counts).sum())
    print(f"(e) calibration: {mismatched} of {a.counts.size} counts differ")
    assert mismatched == 0
    # Both report the last edge before the read; the recorder's sim places it within its own
    # integration, the plant within its MuJoCo step (linear): the same crossings, close in time.
    assert np.array_equal(a.offsets != 0, b.offsets != 0)
    moved = a.offsets != 0
    gap_us = np.abs(a.offsets - b.offsets)[moved] * 1e-3
    print(f"(e) sample offsets: {int(moved.sum())} edges, |IN − OUT| median "
          f"{np.median(gap_us):.2f} µs, max {gap_us.max():.2f} µs")
    assert gap_us.max() < 1.0
    assert np.ptp(a.counts, axis=0).min() > 100, "many counts on every joint"


# --- (f) the plant in the recorder's loop ---------------------------------------------------


def test_f_in_the_loop_the_soft_limits_hold_the_plant_and_the_file_is_its_own_rerun():
    """10 s of `--profile sysid` at its default amplitude (the duty limit) on draw 11. Re-run open
    loop, the sim leg's duties put joint 1 against its hard stop for seconds: they answered the
    sim leg's state. Recorded with the plant in the loop (`--sim-plant plant_server.py`), the
    recorder's soft limits act on the plant's own state, and it never touches a stop. The file
    carries `plant_truth` (no `sim_truth`), and its duties re-run open loop through the same
    stepper give its counts at every tick: the loop adds nothing but the feedback."""
    seed = "11"
    args = ("--profile", "sysid", "--duration", "10", "--seed", seed)
    sim = record("sysid-limit", *args)
    open_loop = Log(plant(sim, "sysid-limit-open", "--seed", seed))
    open_contact = [open_loop.truth(f"joint{j}.stop_contact_s") for j in range(3)]
    summary = WORK / "sysid-limit-loop.json"
    server = f"{sys.executable} {HERE / 'plant_server.py'} --seed {seed} --summary {summary}"
    out = WORK / "sysid-limit-loop.mcap"
    done = subprocess.run([str(recorder_binary()), "--sim-fast", "--quiet", "--out", str(out),
                           *args, "--sim-plant", server], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    loop = Log(out)
    contact = json.loads(summary.read_text())["stop_contact_s"]
    soft = [int(loop.metadata["run_end"][f"joint{j}.soft_limit_ticks"]) for j in range(3)]
    print(f"(f) draw {seed}, 10 s at the duty limit: against a stop {open_contact} s re-run "
          f"open loop, {contact} s in the loop (soft limits acted {soft} ticks)")
    assert max(open_contact) > 1.0, "the open-loop re-run no longer shows what the loop is for"
    assert max(contact) == 0.0
    assert "sim_truth" not in loop.metadata
    assert loop.metadata["plant_truth"]["seed"] == seed
    assert loop.metadata["plant_truth"]["delay_s"] == open_loop.metadata["plant_truth"]["delay_s"]
    assert sum(soft) > 0

    import leg_plant
    import log_io
    import mujoco_leg
    metadata, ticks = log_io.read_ticks(out)
    cpr, inverted = mujoco_leg.calibration(metadata, out)
    p = mujoco_leg.plant_parameters(mujoco_leg.parse_args([str(out), "-", "--seed", seed]),
                                    metadata, float(metadata["recorder"]["pwm_frequency_hz"]))
    rerun = leg_plant.LegPlant(p).run(ticks.log_time_nanos, ticks.duty, np.zeros(3), cpr,
                                      inverted)
    assert len(ticks.tick) == 5000
    assert np.array_equal(rerun.counts, ticks.counts)
    assert np.abs(ticks.counts).max() > 100, "the leg did not move"


def test_f_in_the_loop_the_encoder_noise_in_plant_truth_is_the_recorders():
    """Regression: plant_server wrote `encoder_noise_std_counts = 0` into `plant_truth`, but in
    the loop the encoders (and their noise) are the recorder's."""
    out = WORK / "noisy-loop.mcap"
    server = f"{sys.executable} {HERE / 'plant_server.py'} --seed 5"
    done = subprocess.run([str(recorder_binary()), "--sim-fast", "--quiet", "--out", str(out),
                           "--duration", "1", "--sim-noise-counts", "0.3", "--sim-plant", server],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    truth = Log(out).metadata["plant_truth"]
    assert float(truth["encoder_noise_std_counts"]) == 0.3, truth


def test_f_a_plant_that_fails_stops_the_recorder_with_its_error():
    out = WORK / "bad-plant.mcap"
    server = f"{sys.executable} {HERE / 'plant_server.py'} --seed 1 --set joint9.x=1"
    done = subprocess.run([str(recorder_binary()), "--sim-fast", "--quiet", "--out", str(out),
                           "--duration", "1", "--sim-plant", server],
                          capture_output=True, text=True)
    assert done.returncode == 1, (done.returncode, done.stderr)
    lines = done.stderr.strip().splitlines()
    said = "plant_server: error: the hello's robot record:"
    assert any(line.startswith(said) for line in lines), lines
    assert lines[-1].startswith("recorder: error: ") and "plant_truth" in lines[-1], lines
    assert not out.exists()


class Skipped(Exception):
    """A test that cannot run here (reported as skipped, never as passed)."""


def skip(reason):
    if "pytest" in sys.modules:  # running under pytest: its own skip
        sys.modules["pytest"].skip(reason)
    raise Skipped(reason)


def test_e_analyzer_reads_out():
    """`analyzer info` (the analyzer's own reader, recorder::log_format::LogReader) opens OUT:
    closed, every tick, plant_truth there. Needs the analyzer binary (heavy to build: rerun,
    polars); skipped, and said so, without it."""
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    analyzer = Path(os.environ.get("ANALYZER", target / "debug" / "analyzer"))
    if not analyzer.exists():
        skip(f"no analyzer binary at {analyzer} (cargo build -p analyzer)")
    src = record("chirp", "--profile", "chirp", "--amplitude", "0.3", "--frequency", "0.3",
                 "--chirp-to", "3", "--duration", "5", "--seed", "3")
    out = plant(src, "chirp-out", "--seed", "41")
    info = subprocess.run([str(analyzer), "info", str(out)], capture_output=True, text=True)
    assert info.returncode == 0, info.stderr
    assert "closed:    yes" in info.stdout and "ticks:     2500" in info.stdout
    assert "plant_truth" in info.stdout and "sim_truth" not in info.stdout
    print("(e) analyzer info: " + " | ".join(info.stdout.splitlines()[1:4]))


# --- refusals, draws, the bridge --------------------------------------------------------------


def test_refuses_hold_runs_and_cut_off_files():
    held = record("held", "--hold", "0,0.4,-0.6", "--duration", "0.5")
    err = plant(held, "held-out", "--seed", "1", expect_rc=1)
    assert "--hold" in err and "open loop" in err and str(held) in err
    whole = record("short", "--profile", "sine", "--duration", "1")
    cut = WORK / "cut.mcap"
    cut.write_bytes(whole.read_bytes()[: whole.stat().st_size // 2])
    err = plant(cut, "cut-out", "--seed", "1", expect_rc=1)
    assert str(cut) in err and "recover" in err
    err = plant(whole, "bad-set", "--seed", "1", "--set", "joint1.motor.resistance_ohm=-2",
                expect_rc=1)
    assert "joint1.motor.resistance_ohm" in err


def test_draws_stay_in_documented_ranges():
    """200 seeds: every drawn parameter within the README's range around the nominal."""
    src = record("short", "--profile", "sine", "--duration", "1")
    robot = Log(src).metadata["robot"]
    nominal = lambda k: float(robot[k])  # noqa: E731
    delays = []
    for seed in range(200):
        p = plant_params.draw(robot, 1000.0, seed)
        plant_params.validate(p)
        delays.append(p["delay_s"])
        assert 0.2e-3 <= p["delay_s"] <= 0.8e-3
        for m in ("leg.m1_kg", "leg.m2_kg", "leg.m3_kg"):
            assert 0.02 <= abs(p[m] / nominal(m) - 1) <= 0.05
        for j in range(3):
            k = lambda f: f"joint{j}.{f}"  # noqa: E731
            assert 0.03 <= abs(p[k("motor.resistance_ohm")] / nominal(k("motor.resistance_ohm"))
                               - 1) <= 0.08
            assert 0.15 <= abs(p[k("motor.rotor_inertia_kg_m2")]
                               / nominal(k("motor.rotor_inertia_kg_m2")) - 1) <= 0.30
            assert 0.1 <= p[k("driver.drop_offset_v")] - nominal(k("driver.drop_offset_v")) <= 0.3
            assert 0.02 <= p[k("friction.coulomb_nm")] <= 0.06
            assert 0.005 <= p[k("friction.viscous_nm_s_per_rad")] <= 0.02
            assert 1.1 <= p[k("friction.static_ratio")] <= 1.3
            assert 0.0 <= p[k("pwm_phase_s")] < 1e-3
    assert np.ptp(delays) > 0.5e-3, "the draw must cover the range"
    assert plant_params.draw(robot, 1000.0, 5) == plant_params.draw(robot, 1000.0, 5)


def test_l298n_drop_and_pwm_follow_the_datasheet():
    drive = l298n.Drive(12.0, 2.18, 0.011, 50.0, 0.7, 1.40, 1.15, l298n.DROP_KNEE_V,
                        l298n.DROP_KNEE_CURRENT_A, l298n.DIODE_DROP_V)
    # ST L298, typical total saturation drop: 2.55 V at 1 A, 3.70 V at 2 A.
    assert abs(drive.drop_v(1.0) - 2.55) < 1e-3 and abs(drive.drop_v(2.0) - 3.70) < 1e-3
    i, di = drive.on_current_a(1.0, 0.0)  # stall at 12 V: R·i + V_drop(i) = 12 V
    assert abs(2.18 * i + drive.drop_v(i) - 12.0) < 1e-9 and 3.0 < i < 3.4
    assert abs(di + 1 / (2.18 + 1.15 + 0.7 / 0.15 * math.exp(-i / 0.15))) < 1e-9
    assert drive.on_current_a(1.0, 11.5)[0] == 0.0  # back-EMF above what the bridge gives
    assert drive.on_current_a(1.0, 11.0)[0] > 0.0  # ... but 1 V is above the drop's 0.7 V floor
    assert drive.on_current_a(-1.0, 0.0)[0] == -i
    assert drive.off_current_a(5.0) == (0.0, 0.0)  # fast decay: the motor coasts
    assert drive.off_current_a(15.0)[0] < 0.0  # above V_s + 2·V_f the diodes conduct
    for phase in (0.0, 0.37e-3, 0.99e-3):
        for duty in (0.1, 0.5, 0.93):
            assert abs(l298n.pwm_on_time_s(0.0123, 0.0123 + 7e-3, duty, 1e-3, phase)
                       - 7 * duty * 1e-3) < 1e-15
            on = l298n.pwm_on_time_s(phase, phase + duty * 1e-3, duty, 1e-3, phase)
            assert abs(on - duty * 1e-3) < 1e-15


def main():
    tests = [(name, f) for name, f in sorted(globals().items()) if name.startswith("test_")]
    failed, skipped = [], []
    for name, f in tests:
        try:
            f()
            print(f"ok   {name}")
        except Skipped as e:
            skipped.append(name)
            print(f"skip {name}: {e}")
        except Exception as e:  # noqa: BLE001 — report every test, then fail
            failed.append(name)
            print(f"FAIL {name}: {type(e).__name__}: {e}")
    print(f"{len(tests) - len(failed) - len(skipped)} passed, {len(failed)} failed, "
          f"{len(skipped)} skipped")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
