//! What the k-step residual says the model is missing: per joint, the residual's correlation
//! with the signals each missing effect would leave in it, a one-line diagnosis, and the
//! residual's autocorrelation (how far from white it is).
//!
//! With r = q̂ − q (the k-step prediction minus the measurement) and ρ(a, b) Pearson's
//! correlation over the joint's samples,
//!
//! ```text
//! stiction             ρ(r, sign(Δq̂)·[Δq = 0, |Δq̂| ≥ ½ count])  held creep: the model moves
//!                      Δ over ±5 ticks of one prediction window    where the leg holds
//! Coulomb              ρ(r, sign(q̇)·[|q̇| < 0.2 rad/s])     low-speed sign
//! viscous              ρ(r, q̇)
//! gravity/mass/offset  ρ(r, q)
//! delay                ρ(r, d(t) − d(t − 4 ms))              the duty change a late drive misses
//! inertia              ρ(r, q̈)
//! whiteness            R(ℓ) = Σ r_k·r_{k+ℓ} / Σ r_k²,  ℓ = 1 … 50 ticks  (inside ±1.96/√N when white)
//! ```
//!
//! q̇ and q̈ are differences of the measurement over ±5 and ±10 ticks (10 and 20 ms at 500 Hz:
//! a count of 2 mrad differenced over one tick would be 1 rad/s of noise).
//!
//! Why the held creep: a joint stuck by static friction reads no new count, so its q̇ is 0 and
//! the low-speed sign leaves it out; a model without stiction creeps on there, and its residual
//! grows the way the model moves. On the MuJoCo leg (tests/plant) fitted with Coulomb and
//! viscous friction alone, its best joint's ρ was 0.45–0.46 (test_fit's draws) and 0.35–0.37
//! (draws 11–13) against 0.12–0.16 for the low-speed sign; with the fitted `stiction` model, or
//! on a plant without breakaway, it was within ±0.04 (docs/sysid.md).
//!
//! The diagnosis names the signal with the largest |ρ| when it reaches
//! [`DIAGNOSIS_CORRELATION`]; below that the residual follows none of them. A k-step residual integrates from each restart, so a missing
//! torque shows in it smoothed: the correlations say which direction the model errs in, not how
//! much.

use serde::Serialize;

use minibot_log::JOINT_COUNT;

/// A candidate is named when |ρ| reaches this.
pub const DIAGNOSIS_CORRELATION: f64 = 0.3;
/// How far the model must move where the leg reads no new count, for the held-creep feature,
/// counts: half a count, the quantisation's own reach.
pub const HELD_CREEP_COUNTS: f64 = 0.5;
/// "Low speed" for the sign feature, rad/s.
pub const LOW_SPEED_RAD_S: f64 = 0.2;
/// The duty shift of the delay feature, s.
pub const DUTY_SHIFT_SECS: f64 = 0.004;
/// Lags of the autocorrelation, ticks.
pub const MAX_LAG_TICKS: usize = 50;

const VELOCITY_HALF_WIDTH: usize = 5;
const ACCELERATION_HALF_WIDTH: usize = 10;

/// The residual's correlation with each candidate signal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Correlations {
    pub held_creep: f64,
    pub low_speed_sign: f64,
    pub velocity: f64,
    pub position: f64,
    pub shifted_duty: f64,
    pub acceleration: f64,
}

impl Correlations {
    fn named(&self) -> [(&'static str, f64); CANDIDATES] {
        [
            ("held_creep", self.held_creep),
            ("low_speed_sign", self.low_speed_sign),
            ("velocity", self.velocity),
            ("position", self.position),
            ("shifted_duty", self.shifted_duty),
            ("acceleration", self.acceleration),
        ]
    }
}

/// One joint's diagnosis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointDiagnosis {
    pub correlations: Correlations,
    /// The signal the residual follows most, when |ρ| ≥ [`DIAGNOSIS_CORRELATION`].
    pub strongest: Option<&'static str>,
    /// One line for people.
    pub diagnosis: String,
    /// R(ℓ) for ℓ = 1 … [`MAX_LAG_TICKS`].
    pub autocorrelation: Vec<f64>,
    /// The white-noise band ±1.96/√N.
    pub white_band: f64,
    /// Fraction of the lags outside the band (≈ 0.05 for a white residual).
    pub lags_outside_band: f64,
}

