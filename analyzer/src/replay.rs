//! Simulating the logged commands and aligning the prediction with the measurement.
//!
//! The duty of tick k is held from the tick's sample time t_k to t_{k+1}, as the control loop held
//! it, so the model is integrated hold interval by hold interval (RK4, one step per interval unless
//! it is longer than `max_step_secs`: the recorder's own sim leg does exactly this). The predicted
//! angle at each joint's sample time is a cubic Hermite interpolation between the states that
//! bracket it, using the predicted velocities — exact at the grid points, O(h⁴) between.
//!
//! The actuation delay δ (the model's `delay_s`) moves each duty's start: tick k's duty reaches
//! the motors at t_k + δ and holds until tick k+1's arrives, so two duties act within a hold
//! interval. It stays one RK4 step, with the drive torques of the two weighted by the time each
//! acts ([`dynamics::Plant::derivative_blended`]: the step's velocity change to first order, its
//! position within δ·(h − δ)/2·Δq̈, 1e-4 rad at most at 2 ms, for half the cost of splitting
//! the step; the recorder's sim leg steps its delay the same way). At δ = 0 it is the step
//! above exactly. Before tick 0's duty arrives the duty is 0.
//!
//! Prediction restarts from the measured state at the start of every window (the whole run for
//! open loop, every `horizon_secs` for the k-step-ahead error). The measured state is the
//! measured angles and a velocity fitted so the model reproduces the first `state_fit_secs` of
//! measurements (`replay/state_fit.rs`); the fit's last simulation is the window's first ticks.

use dynamics::nalgebra::SVector;
use dynamics::{JointAngles, LegModel, Plant, Vector3, rk4_step};

use minibot_log::JOINT_COUNT;
use rayon::prelude::*;

mod state_fit;
mod tangent;

use state_fit::StateFitCache;
use tangent::Tangent;

