"""Re-simulates logged duties on the MuJoCo leg.

Timeline (per joint j): the duty of tick k reaches the motor at log_time[k] + delay (the log time
is the tick's encoder read, after which the loop sets the duty) and is held until the next tick's
duty arrives; before tick 0's arrives the duty is 0. The encoder is read at each log time: the
count is the angle then, quantised as the recorder logs it, and the sample time is what the
recorder's event path reports: the time of the last count change since the previous read (the
shaft crossing a cell boundary, interpolated linearly within the MuJoCo step), else the read
itself. The leg starts at rest at `q0` at the first log time. Events are the duty arrivals and
the reads (integer ns, so the delay is resolved to 1 ns); MuJoCo integrates from event to event
in equal steps of at most `timestep_s`, so no step straddles a change of duty (a breakaway or an
impact then happens at the right time, not on a fixed grid).

Within a step the duty is constant and the drive torque is the L298N's mean current over the step

    τ_j = η·N·k·(1/h)·[t_on·i_on(sgn d, E) + (h − t_on)·i_off(E)],   E = k·N·q̇

(t_on = |d|·h averaged, or the carrier's on-time in the step with `pwm = resolved`), linearised in
q̇ about the step's start: τ(q̇) ≈ τ(q̇0) − c·(q̇ − q̇0), with c·q̇0 added to the applied force
and c to the joint's damping, so MuJoCo applies the back-EMF's pull at every integrator stage
(exact for the straight-line drop, second order otherwise). The dry friction's limit follows the
breakaway curve

    F(q̇) = F_c·(1 + (r − 1)·exp(−(q̇/v_s)²)),   F_c = τ_c + η·N·k·I_nl

set as the joint's `frictionloss` before each step (MuJoCo then solves the stick/slip constraint).
With `friction_law = smooth` (cross-checks against `dynamics`) the friction is instead the
recorder's law F_c·tanh(q̇/ω_s), added to the passive force at every integrator stage.
"""

import collections
import math

import mujoco
import numpy as np

import leg_mjcf
import plant_params as pp
from l298n import pwm_on_time_s as pwm_on


class PlantResult:
    def __init__(self, counts, sample_offset_nanos, q_rad, stop_contact_s, steps):
        self.counts = counts  # [ticks, joints], as logged, read at each log time
        self.sample_offset_nanos = sample_offset_nanos  # [ticks, joints], last count change − read
        self.q_rad = q_rad  # [ticks, joints], the true angle at each read
        self.stop_contact_s = stop_contact_s  # per joint, time spent beyond a stop
        self.steps = steps


class LegPlant:
    def __init__(self, p):
        pp.validate(p)
        self.p = p
        self.xml = leg_mjcf.mjcf(p)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.drives = [pp.drive(p, j) for j in range(pp.JOINTS)]
        self.kinetic_nm = [pp.kinetic_friction_nm(p, j) for j in range(pp.JOINTS)]
        self.limits = [
            pp.parse_range(p[pp.joint_key(j, "range_rad")], "range_rad") for j in range(pp.JOINTS)
        ]

    def delay_nanos(self):
        return int(round(self.p["delay_s"] * 1e9))

    def run(self, log_time_nanos, duty, q0_rad, counts_per_rad, encoder_inverted):
        """Encoder reads at `log_time_nanos` [ticks] (integer ns, any origin, increasing) for
        `duty` [ticks, joints] applied from the same times."""
        log_times = np.asarray(log_time_nanos, dtype=np.int64)
        reads_l = (log_times - int(log_times[0])).tolist()
        duties = np.asarray(duty, dtype=float).tolist()
        n = len(reads_l)
        q_out = np.empty((n, pp.JOINTS))
        counts_out = np.empty((n, pp.JOINTS), dtype=np.int64)
        offsets_out = np.zeros((n, pp.JOINTS), dtype=np.int64)
        delay = self.delay_nanos()
        with LegStepper(self, q0_rad, counts_per_rad, encoder_inverted) as leg:
            for k, read in enumerate(reads_l):
                q_out[k], counts_out[k], offsets_out[k] = leg.read(read)
                leg.schedule(read + delay, duties[k])
            return PlantResult(counts_out, offsets_out, q_out, leg.contact, leg.steps)