fn sentence(strongest: Option<&str>) -> &'static str {
    match strongest {
        Some("held_creep") => "the model moves where the leg holds: unmodelled stiction",
        Some("low_speed_sign") => "residual follows sign(q̇) at low speed: Coulomb friction off",
        Some("velocity") => "residual follows q̇: viscous friction or back-EMF off",
        Some("position") => "residual follows q: gravity, a mass or an offset off",
        Some("shifted_duty") => "residual follows the duty's last 4 ms: actuation delay off",
        Some("acceleration") => "residual follows q̈: inertia off",
        _ => "residual follows none of the candidate signals",
    }
}

/// The candidate signals of one joint, tick by tick, computed where they are summed rather than
/// stored: an hour at 1 kHz would hold six columns of 29 MB per joint (they were the analysis's
/// peak memory).
struct Signals<'a, D> {
    times_secs: &'a [f64],
    duty: &'a [D],
    measured: &'a [f64],
    /// The prediction at the ticks `summed` (its first value is tick `summed.start`'s).
    predicted: &'a [f64],
    /// The ticks where the prediction restarts (ascending): each one in `summed`, and the
    /// next after it when there is one.
    window_starts: &'a [usize],
    /// One encoder count, rad.
    count_rad: f64,
    /// The ticks whose samples are summed; the others are read for their neighbours.
    summed: std::ops::Range<usize>,
}

/// The candidate signals, in [`Correlations::named`]'s order.
const CANDIDATES: usize = 6;

/// The residual and the candidates at one tick, in [`Correlations::named`]'s order.
struct Sample {
    residual: f64,
    candidates: [f64; CANDIDATES],
}

impl<D: Copy + Into<f64>> Signals<'_, D> {
    fn len(&self) -> usize {
        self.measured.len()
    }

    /// The prediction at tick `k` (in `summed`).
    fn predicted(&self, k: usize) -> f64 {
        self.predicted[k - self.summed.start]
    }

    /// The held-creep candidate at tick k, whose k + 5 lies in the window starting at
    /// `window_start`: the sign of the model's move over k ± 5 where the leg read no new count
    /// and the model moved at least [`HELD_CREEP_COUNTS`], else 0 (also when k − 5 is in an
    /// earlier window, or k ± 5 off the ends).
    fn held_creep(&self, k: usize, window_start: Option<usize>) -> f64 {
        let w = VELOCITY_HALF_WIDTH;
        let q = self.measured;
        let inside = window_start.is_some_and(|s| s + w <= k) && k + w < self.len();
        if !inside || q[k + w] != q[k - w] {
            return 0.0;
        }
        // Both in one window, and so in `summed`.
        let moved = self.predicted(k + w) - self.predicted(k - w);
        if moved.abs() >= HELD_CREEP_COUNTS * self.count_rad {
            moved.signum()
        } else {
            0.0
        }
    }

    /// The samples of the ticks `summed`, in tick order (the duty shift's look-back moves on
    /// with them: the times ascend).
    fn samples(&self) -> impl Iterator<Item = Sample> + '_ {
        let t = self.times_secs;
        let mut back = 0;
        let mut window = 0;
        self.summed.clone().map(move |k| {
            let q = self.measured;
            // The window holding tick k + 5 (the starts ascend with k).
            let ahead = k + VELOCITY_HALF_WIDTH;
            while self
                .window_starts
                .get(window + 1)
                .is_some_and(|&s| s <= ahead)
            {
                window += 1;
            }
            let held_creep = self.held_creep(k, self.window_starts.get(window).copied());
            let v = derivative(t, q, k, VELOCITY_HALF_WIDTH, false);
            let low_speed_sign = if v.abs() < LOW_SPEED_RAD_S && v != 0.0 {
                v.signum()
            } else {
                0.0
            };
            // The first tick at or after t_k − 4 ms (a binary search per tick before).
            while t[back] < t[k] - DUTY_SHIFT_SECS {
                back += 1;
            }
            let shifted_duty = self.duty[k].into() - self.duty[back.min(k)].into();
            Sample {
                residual: self.predicted(k) - q[k],
                candidates: [
                    held_creep,
                    low_speed_sign,
                    v,
                    q[k],
                    shifted_duty,
                    derivative(t, q, k, ACCELERATION_HALF_WIDTH, true),
                ],
            }
        })
    }
}