/// What the replay is given, in seconds from the first tick.
pub struct ReplayInput<'a> {
    /// Start of each hold (tick k's sample time), s; strictly ascending.
    pub hold_times_secs: &'a [f64],
    /// Duty of each tick, per joint (f32 as logged: exact, and half the memory).
    pub duty: [&'a [f32]; JOINT_COUNT],
    /// When each joint's angle was sampled, s.
    pub sample_times_secs: [&'a [f64]; JOINT_COUNT],
    /// Measured angles, rad.
    pub measured_q_rad: [&'a [f64]; JOINT_COUNT],
}

impl<'a> ReplayInput<'a> {
    /// The ticks `range` alone (their times unchanged): a part of the recording, indexed from
    /// its first tick.
    pub fn part(&self, range: std::ops::Range<usize>) -> ReplayInput<'a> {
        ReplayInput {
            hold_times_secs: &self.hold_times_secs[range.clone()],
            duty: self.duty.map(|d| &d[range.clone()]),
            sample_times_secs: self.sample_times_secs.map(|s| &s[range.clone()]),
            measured_q_rad: self.measured_q_rad.map(|q| &q[range.clone()]),
        }
    }

    fn len(&self) -> usize {
        self.hold_times_secs.len()
    }
    fn measured(&self, k: usize) -> Vector3<f64> {
        Vector3::from_fn(|j, _| self.measured_q_rad[j][k])
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReplayOptions {
    /// Actuation delay δ ≥ 0, s: tick k's duty acts from t_k + δ.
    pub delay_secs: f64,
    /// Restart from the measured state this often, s; `None` for one open-loop run.
    pub horizon_secs: Option<f64>,
    /// Measurements used to fit the velocity at each restart, s. With none (0, or less than
    /// the tick after the restart) there is no fit: each restart starts at rest at the readings.
    pub state_fit_secs: f64,
    /// Longest RK4 step, s; longer hold intervals are cut into equal steps.
    pub max_step_secs: f64,
}

/// Predicted angles at each joint's sample times, and where each prediction window started.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    pub q_rad: [Vec<f64>; JOINT_COUNT],
    pub window_starts: Vec<usize>,
}

/// Runs the replay; windows are independent, so they are spread over the cores.
pub fn replay<M: LegModel + Sync>(
    plant: &Plant<M>,
    input: &ReplayInput<'_>,
    options: &ReplayOptions,
) -> Prediction {
    replay_warm(plant, input, options, None).0
}

/// Each window's fitted initial state and the state fit's last Jacobian, from one replay: a
/// replay of nearly the same model (the fit's finite differences and trial steps) starts its
/// state fits there and reuses the Jacobian (until a step with it fails), so each takes two or
/// three simulations of the first `state_fit_secs` instead of about ten (off: see
/// `WARM_STATE_FITS`).
#[derive(Debug, Clone, Default)]
pub struct WarmStart {
    windows: Vec<Option<StateFitCache>>,
}

/// As [`replay`], its state fits started from `warm` (a [`WarmStart`] of the same data and
/// options) when given; also returns this replay's own.
pub fn replay_warm<M: LegModel + Sync>(
    plant: &Plant<M>,
    input: &ReplayInput<'_>,
    options: &ReplayOptions,
    warm: Option<&WarmStart>,
) -> (Prediction, WarmStart) {
    let n = input.len();
    let window_starts = window_starts(input.hold_times_secs, options.horizon_secs);
    let warm = warm.filter(|w| w.windows.len() == window_starts.len());
    let (q_rad, fits) = predict_windows(plant, input, options, &window_starts, n, warm);
    let caches = fits.into_iter().map(|f| f.0).collect();
    (
        Prediction {
            q_rad,
            window_starts,
        },
        WarmStart { windows: caches },
    )
}

/// The windows starting at `starts` (ticks of `input`, ascending), each predicted up to the
/// next start and the last up to `end`: the columns of ticks `starts[0]..end`. A window reads
/// only its own ticks, and before its start the duties still acting at it (a delayed one): on
/// a view of the recording that holds those, it is predicted exactly as on the whole
/// (`analysis::tests::the_analysis_pushed_in_blocks_is_the_analysis_of_the_whole`).
pub fn replay_windows<M: LegModel + Sync>(
    plant: &Plant<M>,
    input: &ReplayInput<'_>,
    options: &ReplayOptions,
    starts: &[usize],
    end: usize,
) -> [Vec<f64>; JOINT_COUNT] {
    predict_windows(plant, input, options, starts, end, None).0
}

/// Each fit's cache and its simulations (all, and carrying the Jacobian).
type WindowFit = (Option<StateFitCache>, usize, usize);

fn predict_windows<M: LegModel + Sync>(
    plant: &Plant<M>,
    input: &ReplayInput<'_>,
    options: &ReplayOptions,
    starts: &[usize],
    end: usize,
    warm: Option<&WarmStart>,
) -> ([Vec<f64>; JOINT_COUNT], Vec<WindowFit>) {
    let options = &substepped(plant, options);
    let context = Context {
        plant,
        input,
        options,
    };
    let first = starts.first().copied().unwrap_or(end);
    // Each window is predicted on its own (rayon spreads them over the cores), straight into its
    // part of the output columns: no per-window columns to concatenate (an hour at 1 kHz would
    // hold a second copy of ~86 MB per run for the length of the concatenation).
    let mut q_rad: [Vec<f64>; JOINT_COUNT] = std::array::from_fn(|_| vec![0.0; end - first]);
    let mut parts: Vec<(usize, usize, [&mut [f64]; JOINT_COUNT])> =
        Vec::with_capacity(starts.len());
    {
        let [q0, q1, q2] = &mut q_rad;
        let mut rest: [&mut [f64]; JOINT_COUNT] =
            [q0.as_mut_slice(), q1.as_mut_slice(), q2.as_mut_slice()];
        for (w, &s) in starts.iter().enumerate() {
            let e = starts.get(w + 1).copied().unwrap_or(end);
            let split = rest.map(|column| column.split_at_mut(e - s));
            let [(a0, b0), (a1, b1), (a2, b2)] = split;
            parts.push((w, s, [a0, a1, a2]));
            rest = [b0, b1, b2];
        }
    }
    // In window order (rayon's collect keeps it).
    let fits: Vec<WindowFit> = parts
        .into_par_iter()
        .map(|(w, s, mut out)| {
            let e = s + out[0].len();
            let cached = warm.and_then(|c| c.windows[w].as_ref());
            let mut write = |k: usize, q: Vector3<f64>| {
                for j in 0..JOINT_COUNT {
                    out[j][k - s] = q[j];
                }
            };
            let (mut predictor, fit) = start_window(context, (s, e), cached, &mut write);
            predictor.run_to(e, write);
            (fit.cache, fit.simulations, fit.tangent_simulations)
        })
        .collect();
    log::debug!(
        "replay: {} windows, {} state-fit simulations ({} carrying the Jacobian)",
        fits.len(),
        fits.iter().map(|f| f.1).sum::<usize>(),
        fits.iter().map(|f| f.2).sum::<usize>()
    );
    (q_rad, fits)
}

/// The open-loop prediction (one run from the measured state at tick 0) between two parts of
/// the recording: where it stands, in ticks of the recording, so that run on part by part
/// ([`OpenLoop::run_to`]) it gives, tick for tick, what [`replay`]'s one run gives.
#[derive(Debug, Clone)]
pub struct OpenLoop {
    /// The next tick to emit.
    k: usize,
    /// The state at t_k.
    x: State,
    /// The state at the previous tick and its time.
    prev: Option<(State, f64)>,
    /// The next tick whose duty has not arrived.
    next_duty: usize,
}

impl OpenLoop {
    /// Starts from the state fitted at the recording's first tick, on `input`, the recording's
    /// first part (from tick 0, holding the state fit's ticks and one more, or the whole
    /// recording); the fit's simulation gives the first ticks, to `emit(k, q)`.
    pub fn start<M: LegModel>(
        plant: &Plant<M>,
        input: &ReplayInput<'_>,
        options: &ReplayOptions,
        mut emit: impl FnMut(usize, Vector3<f64>),
    ) -> OpenLoop {
        let options = &open_loop_options(plant, options);
        let context = Context {
            plant,
            input,
            options,
        };
        let (predictor, _) = start_window(context, (0, input.len()), None, &mut emit);
        Self::paused(&predictor, 0)
    }

    /// The next tick it predicts.
    pub fn next_tick(&self) -> usize {
        self.k
    }

    /// The first tick a part given to [`OpenLoop::run_to`] must hold: the one whose duty acts
    /// now (a delayed duty), or the next tick.
    pub fn first_tick_read(&self) -> usize {
        self.next_duty.saturating_sub(1).min(self.k)
    }

    /// Predicts on up to tick `end` (exclusive) on `input`, the recording's ticks from `base` on
    /// (from [`OpenLoop::first_tick_read`] at most, to the tick after `end` when there is one),
    /// calling `emit(k, q)` with the recording's tick k.
    pub fn run_to<M: LegModel>(
        &mut self,
        plant: &Plant<M>,
        (input, base): (&ReplayInput<'_>, usize),
        options: &ReplayOptions,
        end: usize,
        mut emit: impl FnMut(usize, Vector3<f64>),
    ) {
        assert!(
            base <= self.first_tick_read(),
            "the part from tick {base} misses tick {}",
            self.first_tick_read()
        );
        let options = &open_loop_options(plant, options);
        let context = Context {
            plant,
            input,
            options,
        };
        let mut predictor = Predictor {
            context,
            k: self.k - base,
            x: self.x,
            prev: self.prev,
            arrivals: Arrivals {
                next: self.next_duty - base,
            },
            duties: Vec::with_capacity(4),
            tangent: None,
        };
        predictor.run_to(end - base, |k, q| emit(base + k, q));
        *self = Self::paused(&predictor, base);
    }

    fn paused<M>(predictor: &Predictor<'_, M>, base: usize) -> OpenLoop {
        OpenLoop {
            k: base + predictor.k,
            x: predictor.x,
            prev: predictor.prev,
            next_duty: base + predictor.arrivals.next,
        }
    }
}

fn open_loop_options<M: LegModel>(plant: &Plant<M>, options: &ReplayOptions) -> ReplayOptions {
    ReplayOptions {
        horizon_secs: None,
        ..substepped(plant, options)
    }
}

/// How many ticks the analysis's open loop predicts between two looks at whether it has spun off
/// (a second at 1 kHz).
pub const OPEN_LOOP_BLOCK_TICKS: usize = 1000;

/// `options` with the RK4 step a stick-slip joint asks for (T_s/4: stable is not accurate
/// there): every hold is sub-stepped to it.
fn substepped<M: LegModel>(plant: &Plant<M>, options: &ReplayOptions) -> ReplayOptions {
    ReplayOptions {
        max_step_secs: plant
            .substep_secs()
            .map_or(options.max_step_secs, |(_, h)| h.min(options.max_step_secs)),
        ..*options
    }
}

/// Window `s..e` under way: its state fitted (`state_fit.rs`, from `warm` when given), the ticks
/// the fit's last simulation already predicted given to `emit`, and the predictor at the first
/// tick it did not. (That simulation started from the fitted state itself, so the window goes
/// on from where it stopped: the fit window is not simulated twice.)
fn start_window<'a, M: LegModel>(
    context: Context<'a, M>,
    (s, e): (usize, usize),
    warm: Option<&StateFitCache>,
    emit: &mut impl FnMut(usize, Vector3<f64>),
) -> (Predictor<'a, M>, state_fit::StateFit<'a, M>) {
    let mut fit = state_fit::initial_state(context, (s, e), warm);
    let predictor = match fit.resume.take() {
        Some((predictor, fitted_q)) => {
            for (i, q) in fitted_q.into_iter().enumerate() {
                emit(s + i, q);
            }
            predictor
        }
        None => Predictor::start(context, s, fit.state),
    };
    (predictor, fit)
}

/// Indices where prediction windows start: 0, then the first tick at or after each multiple of
/// the horizon.
pub fn window_starts(times: &[f64], horizon_secs: Option<f64>) -> Vec<usize> {
    let mut starts = vec![0];
    if let (Some(h), Some(&t0)) = (horizon_secs, times.first()) {
        // The index of the horizon interval each tick falls in; a window starts where it changes.
        // (Computed, not accumulated: no loop that a tiny horizon could make endless.)
        let slot = |t: f64| ((t - t0) / h).floor();
        for k in 1..times.len() {
            if slot(times[k]) > slot(times[k - 1]) {
                starts.push(k);
            }
        }
    }
    starts
}

type State = SVector<f64, 6>;

/// Whether a [`WarmStart`] is used. Off: a warm state fit stops at a slightly different point
/// than a cold one, and the fit's finite differences see that as noise in the objective (a
/// probe measured it when this was written; it was a debugging harness and is gone, 4a99c14);
/// cold fits cost more but are smooth.
const WARM_STATE_FITS: bool = false;

/// Which duty acts on the motors as time goes on: tick m's from t_m + δ (zero before tick 0's).
#[derive(Debug, Clone, Copy)]
struct Arrivals {
    /// The next tick whose duty has not arrived yet.
    next: usize,
}

impl Arrivals {
    /// The arrivals as they stand at tick `k`'s sample time: every duty with t_m + δ ≤ t_k has
    /// arrived.
    fn at(input: &ReplayInput<'_>, k: usize, delay: f64) -> Self {
        let t = input.hold_times_secs;
        // The hold times ascend, so a binary search; with δ = 0 this is k + 1.
        let next = t.partition_point(|&tm| tm + delay <= t[k]);
        Self { next }
    }

    fn duty(&self, input: &ReplayInput<'_>) -> Vector3<f64> {
        match self.next.checked_sub(1) {
            Some(m) => Vector3::from_fn(|j, _| f64::from(input.duty[j][m])),
            None => Vector3::zeros(),
        }
    }
}

/// Integrates from `from` (tick `k`'s sample time or later) to `to` in equal RK4 steps of at
/// most `max_step_secs` (a gap of hours between two ticks, a stalled recorder, is not worth a
/// billion steps: at most 100 000), each with the duties that act during it blended by the time
/// each acts; `arrivals` moves on with them.
/// With `tangent`, ∂x/∂p is stepped along (`tangent.rs`).
fn advance<M: LegModel>(
    Context {
        plant,
        input,
        options,
    }: Context<'_, M>,
    arrivals: &mut Arrivals,
    x: &State,
    (from, to): (f64, f64),
    duties: &mut Vec<(Vector3<f64>, f64)>,
    mut tangent: Option<&mut Tangent>,
) -> State {
    const MAX_STEPS_PER_HOLD: f64 = 100_000.0;
    let t = input.hold_times_secs;
    let span = to - from;
    let steps = (span / options.max_step_secs * (1.0 - 1e-12))
        .ceil()
        .clamp(1.0, MAX_STEPS_PER_HOLD) as usize;
    let h = span / steps as f64;
    let mut x = *x;
    for i in 0..steps {
        let a = from + i as f64 * h;
        let b = if i + 1 == steps { to } else { a + h };
        // Duties that arrived by the step's start (at δ = 0, tick k's own at t_k).
        while t
            .get(arrivals.next)
            .is_some_and(|&tm| tm + options.delay_secs <= a)
        {
            arrivals.next += 1;
        }
        duties.clear();
        let mut at = a;
        while let Some(arrival) = t
            .get(arrivals.next)
            .map(|&tm| tm + options.delay_secs)
            .filter(|&arrival| arrival < b)
        {
            duties.push((arrivals.duty(input), (arrival - at) / (b - a)));
            at = arrival;
            arrivals.next += 1;
        }
        duties.push((arrivals.duty(input), (b - at) / (b - a)));
        // The step's later stages take their angles' sines and cosines from the step's start
        // by the addition theorem (`JointAngles::moved_to`): three of four `sin_cos` sets.
        let start = JointAngles::new(x.fixed_rows::<3>(0).into_owned());
        let angles_at = |y: &State| start.moved_to(y.fixed_rows::<3>(0).into_owned());
        let f = |y: &State| plant.derivative_blended_at(y, duties, &angles_at(y));
        match tangent.as_deref_mut() {
            None => x = rk4_step(|_, x| f(x), 0.0, &x, h),
            Some(v) => {
                // The same RK4 step (the same states to the bit); the flow's Jacobian at the
                // second stage, the step's midpoint, by forward differences of f there.
                let mut stage = 0;
                let mut a = None;
                x = rk4_step(
                    |_, y| {
                        let angles = angles_at(y);
                        let dy = plant.derivative_blended_at(y, duties, &angles);
                        stage += 1;
                        if stage == 2 {
                            a = Some(
                                plant
                                    .acceleration_jacobian(y, duties, &dy, &angles)
                                    .unwrap_or_else(|| tangent::flow_jacobian(&f, y, &dy)),
                            );
                        }
                        dy
                    },
                    0.0,
                    &x,
                    h,
                );
                if let Some(a) = a {
                    tangent::propagate(&a, h, v);
                }
            }
        }
    }
    x
}

/// Cubic Hermite interpolation of q between two states `span` apart, at `s` into the interval.
fn hermite(a: &State, b: &State, span: f64, s: f64) -> Vector3<f64> {
    let w = hermite_weights(span, s);
    Vector3::from_fn(|j, _| w[0] * a[j] + w[1] * a[j + 3] + w[2] * b[j] + w[3] * b[j + 3])
}

/// The weights of q_a, q̇_a, q_b and q̇_b in [`hermite`]'s interpolant (linear in the states, so
/// the same weights interpolate their tangents).
fn hermite_weights(span: f64, s: f64) -> [f64; 4] {
    let u = (s / span).clamp(0.0, 1.0);
    let (u2, u3) = (u * u, u * u * u);
    let h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
    let h10 = u3 - 2.0 * u2 + u;
    let h01 = -2.0 * u3 + 3.0 * u2;
    let h11 = u3 - u2;
    [h00, h10 * span, h01, h11 * span]
}

/// Row `j` of ∂q/∂p for [`hermite`]'s interpolant of joint `j` between states with tangents
/// `va` and `vb`.
fn hermite_tangent_row(
    va: &Tangent,
    vb: &Tangent,
    w: &[f64; 4],
    j: usize,
) -> dynamics::nalgebra::SMatrix<f64, 1, 6> {
    va.row(j) * w[0] + va.row(j + 3) * w[1] + vb.row(j) * w[2] + vb.row(j + 3) * w[3]
}

/// What every step of a replay shares.
struct Context<'a, M> {
    plant: &'a Plant<M>,
    input: &'a ReplayInput<'a>,
    options: &'a ReplayOptions,
}

// By hand: a derive would ask for `M: Copy`, and only references are copied.
impl<M> Clone for Context<'_, M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M> Copy for Context<'_, M> {}

/// A prediction under way: the state at tick `k`'s sample time and what the ticks after it
/// need (the previous state for joints sampled before the hold's start, the duties that have
/// arrived). Stopped at some tick and run on, it gives exactly what one run gives.
struct Predictor<'a, M> {
    context: Context<'a, M>,
    /// The next tick to emit.
    k: usize,
    /// The state at t_k.
    x: State,
    /// The state at the previous tick and its time.
    prev: Option<(State, f64)>,
    arrivals: Arrivals,
    /// Scratch for [`advance`]'s duties (no allocation per tick).
    duties: Vec<(Vector3<f64>, f64)>,
    /// When the state fit asks for it: ∂x/∂p at t_k and at the previous tick (`tangent.rs`).
    tangent: Option<(Tangent, Option<Tangent>)>,
}