class LegStepper:
    """The plant stepped from read to read, for a file's duties (`LegPlant.run`) or in the
    recorder's loop (plant_server.py). Times are integer ns from the first read. `read(t)`
    integrates to t and reads the encoders; `schedule(t, duty)` makes `duty` act from t (not
    before the time reached). A context manager: the smooth friction law's MuJoCo callback is
    global, and is set for the stepper's life."""

    def __init__(self, plant, q0_rad, counts_per_rad, encoder_inverted):
        p, m = plant.p, plant.model
        self.plant, self.m = plant, m
        self.d = mujoco.MjData(m)
        self.d.qpos[:] = q0_rad
        self.d.qvel[:] = 0.0
        mujoco.mj_forward(m, self.d)
        joints = range(pp.JOINTS)
        self.cpr = [float(c) for c in counts_per_rad]
        self.inverted = [bool(i) for i in encoder_inverted]
        self.h_max = p["timestep_s"]
        self.period = 1.0 / p["pwm_frequency_hz"]
        self.phases = [p[pp.joint_key(j, "pwm_phase_s")] for j in joints]
        self.dry = p["friction_law"] == "dry"
        self.resolved = p["pwm"] == "resolved"
        self.ratio = [p[pp.joint_key(j, "friction.static_ratio")] for j in joints]
        self.v_s = [p[pp.joint_key(j, "friction.stribeck_speed_rad_s")] for j in joints]
        self.viscous = [p[pp.joint_key(j, "friction.viscous_nm_s_per_rad")] for j in joints]
        self.now = 0
        self.previous_read = None
        self.pending = collections.deque()  # (from ns, duty per joint), in time order
        self.cell = [wire_count(q0_rad[j] * self.cpr[j], self.inverted[j]) for j in joints]
        self.last_change_ns = [None, None, None]  # since the previous read
        self.duty_now = [0.0, 0.0, 0.0]
        self.contact = [0.0, 0.0, 0.0]
        self.steps = 0
        self.smoothing = None
        if not self.dry:
            self.smoothing = [p[pp.joint_key(j, "friction.smoothing_rad_s")] for j in joints]

    def __enter__(self):
        if not self.dry:
            kinetic, smoothing = self.plant.kinetic_nm, self.smoothing

            def smooth_friction(_m, data):
                for j in range(pp.JOINTS):
                    data.qfrc_passive[j] -= kinetic[j] * math.tanh(data.qvel[j] / smoothing[j])

            mujoco.set_mjcb_passive(smooth_friction)
        return self

    def __exit__(self, *_):
        if not self.dry:
            mujoco.set_mjcb_passive(None)

    def schedule(self, at_nanos, duty):
        self.pending.append((max(at_nanos, self.now), list(duty)))

    def read(self, t_nanos):
        """Integrates to `t_nanos` (≥ the time reached) and returns the true angles, the counts
        and the sample offsets (the last count change since the previous read, minus t)."""
        self.advance_to(t_nanos)
        q = self.d.qpos.tolist()
        counts = list(self.cell)
        offsets = [0, 0, 0]
        for j in range(pp.JOINTS):
            if self.last_change_ns[j] is not None:
                # Strictly after the previous read, at or before this one.
                floor_ns = self.previous_read + 1 if self.previous_read is not None else t_nanos
                at = min(t_nanos, max(floor_ns, round(self.last_change_ns[j])))
                offsets[j] = at - t_nanos
            self.last_change_ns[j] = None
        self.previous_read = t_nanos
        return q, counts, offsets

    def advance_to(self, t_nanos):
        """Integrates from the time reached to `t_nanos`, splitting at each scheduled duty's
        start, so no MuJoCo step straddles a change of duty."""
        if t_nanos < self.now:
            raise ValueError(f"time goes back: {t_nanos} ns after {self.now} ns")
        while True:
            while self.pending and self.pending[0][0] <= self.now:
                self.duty_now = self.pending.popleft()[1]
            end = min(t_nanos, self.pending[0][0]) if self.pending else t_nanos
            if end <= self.now:
                return
            self._integrate(self.now, end)
            self.now = end

    def _integrate(self, event, next_event):
        """From `event` to `next_event` (ns) in equal MuJoCo steps of at most the timestep, the
        duty held."""
        m, d = self.m, self.d
        joints = range(pp.JOINTS)
        drives, kinetic = self.plant.drives, self.plant.kinetic_nm
        cpr, inverted, limits = self.cpr, self.inverted, self.plant.limits
        span = (next_event - event) * 1e-9
        substeps = max(1, math.ceil(span / self.h_max - 1e-9))
        h = span / substeps
        m.opt.timestep = h
        t = event * 1e-9
        h_ns = h * 1e9
        t_ns = float(event)
        torque = [0.0, 0.0, 0.0]
        friction = [0.0, 0.0, 0.0]
        damping = [0.0, 0.0, 0.0]
        for _ in range(substeps):
            v = d.qvel.tolist()
            for j in joints:
                drv = drives[j]
                qd = v[j]
                emf = drv.back_emf_v(qd)
                i, slope = drv.off_current_a(emf)
                dj = self.duty_now[j]
                if dj != 0.0:
                    on = pwm_on(t, t + h, abs(dj), self.period, self.phases[j]) \
                        if self.resolved else abs(dj) * h
                    if on > 0.0:
                        i_on, di_on = drv.on_current_a(1.0 if dj > 0 else -1.0, emf)
                        frac = on / h
                        i = frac * i_on + (1.0 - frac) * i
                        slope = frac * di_on + (1.0 - frac) * slope
                # The back-EMF's pull as a damping c, applied at every integrator stage.
                c = -drv.torque_per_a * drv.k * drv.n * slope
                torque[j] = drv.torque_per_a * i + c * qd
                damping[j] = self.viscous[j] + c
                if self.dry:
                    x = qd / self.v_s[j]
                    friction[j] = kinetic[j] * (1.0 + (self.ratio[j] - 1.0) * math.exp(-x * x))
            d.qfrc_applied[:] = torque
            m.dof_damping[:] = damping
            if self.dry:
                m.dof_frictionloss[:] = friction
            q_before = d.qpos.tolist()
            mujoco.mj_step(m, d)
            self.steps += 1
            t += h
            for j in joints:
                x_a, x_b = q_before[j] * cpr[j], d.qpos[j] * cpr[j]
                now = wire_count(x_b, inverted[j])
                if now != self.cell[j]:
                    self.cell[j] = now
                    crossed = last_boundary(x_a, x_b, inverted[j])
                    frac = (crossed - x_a) / (x_b - x_a) if x_b != x_a else 1.0
                    self.last_change_ns[j] = t_ns + h_ns * min(1.0, max(0.0, frac))
            t_ns += h_ns
            for j in joints:
                lim = limits[j]
                if lim is not None and not lim[0] <= d.qpos[j] <= lim[1]:
                    self.contact[j] += h


def wire_count(x, encoder_inverted):
    """The logged count at x = q·counts/rad (log_io.counts_from_angle for one value)."""
    return -math.floor(-x) if encoder_inverted else math.floor(x)


def last_boundary(x_a, x_b, encoder_inverted):
    """The last cell boundary (an integer of x) crossed going from x_a to x_b: floor's cells are
    [n, n+1), an inverted encoder's (n−1, n]."""
    if x_b > x_a:
        return math.ceil(x_b) - 1 if encoder_inverted else math.floor(x_b)
    return math.ceil(x_b) if encoder_inverted else math.floor(x_b) + 1