/// Central difference of `q` at tick `k` over ±`w` ticks (one-sided at the ends), first or
/// second order.
fn derivative(t: &[f64], q: &[f64], k: usize, w: usize, second: bool) -> f64 {
    let n = q.len();
    let (a, b) = (k.saturating_sub(w), (k + w).min(n - 1));
    if b == a {
        return 0.0;
    }
    if second {
        let (ha, hb) = (t[k] - t[a], t[b] - t[k]);
        if ha <= 0.0 || hb <= 0.0 {
            return 0.0;
        }
        2.0 * ((q[b] - q[k]) / hb - (q[k] - q[a]) / ha) / (ha + hb)
    } else {
        (q[b] - q[a]) / (t[b] - t[a])
    }
}

/// R(ℓ) = Σ c_k·c_{k+ℓ} / Σ c_k², ℓ = 1 … L, c = r − r̄, from the shifted residuals
/// d = r − K as they come (see [`JointSums`]). The last L are kept twice over in `window`,
/// newest first, so at every tick they are one slice in the order of `sums` (a loop the
/// compiler vectorises); the first L are kept for the centring at the end:
///
/// ```text
/// Σ_{k<n−ℓ} c_k·c_{k+ℓ} = Σ d_k·d_{k+ℓ} − δ·(2·S − Σ_{k≥n−ℓ} d_k − Σ_{k<ℓ} d_k) + (n − ℓ)·δ²,
/// S = Σ d_k,  δ = S/n = r̄ − K
/// ```
struct Autocorrelation<const L: usize> {
    window: Vec<f64>,
    /// d_0 … d_{L−1}.
    head: [f64; L],
    /// Σ d_{m−ℓ}·d_m for ℓ = 1 … L, each in tick order.
    sums: [f64; L],
    ticks: usize,
}

impl<const L: usize> Autocorrelation<L> {
    fn new() -> Self {
        Self {
            window: vec![0.0; 2 * L],
            head: [0.0; L],
            sums: [0.0; L],
            ticks: 0,
        }
    }

    fn push(&mut self, d: f64) {
        // d_m goes to slot L − 1 − (m mod L) and its copy L further on, so
        // window[newest + i] is d_{m−1−i} for i < min(L, m), newest = (L − m mod L) mod L.
        let r = self.ticks % L;
        let newest = (L - r) % L;
        let lags = L.min(self.ticks);
        let earlier = &self.window[newest..newest + lags];
        for (sum, &before) in self.sums[..lags].iter_mut().zip(earlier) {
            *sum += before * d;
        }
        let slot = L - 1 - r;
        self.window[slot] = d;
        self.window[slot + L] = d;
        if let Some(first) = self.head.get_mut(self.ticks) {
            *first = d;
        }
        self.ticks += 1;
    }

    /// R(ℓ) for ℓ = 1 … min(L, N − 1), from S = Σ d (`sum`) and Σ c² (`c0`, the centred sum of
    /// squares); 0 for a residual that does not vary (`c0` not > 0).
    fn finish(&self, sum: f64, c0: f64) -> Vec<f64> {
        let n = self.ticks;
        let lags = L.min(n.saturating_sub(1));
        let delta = sum / n.max(1) as f64;
        let newest = (L - n % L) % L;
        let (mut last, mut first) = (0.0, 0.0);
        (0..lags)
            .map(|i| {
                let lag = i + 1;
                last += self.window[newest + i];
                first += self.head[i];
                let centred = self.sums[i] - delta * (2.0 * sum - last - first)
                    + (n - lag) as f64 * delta * delta;
                if c0 > 0.0 { centred / c0 } else { 0.0 }
            })
            .collect()
    }
}