/// ∂q/∂p at one tick's sample times: a row per joint.
type TickTangent = dynamics::nalgebra::SMatrix<f64, 3, 6>;

impl<'a, M: LegModel> Predictor<'a, M> {
    /// A prediction from state `x0` at tick `s`.
    fn start(context: Context<'a, M>, s: usize, x0: State) -> Self {
        let Context { input, options, .. } = context;
        Self {
            context,
            k: s,
            x: x0,
            prev: None,
            // The duties that have reached the motors by t_s: with a delay, tick s−1's still acts.
            arrivals: Arrivals::at(input, s, options.delay_secs),
            duties: Vec::with_capacity(4),
            tangent: None,
        }
    }

    /// As [`Predictor::start`], carrying ∂x/∂p from `v0` = ∂x0/∂p (see [`Predictor::run_tangent_to`]).
    fn start_with_tangent(context: Context<'a, M>, s: usize, x0: State, v0: Tangent) -> Self {
        Self {
            tangent: Some((v0, None)),
            ..Self::start(context, s, x0)
        }
    }

    /// Stops carrying the tangent: the rest of the window runs at a plain simulation's cost.
    fn drop_tangent(&mut self) {
        self.tangent = None;
    }

    /// Predicts the ticks up to `e` (exclusive), calling `emit(k, q_at_sample_times)` per tick.
    fn run_to(&mut self, e: usize, mut emit: impl FnMut(usize, Vector3<f64>)) {
        self.run_tangent_to(e, |k, q, _| emit(k, q));
    }