/// Samples whose mean is the one-pass sums' shift K.
const SHIFT_TICKS: usize = 1000;

/// A centred sum Σ (a − ā)(b − b̄) from the shifted sums S_a, S_b and S_ab over n samples.
fn centred(s_ab: f64, s_a: f64, s_b: f64, n: f64) -> f64 {
    s_ab - s_a * s_b / n
}

/// A centred sum of squares Σ (a − ā)² from S_a and S_aa, taken as 0 when it is not above 1e-12
/// of the shifted one: the series does not vary (all it holds then is rounding).
fn centred_square(s_aa: f64, s_a: f64, n: f64) -> f64 {
    let c = centred(s_aa, s_a, s_a, n);
    if c > 1e-12 * s_aa { c } else { 0.0 }
}

/// One joint's correlations (Pearson's; 0 when either side does not vary) and autocorrelation,
/// in one pass over the samples as they come, part by part, summing about a shift K per series,
/// the mean of its first [`SHIFT_TICKS`] samples (the shifted-data algorithm; Chan, Golub and
/// LeVeque, 1983): with d = x − K, Σ (x − x̄)(y − ȳ) = Σ d_x·d_y − Σ d_x·Σ d_y / n, which loses
/// only what the distance of K from the mean costs. Within 1e-13 of the two-pass column code
/// (the test below; 8.8e-15 at most there); it computes each tick's candidates once instead of
/// twice, and holds none of them. The same samples in the same order give the same sums to the
/// bit, however the recording is cut into parts.
struct JointSums {
    /// K of the residual and of each candidate: from the first part's first samples.
    shift: Option<(f64, [f64; CANDIDATES])>,
    sr: f64,
    srr: f64,
    sx: [f64; CANDIDATES],
    sxx: [f64; CANDIDATES],
    srx: [f64; CANDIDATES],
    autocorrelation: Autocorrelation<MAX_LAG_TICKS>,
    samples: usize,
}

impl JointSums {
    fn new() -> Self {
        Self {
            shift: None,
            sr: 0.0,
            srr: 0.0,
            sx: [0.0; CANDIDATES],
            sxx: [0.0; CANDIDATES],
            srx: [0.0; CANDIDATES],
            autocorrelation: Autocorrelation::new(),
            samples: 0,
        }
    }

    #[allow(clippy::needless_range_loop)] // i indexes five arrays at once
    fn add<D: Copy + Into<f64>>(&mut self, signals: &Signals<'_, D>) {
        let (shift_r, shift_x) = *self.shift.get_or_insert_with(|| {
            let head = signals.summed.len().clamp(1, SHIFT_TICKS);
            let (mut shift_r, mut shift_x) = (0.0, [0.0; CANDIDATES]);
            for s in signals.samples().take(head) {
                shift_r += s.residual;
                for (acc, x) in shift_x.iter_mut().zip(s.candidates) {
                    *acc += x;
                }
            }
            (shift_r / head as f64, shift_x.map(|s| s / head as f64))
        });
        for s in signals.samples() {
            let d = s.residual - shift_r;
            self.sr += d;
            self.srr += d * d;
            for i in 0..CANDIDATES {
                let y = s.candidates[i] - shift_x[i];
                self.sx[i] += y;
                self.sxx[i] += y * y;
                self.srx[i] += d * y;
            }
            self.autocorrelation.push(d);
            self.samples += 1;
        }
    }

    fn finish(&self) -> (Correlations, Vec<f64>) {
        let n = self.samples;
        if n < 2 {
            let zero = Correlations {
                held_creep: 0.0,
                low_speed_sign: 0.0,
                velocity: 0.0,
                position: 0.0,
                shifted_duty: 0.0,
                acceleration: 0.0,
            };
            return (zero, Vec::new());
        }
        let count = n as f64;
        let (sr, sx) = (self.sr, self.sx);
        // Σ c², Pearson's and the autocorrelation's denominator alike.
        let crr = centred_square(self.srr, sr, count);
        let rho: [f64; CANDIDATES] = std::array::from_fn(|i| {
            let cxx = centred_square(self.sxx[i], sx[i], count);
            let crx = centred(self.srx[i], sr, sx[i], count);
            if crr > 0.0 && cxx > 0.0 && crx.is_finite() {
                crx / (crr * cxx).sqrt()
            } else {
                0.0
            }
        });
        let correlations = Correlations {
            held_creep: rho[0],
            low_speed_sign: rho[1],
            velocity: rho[2],
            position: rho[3],
            shifted_duty: rho[4],
            acceleration: rho[5],
        };
        (correlations, self.autocorrelation.finish(sr, crr))
    }
}

/// The diagnosis's sums, fed the recording part by part in tick order
/// ([`DiagnosisSums::add`]), the joints side by side; `diagnose` (the tests') is one part, the
/// whole recording.
pub struct DiagnosisSums {
    joints: [JointSums; JOINT_COUNT],
    count_rad: [f64; JOINT_COUNT],
}