    /// As [`Predictor::run_to`], also giving ∂q/∂p at each tick's sample times (zeros when the
    /// predictor was not started with a tangent).
    fn run_tangent_to(
        &mut self,
        e: usize,
        mut emit: impl FnMut(usize, Vector3<f64>, &TickTangent),
    ) {
        let context = self.context;
        let input = context.input;
        let t = input.hold_times_secs;
        let n = input.len();
        let mut rows = TickTangent::zeros();
        while self.k < e {
            let k = self.k;
            let x = self.x;
            let mut v_next = self.tangent.map(|(v, _)| v);
            // The state at the end of this hold, if there is a next tick to hold until.
            let next = (k + 1 < n).then(|| {
                advance(
                    context,
                    &mut self.arrivals,
                    &x,
                    (t[k], t[k + 1]),
                    &mut self.duties,
                    v_next.as_mut(),
                )
            });
            let (prev, arrivals, tangent) = (&self.prev, self.arrivals, &self.tangent);
            let q = Vector3::from_fn(|j, _| {
                let ts = input.sample_times_secs[j][k];
                if ts == t[k] {
                    if let Some((v, _)) = &tangent {
                        rows.set_row(j, &v.row(j));
                    }
                    x[j]
                } else if ts > t[k] {
                    match &next {
                        Some(b) => {
                            let w = hermite_weights(t[k + 1] - t[k], ts - t[k]);
                            if let (Some((v, _)), Some(vb)) = (&tangent, &v_next) {
                                rows.set_row(j, &hermite_tangent_row(v, vb, &w, j));
                            }
                            hermite(&x, b, t[k + 1] - t[k], ts - t[k])[j]
                        }
                        // The last tick: its duty is held on, so integrate up to the sample.
                        None => {
                            let mut a = arrivals;
                            let mut v = tangent.map(|(v, _)| v);
                            let at_sample = advance(
                                context,
                                &mut a,
                                &x,
                                (t[k], ts),
                                &mut Vec::new(),
                                v.as_mut(),
                            );
                            if let Some(v) = &v {
                                rows.set_row(j, &v.row(j));
                            }
                            at_sample[j]
                        }
                    }
                } else {
                    match prev {
                        Some((a, ta)) => {
                            let w = hermite_weights(t[k] - ta, ts - ta);
                            if let Some((v, Some(va))) = &tangent {
                                rows.set_row(j, &hermite_tangent_row(va, v, &w, j));
                            }
                            hermite(a, &x, t[k] - ta, ts - ta)[j]
                        }
                        None => {
                            if let Some((v, _)) = &tangent {
                                rows.set_row(j, &v.row(j));
                            }
                            x[j]
                        }
                    }
                }
            });
            emit(k, q, &rows);
            self.prev = Some((x, t[k]));
            if let Some(b) = next {
                self.x = b;
            }
            if let (Some((v, prev_v)), Some(vb)) = (&mut self.tangent, v_next) {
                *prev_v = Some(*v);
                *v = vb;
            }
            self.k += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dynamics::{Command, JointActuator, LegParams, LegState, SpatialLeg};

    fn plant() -> Plant<SpatialLeg> {
        Plant::with_actuators(
            SpatialLeg::new(LegParams::si()),
            [JointActuator::default(); JOINT_COUNT],
        )
    }

    /// A "recording" made by stepping the plant exactly as the recorder's sim leg does.
    #[allow(clippy::needless_range_loop)] // k indexes three joints' columns at once
    fn synthetic(
        n: usize,
        dt: f64,
        v0: Vector3<f64>,
    ) -> (Vec<f64>, [Vec<f32>; JOINT_COUNT], [Vec<f64>; JOINT_COUNT]) {
        let p = plant();
        let times: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
        let duty: [Vec<f32>; JOINT_COUNT] = std::array::from_fn(|j| {
            (0..n)
                .map(|k| (0.5 * ((k as f64) * 0.01 + j as f64).sin()) as f32)
                .collect()
        });
        let mut x = LegState::new(Vector3::new(0.2, -0.3, 0.4), v0).to_vector();
        let mut q: [Vec<f64>; JOINT_COUNT] = std::array::from_fn(|_| Vec::new());
        for k in 0..n {
            for j in 0..JOINT_COUNT {
                q[j].push(x[j]);
            }
            let d = Vector3::from_fn(|j, _| f64::from(duty[j][k]));
            x = rk4_step(|_, x| p.derivative(x, &Command::Duty(d)), 0.0, &x, dt);
        }
        (times, duty, q)
    }

    /// The replay's input for a synthetic recording whose joints are all read at the ticks.
    fn sampled_at_the_ticks<'a>(
        times: &'a [f64],
        duty: &'a [Vec<f32>; JOINT_COUNT],
        q: &'a [Vec<f64>; JOINT_COUNT],
    ) -> ReplayInput<'a> {
        ReplayInput {
            hold_times_secs: times,
            duty: [&duty[0], &duty[1], &duty[2]],
            sample_times_secs: [times, times, times],
            measured_q_rad: [&q[0], &q[1], &q[2]],
        }
    }

    #[test]
    fn replaying_the_plant_itself_reproduces_it_open_loop_and_per_window() {
        let (times, duty, q) = synthetic(1500, 0.002, Vector3::new(0.5, -1.0, 2.0));
        let input = sampled_at_the_ticks(&times, &duty, &q);
        for horizon in [None, Some(0.5)] {
            let options = ReplayOptions {
                delay_secs: 0.0,
                horizon_secs: horizon,
                state_fit_secs: 0.05,
                max_step_secs: 0.008,
            };
            let pred = replay(&plant(), &input, &options);
            let worst = (0..JOINT_COUNT)
                .flat_map(|j| pred.q_rad[j].iter().zip(&q[j]).map(|(a, b)| (a - b).abs()))
                .fold(0.0, f64::max);
            // The velocity is fitted, not given: 1e-6 rad over 3 s leaves room for the fit only.
            assert!(worst < 1e-6, "horizon {horizon:?}: worst {worst:e} rad");
        }
    }

    /// `--state-fit 0` (the bench's floor, scripts/bench-hour.py): no fit, so each window starts
    /// at rest at its readings. A recording that starts at rest is then reproduced by its first
    /// window and not by the later ones, which start moving.
    #[test]
    fn with_no_state_fit_each_window_starts_at_rest_at_its_readings() {
        let (times, duty, q) = synthetic(1500, 0.002, Vector3::zeros());
        let input = sampled_at_the_ticks(&times, &duty, &q);
        let options = ReplayOptions {
            delay_secs: 0.0,
            horizon_secs: Some(0.5),
            state_fit_secs: 0.0,
            max_step_secs: 0.008,
        };
        let pred = replay(&plant(), &input, &options);
        assert_eq!(pred.window_starts, vec![0, 250, 500, 750, 1000, 1250]);
        let worst_in = |window: std::ops::Range<usize>| {
            (0..JOINT_COUNT)
                .flat_map(|j| window.clone().map(move |k| (j, k)))
                .map(|(j, k)| (pred.q_rad[j][k] - q[j][k]).abs())
                .fold(0.0, f64::max)
        };
        let first = worst_in(0..250);
        assert!(first < 1e-12, "window 0: {first:e} rad");
        for &s in &pred.window_starts[1..] {
            for (j, (predicted, read)) in pred.q_rad.iter().zip(&q).enumerate() {
                assert_eq!(predicted[s], read[s], "window at {s}, joint {j}");
            }
            // Started at rest where the leg moves: off by far more than a fit would leave.
            let off = worst_in(s..s + 250);
            assert!(off > 1e-3, "window at {s}: {off:e} rad");
        }
    }