/// One part of the recording for [`DiagnosisSums::add`]: the columns of the ticks around it
/// (times, duties and measured angles), the prediction over the ticks `summed` alone, and the
/// window starts in `summed` with the next one after it. Indices are into the columns. Every
/// sample reads its tick's neighbours up to [`REACH_TICKS`] away and the duty
/// [`DUTY_SHIFT_SECS`] before it: the columns hold those, or end where the recording does.
pub struct Part<'a, D> {
    pub times_secs: &'a [f64],
    pub duty: [&'a [D]; JOINT_COUNT],
    pub measured: [&'a [f64]; JOINT_COUNT],
    pub predicted: [&'a [f64]; JOINT_COUNT],
    pub window_starts: &'a [usize],
    pub summed: std::ops::Range<usize>,
}

/// How far from its tick a sample reads the measurement, ticks (q̈'s differences).
pub const REACH_TICKS: usize = ACCELERATION_HALF_WIDTH;

impl DiagnosisSums {
    /// Sums for joints of these encoder counts, rad.
    pub fn new(count_rad: [f64; JOINT_COUNT]) -> Self {
        Self {
            joints: std::array::from_fn(|_| JointSums::new()),
            count_rad,
        }
    }

    /// Sums the part's samples (after those of the parts before it).
    pub fn add<D: Copy + Into<f64> + Sync>(&mut self, part: &Part<'_, D>) {
        use rayon::prelude::*;
        self.joints
            .par_iter_mut()
            .enumerate()
            .for_each(|(j, sums)| {
                sums.add(&Signals {
                    times_secs: part.times_secs,
                    duty: part.duty[j],
                    measured: part.measured[j],
                    predicted: part.predicted[j],
                    window_starts: part.window_starts,
                    count_rad: self.count_rad[j],
                    summed: part.summed.clone(),
                })
            });
    }

    /// Each joint's diagnosis from the samples summed.
    pub fn finish(&self) -> [JointDiagnosis; JOINT_COUNT] {
        self.joints.each_ref().map(diagnose_joint)
    }
}

/// Each joint's diagnosis from the tick times, duties (f32 as logged, or f64), measured and
/// k-step predicted angles, the ticks where the prediction restarts and each joint's encoder
/// count (rad); the joints side by side.
#[cfg(test)]
pub fn diagnose<D: Copy + Into<f64> + Sync>(
    times_secs: &[f64],
    duty: [&[D]; JOINT_COUNT],
    measured: [&[f64]; JOINT_COUNT],
    predicted: [&[f64]; JOINT_COUNT],
    window_starts: &[usize],
    count_rad: [f64; JOINT_COUNT],
) -> [JointDiagnosis; JOINT_COUNT] {
    let n = measured.iter().chain(&predicted).map(|c| c.len()).min();
    let mut sums = DiagnosisSums::new(count_rad);
    sums.add(&Part {
        times_secs,
        duty,
        measured,
        predicted,
        window_starts,
        summed: 0..n.unwrap_or(0),
    });
    sums.finish()
}

fn diagnose_joint(sums: &JointSums) -> JointDiagnosis {
    let (correlations, autocorrelation) = sums.finish();
    let strongest = correlations
        .named()
        .into_iter()
        .filter(|(_, c)| c.abs() >= DIAGNOSIS_CORRELATION)
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .map(|(name, _)| name);
    let white_band = 1.96 / (sums.samples.max(1) as f64).sqrt();
    let outside = autocorrelation
        .iter()
        .filter(|c| c.abs() > white_band)
        .count();
    JointDiagnosis {
        correlations,
        strongest,
        diagnosis: sentence(strongest).to_string(),
        lags_outside_band: outside as f64 / autocorrelation.len().max(1) as f64,
        autocorrelation,
        white_band,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view(x: &[Vec<f64>; JOINT_COUNT]) -> [&[f64]; JOINT_COUNT] {
        [&x[0], &x[1], &x[2]]
    }

    /// The encoder count of the tests' joints, rad.
    const COUNT_RAD: f64 = 1e-3;

    /// The diagnosis of one prediction window over the whole series, every joint's count
    /// [`COUNT_RAD`].
    fn diagnose_unrestarted(
        t: &[f64],
        d: &[Vec<f64>; JOINT_COUNT],
        q: &[Vec<f64>; JOINT_COUNT],
        p: &[Vec<f64>; JOINT_COUNT],
    ) -> [JointDiagnosis; JOINT_COUNT] {
        diagnose(t, view(d), view(q), view(p), &[0], [COUNT_RAD; JOINT_COUNT])
    }

    /// `q` read as an encoder of [`COUNT_RAD`] reads it.
    fn quantised(q: &[f64]) -> Vec<f64> {
        q.iter()
            .map(|x| (x / COUNT_RAD).round() * COUNT_RAD)
            .collect()
    }

    /// A leg-like measurement: three sines of different periods.
    fn signals(n: usize) -> (Vec<f64>, [Vec<f64>; JOINT_COUNT], [Vec<f64>; JOINT_COUNT]) {
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.002).collect();
        let q = std::array::from_fn(|j| t.iter().map(|&t| (t * (1.0 + j as f64)).sin()).collect());
        let d = std::array::from_fn(|j| {
            t.iter()
                .map(|&t| 0.3 * (t * (2.0 + j as f64)).cos())
                .collect()
        });
        (t, q, d)
    }

    /// The two-pass column code this file had before the sums were streamed (kept as written
    /// then): the streamed sums must give its figures to the bit.
    mod columns {
        pub fn correlation(a: &[f64], b: &[f64]) -> f64 {
            let n = a.len().min(b.len());
            if n < 2 {
                return 0.0;
            }
            let (ma, mb) = (
                a[..n].iter().sum::<f64>() / n as f64,
                b[..n].iter().sum::<f64>() / n as f64,
            );
            let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
            for k in 0..n {
                let (x, y) = (a[k] - ma, b[k] - mb);
                sab += x * y;
                saa += x * x;
                sbb += y * y;
            }
            if saa > 0.0 && sbb > 0.0 && sab.is_finite() {
                sab / (saa * sbb).sqrt()
            } else {
                0.0
            }
        }

        pub fn autocorrelation(r: &[f64], max_lag: usize) -> Vec<f64> {
            let n = r.len();
            let mean = r.iter().sum::<f64>() / n.max(1) as f64;
            let c: Vec<f64> = r.iter().map(|x| x - mean).collect();
            let c0: f64 = c.iter().map(|x| x * x).sum();
            (1..=max_lag.min(n.saturating_sub(1)))
                .map(|lag| {
                    if c0 > 0.0 {
                        (0..n - lag).map(|k| c[k] * c[k + lag]).sum::<f64>() / c0
                    } else {
                        0.0
                    }
                })
                .collect()
        }
    }

    #[test]
    fn the_one_pass_sums_equal_the_column_code_to_1e_13() {
        for n in [0, 1, 2, 7, 49, 50, 51, 3000] {
            let (t, q, d) = signals(n);
            // The long one quantised, so the leg is held near its turning points (the held
            // creep), and restarted at ticks 0, 700 and 1500 (a restart inside ±5 ticks leaves a
            // tick out). (Quantised, a short one is a straight line, and its q̇ varies by
            // rounding alone, which one and two passes sum differently.)
            let q = if n >= 1000 {
                q.map(|q| quantised(&q))
            } else {
                q
            };
            let starts = [0, 700, 1500];
            let p: [Vec<f64>; JOINT_COUNT] = std::array::from_fn(|j| {
                q[j].iter()
                    .enumerate()
                    .map(|(k, x)| 1.002 * x + 1e-3 * ((k * 7 + j) as f64).sin())
                    .collect()
            });
            let dg = diagnose(&t, view(&d), view(&q), view(&p), &starts, [COUNT_RAD; 3]);
            for j in 0..JOINT_COUNT {
                // From the definition (the module doc): ticks k ± 5 in one window, no new
                // count between them, the model moved half a count or more.
                let w = VELOCITY_HALF_WIDTH;
                let creep: Vec<f64> = (0..n)
                    .map(|k| {
                        let inside = k >= w && k + w < n;
                        let one_window = inside && !starts.iter().any(|&s| k - w < s && s <= k + w);
                        let moved = if inside {
                            p[j][k + w] - p[j][k - w]
                        } else {
                            0.0
                        };
                        if one_window
                            && q[j][k + w] == q[j][k - w]
                            && moved.abs() >= 0.5 * COUNT_RAD
                        {
                            moved.signum()
                        } else {
                            0.0
                        }
                    })
                    .collect();
                let r: Vec<f64> = p[j].iter().zip(&q[j]).map(|(a, b)| a - b).collect();
                let v: Vec<f64> = (0..n)
                    .map(|k| derivative(&t, &q[j], k, VELOCITY_HALF_WIDTH, false))
                    .collect();
                let acc: Vec<f64> = (0..n)
                    .map(|k| derivative(&t, &q[j], k, ACCELERATION_HALF_WIDTH, true))
                    .collect();
                let sign: Vec<f64> = v
                    .iter()
                    .map(|&w| {
                        if w.abs() < LOW_SPEED_RAD_S && w != 0.0 {
                            w.signum()
                        } else {
                            0.0
                        }
                    })
                    .collect();
                let shifted: Vec<f64> = (0..n)
                    .map(|k| {
                        let back = t.partition_point(|&s| s < t[k] - DUTY_SHIFT_SECS);
                        d[j][k] - d[j][back.min(k)]
                    })
                    .collect();
                let c = &dg[j].correlations;
                let got = [
                    c.held_creep,
                    c.low_speed_sign,
                    c.velocity,
                    c.position,
                    c.shifted_duty,
                    c.acceleration,
                ];
                let want =
                    [&creep, &sign, &v, &q[j], &shifted, &acc].map(|x| columns::correlation(&r, x));
                if n == 3000 {
                    assert!(
                        creep.iter().any(|&c| c != 0.0),
                        "joint {j}: no tick of held creep"
                    );
                }
                for (g, w) in got.iter().zip(&want) {
                    assert!(
                        (g - w).abs() <= 1e-13,
                        "n {n} joint {j}: {got:?} against {want:?}"
                    );
                }
                let want = columns::autocorrelation(&r, MAX_LAG_TICKS);
                let got = &dg[j].autocorrelation;
                assert_eq!(got.len(), want.len(), "n {n} joint {j}");
                for (g, w) in got.iter().zip(&want) {
                    assert!(
                        (g - w).abs() <= 1e-13,
                        "n {n} joint {j}: {got:?} against {want:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn a_residual_proportional_to_the_angle_is_diagnosed_as_gravity_or_mass() {
        let (t, q, d) = signals(5000);
        let p: [Vec<f64>; JOINT_COUNT] =
            std::array::from_fn(|j| q[j].iter().map(|x| x * 1.01).collect());
        let dg = diagnose_unrestarted(&t, &d, &q, &p);
        for d in &dg {
            assert_eq!(d.strongest, Some("position"), "{d:?}");
            approx::assert_relative_eq!(d.correlations.position, 1.0, epsilon = 1e-9);
            assert!(d.diagnosis.contains("gravity"));
            // A smooth residual is far from white.
            assert!(d.lags_outside_band > 0.9);
        }
    }

    #[test]
    fn white_noise_is_diagnosed_as_nothing_and_is_white() {
        let (t, q, d) = signals(5000);
        // A deterministic noise: SplitMix-like hash of k mapped to [-1, 1].
        let noise = |k: u64| {
            let mut z = k.wrapping_add(0x9E37_79B9_7F4A_7C15);
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            (z ^ (z >> 31)) as f64 / u64::MAX as f64 * 2.0 - 1.0
        };
        let p: [Vec<f64>; JOINT_COUNT] = std::array::from_fn(|j| {
            q[j].iter()
                .enumerate()
                .map(|(k, x)| x + 1e-3 * noise((k + 7919 * j) as u64))
                .collect()
        });
        let dg = diagnose_unrestarted(&t, &d, &q, &p);
        for d in &dg {
            assert_eq!(d.strongest, None, "{:?}", d.correlations);
            assert!(d.lags_outside_band < 0.2, "{}", d.lags_outside_band);
        }
    }

    #[test]
    fn a_residual_following_the_recent_duty_change_names_the_delay() {
        let (t, q, d) = signals(5000);
        let p: [Vec<f64>; JOINT_COUNT] = std::array::from_fn(|j| {
            (0..q[j].len())
                .map(|k| {
                    let back = t.partition_point(|&s| s < t[k] - DUTY_SHIFT_SECS);
                    q[j][k] + 0.5 * (d[j][k] - d[j][back.min(k)])
                })
                .collect()
        });
        let dg = diagnose_unrestarted(&t, &d, &q, &p);
        for d in &dg {
            assert_eq!(d.strongest, Some("shifted_duty"), "{d:?}");
            assert!(d.diagnosis.contains("delay"));
        }
    }

    /// A leg that sticks for the first 0.2 s of every 0.5 s prediction window, then moves up
    /// and back down, and a model that creeps on at 0.1 rad/s where it sticks (up in one
    /// window, down in the next), restarted on the measurement each window: the held creep is
    /// named. The same model holding as the leg does is not diagnosed as stiction.
    #[test]
    fn a_model_that_creeps_where_the_leg_holds_is_diagnosed_as_stiction() {
        let n = 5000;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.002).collect();
        let starts: Vec<usize> = (0..n).step_by(250).collect();
        let step = |k: usize| match k % 250 {
            0..100 => 0.0,
            100..175 => 6e-4,
            _ => -6e-4,
        };
        let mut q = vec![0.0; n];
        for k in 1..n {
            q[k] = q[k - 1] + step(k);
        }
        let q = quantised(&q);
        let creeping: Vec<f64> = (0..n)
            .map(|k| {
                let up = (k / 250) % 2 == 0;
                let held_secs = (k % 250).min(100) as f64 * 0.002;
                q[k] + if up { 0.1 } else { -0.1 } * held_secs
            })
            .collect();
        let d: Vec<f64> = (0..n).map(|k| 0.3 * (step(k) / 6e-4)).collect();
        let diagnose_one = |p: &[f64]| {
            let [first, ..] = diagnose(
                &t,
                [&d, &d, &d],
                [&q, &q, &q],
                [p, p, p],
                &starts,
                [COUNT_RAD; JOINT_COUNT],
            );
            first
        };
        let creep = diagnose_one(&creeping);
        assert_eq!(
            creep.strongest,
            Some("held_creep"),
            "{:?}",
            creep.correlations
        );
        assert!(creep.diagnosis.contains("stiction"), "{}", creep.diagnosis);
        let holding = diagnose_one(&q);
        assert_eq!(
            holding.correlations.held_creep, 0.0,
            "{:?}",
            holding.correlations
        );
        assert_eq!(holding.strongest, None, "{:?}", holding.correlations);
    }
}