    #[test]
    fn the_open_loop_run_part_by_part_is_the_whole_open_loop() {
        let (times, duty, q) = synthetic(3500, 0.002, Vector3::new(0.5, -1.0, 2.0));
        let input = sampled_at_the_ticks(&times, &duty, &q);
        for delay_secs in [0.0, 0.005] {
            let options = ReplayOptions {
                delay_secs,
                horizon_secs: None,
                state_fit_secs: 0.05,
                max_step_secs: 0.008,
            };
            let whole = replay(&plant(), &input, &options);
            let mut q_rad: [Vec<f64>; JOINT_COUNT] = Default::default();
            let mut push = |k: usize, q: Vector3<f64>| {
                assert_eq!(k, q_rad[0].len());
                for j in 0..JOINT_COUNT {
                    q_rad[j].push(q[j]);
                }
            };
            // The first part, then parts that start as late as they may, each ending one tick
            // past what it predicts.
            let mut run = OpenLoop::start(&plant(), &input.part(0..400), &options, &mut push);
            for end in [1000, 1001, 2777, 3500] {
                let base = run.first_tick_read();
                let part = input.part(base..(end + 1).min(input.len()));
                run.run_to(&plant(), (&part, base), &options, end, &mut push);
                assert_eq!(run.next_tick(), end);
            }
            assert_eq!(q_rad, whole.q_rad, "delay {delay_secs}");
        }
    }

    #[test]
    #[allow(clippy::needless_range_loop)] // k indexes three joints' duty columns at once
    fn joints_sampled_between_grid_points_are_aligned_by_interpolation() {
        // Joint 2 is read 0.7 ms after each hold starts: its "measured" angle is the plant's state
        // there (a partial RK4 step), and the replay must interpolate to it, not take the grid value.
        let (times, duty, q) = synthetic(600, 0.002, Vector3::zeros());
        let p = plant();
        let offset = 0.0007;
        let mut x = LegState::new(Vector3::new(0.2, -0.3, 0.4), Vector3::zeros()).to_vector();
        let mut q_late = Vec::new();
        for k in 0..times.len() {
            let d = Command::Duty(Vector3::from_fn(|j, _| f64::from(duty[j][k])));
            q_late.push(rk4_step(|_, x| p.derivative(x, &d), 0.0, &x, offset)[1]);
            x = rk4_step(|_, x| p.derivative(x, &d), 0.0, &x, 0.002);
        }
        let late: Vec<f64> = times.iter().map(|t| t + offset).collect();
        let input = ReplayInput {
            hold_times_secs: &times,
            duty: [&duty[0], &duty[1], &duty[2]],
            sample_times_secs: [&times, &late, &times],
            measured_q_rad: [&q[0], &q_late, &q[2]],
        };
        let options = ReplayOptions {
            delay_secs: 0.0,
            horizon_secs: None,
            state_fit_secs: 0.05,
            max_step_secs: 0.008,
        };
        let pred = replay(&p, &input, &options);
        let worst = pred.q_rad[1]
            .iter()
            .zip(&q_late)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-6, "interpolated joint: worst {worst:e} rad");
        // The grid value would have been off by the motion in 0.7 ms: the check has teeth.
        let grid_gap = q[1]
            .iter()
            .zip(&q_late)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(grid_gap > 100.0 * worst.max(1e-9), "grid gap {grid_gap:e}");
    }

    #[test]
    #[allow(clippy::needless_range_loop)] // k indexes three joints' duty columns at once
    fn a_delayed_plant_is_reproduced_with_its_delay_and_not_without() {
        // The "recording": tick k's duty reaches the motors 0.6 ms after t_k (tick k−1's acts
        // until then, zero before tick 0's), stepped as the recorder's sim leg steps it (one
        // RK4 step per tick with the two duties' torques blended by the time each acts).
        let (times, duty, _) = synthetic(1500, 0.002, Vector3::zeros());
        let p = plant();
        let delay = 0.0006;
        let mut x =
            LegState::new(Vector3::new(0.2, -0.3, 0.4), Vector3::new(0.5, -1.0, 2.0)).to_vector();
        let mut q: [Vec<f64>; JOINT_COUNT] = std::array::from_fn(|_| Vec::new());
        let mut before = Vector3::zeros();
        for k in 0..times.len() {
            for j in 0..JOINT_COUNT {
                q[j].push(x[j]);
            }
            let d = Vector3::from_fn(|j, _| f64::from(duty[j][k]));
            let w = delay / 0.002;
            x = rk4_step(
                |_, x| p.derivative_blended(x, &[(before, w), (d, 1.0 - w)]),
                0.0,
                &x,
                0.002,
            );
            before = d;
        }
        let input = sampled_at_the_ticks(&times, &duty, &q);
        let worst = |delay_secs: f64| {
            let options = ReplayOptions {
                delay_secs,
                horizon_secs: Some(0.5),
                state_fit_secs: 0.05,
                max_step_secs: 0.008,
            };
            let pred = replay(&p, &input, &options);
            (0..JOINT_COUNT)
                .flat_map(|j| pred.q_rad[j].iter().zip(&q[j]).map(|(a, b)| (a - b).abs()))
                .fold(0.0, f64::max)
        };
        let (with, without) = (worst(delay), worst(0.0));
        // Restarting mid-recording, tick s−1's duty must still act for the first 0.6 ms.
        assert!(with < 1e-6, "with the delay: worst {with:e} rad");
        assert!(
            without > 1e3 * with.max(1e-9),
            "without: worst {without:e} rad"
        );
    }

    #[test]
    fn the_carried_tangent_is_the_derivative_of_the_prediction() {
        // Joint 1 read 0.7 ms after each hold starts and joint 2 0.5 ms before it (interpolated
        // forward and back), a 0.6 ms delay (blended duties), and sub-steps of the 2 ms holds:
        // every path of `run_tangent_to` against central differences of whole predictions.
        let (times, duty, q) = synthetic(120, 0.002, Vector3::new(0.5, -1.0, 2.0));
        let late: Vec<f64> = times.iter().map(|t| t + 0.0007).collect();
        let early: Vec<f64> = times.iter().map(|t| t - 0.0005).collect();
        let input = ReplayInput {
            hold_times_secs: &times,
            duty: [&duty[0], &duty[1], &duty[2]],
            sample_times_secs: [&times, &late, &early],
            measured_q_rad: [&q[0], &q[1], &q[2]],
        };
        let p = plant();
        let (s, e) = (10, 60);
        let x0 =
            LegState::new(Vector3::new(0.2, -0.3, 0.4), Vector3::new(0.5, -1.0, 2.0)).to_vector();
        // The worst difference over ticks, joints and unknowns, in units of its column's largest
        // entry, at RK4 steps of `max_step_secs`.
        let worst_at = |max_step_secs: f64| {
            let options = ReplayOptions {
                delay_secs: 0.0006,
                horizon_secs: None,
                state_fit_secs: 0.05,
                max_step_secs,
            };
            let context = Context {
                plant: &p,
                input: &input,
                options: &options,
            };
            let predict = |x: State| {
                let mut out = Vec::new();
                Predictor::start(context, s, x).run_to(e, |_, q| out.push(q));
                out
            };
            let mut carried = Vec::new();
            let mut predictor = Predictor::start_with_tangent(context, s, x0, Tangent::identity());
            predictor.run_tangent_to(e, |_, _, rows| carried.push(*rows));
            // Not trivially right: the tangent has moved away from the identity.
            assert!(carried.last().unwrap()[(0, 3)] > 1e-2);
            let mut worst: f64 = 0.0;
            for c in 0..6 {
                let h = 1e-6;
                let (mut up, mut down) = (x0, x0);
                up[c] += h;
                down[c] -= h;
                let (qu, qd) = (predict(up), predict(down));
                for (i, rows) in carried.iter().enumerate() {
                    let scale = rows.column(c).amax().max(1e-3);
                    for j in 0..JOINT_COUNT {
                        let differenced = (qu[i][j] - qd[i][j]) / (2.0 * h);
                        worst = worst.max((rows[(j, c)] - differenced).abs() / scale);
                    }
                }
            }
            worst
        };
        // ∂f/∂x frozen at each step's midpoint: second order in the step (measured when
        // written: 6.3e-3 at 2 ms, 2.9e-4 at 1 ms, 7.5e-5 at 0.5 ms, 1.9e-5 at 0.25 ms).
        let (at_1ms, at_half_ms, at_quarter_ms) =
            (worst_at(1e-3), worst_at(5e-4), worst_at(2.5e-4));
        assert!(at_1ms < 1e-3, "1 ms: {at_1ms:e}");
        assert!(
            at_half_ms < at_1ms / 3.0,
            "{at_half_ms:e} against {at_1ms:e}"
        );
        assert!(
            at_quarter_ms < at_half_ms / 3.0,
            "{at_quarter_ms:e} against {at_half_ms:e}"
        );
    }

    #[test]
    fn hermite_is_exact_at_the_ends_and_cubic_between() {
        // q(t) = t³ on [0, 2] is reproduced exactly by a cubic Hermite.
        let a = State::from_column_slice(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let b = State::from_column_slice(&[8.0, 8.0, 8.0, 12.0, 12.0, 12.0]);
        approx::assert_relative_eq!(hermite(&a, &b, 2.0, 1.0)[0], 1.0, epsilon = 1e-12);
        approx::assert_relative_eq!(hermite(&a, &b, 2.0, 2.0)[1], 8.0, epsilon = 1e-12);
    }

    #[test]
    fn windows_start_at_each_horizon() {
        let times: Vec<f64> = (0..11).map(|k| k as f64 * 0.1).collect();
        assert_eq!(window_starts(&times, None), vec![0]);
        assert_eq!(window_starts(&times, Some(0.3)), vec![0, 3, 6, 9]);
    }
}
