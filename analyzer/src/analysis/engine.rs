//! The analysis as the recording comes: ticks are pushed in blocks, the prediction windows are
//! gone through segment by segment as soon as a segment's ticks are there (`segments.rs`), and
//! what a segment contributes is summed: the k-step errors and diagnosis, the open loop's spans.
//! Without [`AnalysisOptions::keep_columns`] a segment's ticks and prediction are dropped once
//! summed, so the memory held does not grow with the recording.
//!
//! Per segment, side by side: the open loop goes on (one run from tick 0, paused between
//! segments: [`OpenLoop`]), and the segment's windows are predicted (rayon spreads them over
//! the cores), then their errors and diagnosis summed. The sums run in tick order, so the
//! figures do not depend on the cores, nor on how the ticks were pushed.
//!
//! **Architecture Invariant:** the figures are those of one pass over the whole recording: a
//! segment's view holds every tick its windows and samples read (`segments.rs`), and each sum
//! takes the ticks in order (`the_analysis_pushed_in_blocks_is_the_analysis_of_the_whole`).

use dynamics::{Plant, SpatialLeg, Vector3};
use minibot_log::JOINT_COUNT;

use super::segments::{self, MARGIN_TICKS};
use super::viewer_rows::{DrawnOpenLoop, PlotRow, ViewerRows};
use super::{AnalysisOptions, OPEN_LOOP_DRAWN_PAST_SPANS_SECS, OpenLoopExtent};
use crate::diagnosis::{self, DiagnosisSums, JointDiagnosis};
use crate::metrics::{Metrics, MetricsSums, OPEN_LOOP_THRESHOLD_RAD, OpenLoopSpan, SpanSums};
use crate::replay::{self, OPEN_LOOP_BLOCK_TICKS, OpenLoop, ReplayInput, ReplayOptions};
use crate::replay_data::ReplayData;

/// What the engine has found, and the columns it kept.
pub struct Found {
    /// Every tick's columns with `keep_columns`; else only the last ticks held, which are not
    /// the recording's columns (`AnalysisRun::finish` drops them).
    pub data: ReplayData,
    pub log_time_nanos: Vec<i64>,
    pub ticks: usize,
    /// The last tick's hold time, s from the first's.
    pub duration_secs: f64,
    pub window_starts: Vec<usize>,
    pub k_step_q_rad: Option<[Vec<f64>; JOINT_COUNT]>,
    pub open_loop_q_rad: Option<[Vec<f64>; JOINT_COUNT]>,
    pub k_step: Metrics,
    pub diagnosis: [JointDiagnosis; JOINT_COUNT],
    pub open_loop_span: [OpenLoopSpan; JOINT_COUNT],
    /// What the viewer draws, with [`AnalysisOptions::viewer`].
    pub viewer_rows: Option<ViewerRows>,
}

/// The analysis under way.
pub struct Engine {
    plant: Plant<SpatialLeg>,
    options: AnalysisOptions,
    /// For the k-step windows; the open loop's are the same without the horizon.
    replay: ReplayOptions,
    segment_ticks: usize,
    /// The ticks from `base` on (all of them with `keep_columns`).
    buffer: ReplayData,
    /// The buffer's ticks' log times, ns.
    log_time_nanos: Vec<i64>,
    base: usize,
    /// The ticks pushed so far.
    ticks: usize,
    /// Every window start; those from `next_window` on are not predicted yet.
    window_starts: Vec<usize>,
    next_window: usize,
    k_step_q_rad: Option<[Vec<f64>; JOINT_COUNT]>,
    metrics: MetricsSums,
    diagnosis: DiagnosisSums,
    open_loop: OpenLoopRun,
    viewer_rows: Option<ViewerRows>,
    times: Timing,
}

/// The open loop under way.
struct OpenLoopRun {
    /// `None` before the first segment, and once it has gone as far as the outputs need.
    run: Option<OpenLoop>,
    started: bool,
    spans: [SpanSums; JOINT_COUNT],
    /// The time of the block end at which every joint had passed the threshold, s.
    passed_at_secs: Option<f64>,
    q_rad: Option<[Vec<f64>; JOINT_COUNT]>,
    /// The viewer's rows of it (with the viewer).
    drawn: Option<DrawnOpenLoop>,
    /// Ticks predicted.
    ticks: usize,
}

/// Seconds spent, for `-v`: the open loop and the k-step run side by side.
#[derive(Default)]
struct Timing {
    open_loop: f64,
    k_step: f64,
    sums: f64,
}

impl Engine {
    /// An engine for a recording whose replay data (loop rate, counts, joint names) is that of
    /// `empty`, to be simulated with `plant` and `replay` (its horizon is the k-step's).
    pub fn new(
        plant: Plant<SpatialLeg>,
        empty: ReplayData,
        replay: ReplayOptions,
        options: AnalysisOptions,
        segment_ticks: usize,
    ) -> Engine {
        let count_rad = empty.count_rad;
        Engine {
            plant,
            options,
            replay,
            segment_ticks,
            buffer: empty,
            log_time_nanos: Vec::new(),
            base: 0,
            ticks: 0,
            window_starts: Vec::new(),
            next_window: 0,
            k_step_q_rad: options
                .keep_columns
                .then(|| std::array::from_fn(|_| Vec::new())),
            metrics: MetricsSums::default(),
            diagnosis: DiagnosisSums::new(count_rad),
            open_loop: OpenLoopRun {
                run: None,
                started: false,
                spans: std::array::from_fn(|_| SpanSums::new(OPEN_LOOP_THRESHOLD_RAD)),
                passed_at_secs: None,
                // Every tick's only where the columns are kept: the viewer's are thinned.
                q_rad: (options.keep_columns && options.open_loop != OpenLoopExtent::SpansOnly)
                    .then(|| std::array::from_fn(|_| Vec::new())),
                drawn: (options.viewer.is_some() && options.open_loop != OpenLoopExtent::SpansOnly)
                    .then(DrawnOpenLoop::new),
                ticks: 0,
            },
            viewer_rows: options.viewer.map(ViewerRows::new),
            times: Timing::default(),
        }
    }

    /// The next ticks (their replay data and log times); the segments they complete are
    /// analysed.
    pub fn push(&mut self, block: ReplayData, log_time_nanos: Vec<i64>) {
        let from = self.ticks;
        self.ticks += block.len();
        if self.buffer.len() == 0 {
            // The first block (or the whole recording) becomes the buffer without a copy.
            self.buffer.hold_times_secs = block.hold_times_secs;
            self.buffer.sample_times_secs = block.sample_times_secs;
            self.buffer.duty = block.duty;
            self.buffer.measured_q_rad = block.measured_q_rad;
        } else {
            let b = &mut self.buffer;
            b.hold_times_secs.extend(block.hold_times_secs);
            for j in 0..JOINT_COUNT {
                b.sample_times_secs[j].extend(&block.sample_times_secs[j]);
                b.duty[j].extend(&block.duty[j]);
                b.measured_q_rad[j].extend(&block.measured_q_rad[j]);
            }
        }
        if self.log_time_nanos.is_empty() {
            self.log_time_nanos = log_time_nanos;
        } else {
            self.log_time_nanos.extend(log_time_nanos);
        }
        self.find_window_starts(from);
        self.analyse_segments(false);
    }

    /// The window starts among the ticks from `from` on: 0, then the first tick at or after
    /// each multiple of the horizon (as [`replay::window_starts`] finds them in a whole
    /// recording, whose first time is 0).
    fn find_window_starts(&mut self, from: usize) {
        let t = &self.buffer.hold_times_secs;
        let h = self.replay.horizon_secs.expect("the k-step has a horizon");
        let slot = |t: f64| (t / h).floor();
        for k in from..self.ticks {
            let i = k - self.base;
            if k == 0 || slot(t[i]) > slot(t[i - 1]) {
                self.window_starts.push(k);
            }
        }
    }

    /// Analyses each segment whose ticks are all there (`at_end`: all the rest).
    fn analyse_segments(&mut self, at_end: bool) {
        while let Some(&a) = self.window_starts.get(self.next_window) {
            let pending = &self.window_starts[self.next_window..];
            let next = pending.iter().position(|&s| s - a >= self.segment_ticks);
            let (windows, b) = match next {
                Some(w) => (w, pending[w]),
                None if at_end => (pending.len(), self.ticks),
                None => return,
            };
            if b + MARGIN_TICKS > self.ticks && !at_end {
                return;
            }
            self.analyse_segment(windows, b);
            self.next_window += windows;
            self.drop_analysed();
        }
    }

    /// The segment of the next `windows` windows, which ends at tick `b`.
    fn analyse_segment(&mut self, windows: usize, b: usize) {
        let first = self.next_window;
        let a = self.window_starts[first];
        let base = self.base;
        let buffer = &self.buffer;
        let times = &buffer.hold_times_secs;
        let lo = base + segments::view_start(times, a - base, self.replay.delay_secs);
        assert!(
            lo == 0 || segments::reaches(times, lo - base, a - base, self.replay.delay_secs),
            "internal error: ticks {base}.. do not reach back from the segment at tick {a}"
        );
        // The open loop may read a tick further back (the duty that acted up to t_a; a view
        // that starts earlier changes nothing else).
        let lo = match &self.open_loop.run {
            Some(run) => lo.min(run.first_tick_read()),
            None => lo,
        };
        let hi = (b + MARGIN_TICKS).min(self.ticks);
        let input = buffer.input();
        let part = input.part(lo - base..hi - base);
        let log_times = &self.log_time_nanos[lo - base..hi - base];
        // The windows' starts in the view, and the next one after them for the diagnosis.
        let starts: Vec<usize> = self.window_starts[first..first + windows]
            .iter()
            .chain(self.window_starts.get(first + windows))
            .map(|s| s - lo)
            .collect();
        let summed = a - lo..b - lo;
        let measured: [&[f64]; JOINT_COUNT] =
            std::array::from_fn(|j| &part.measured_q_rad[j][summed.clone()]);
        let (plant, replay) = (&self.plant, &self.replay);
        let (metrics, diagnosis_sums) = (&mut self.metrics, &mut self.diagnosis);
        let open_loop = &mut self.open_loop;
        let extent = self.options.open_loop;
        let ((), (predicted, k_step_secs, sums_secs)) = rayon::join(
            || {
                let start = std::time::Instant::now();
                open_loop.run_on(plant, replay, extent, (&part, log_times, lo), b);
                self.times.open_loop += start.elapsed().as_secs_f64();
            },
            || {
                let start = std::time::Instant::now();
                let predicted =
                    replay::replay_windows(plant, &part, replay, &starts[..windows], summed.end);
                let k_step_secs = start.elapsed().as_secs_f64();
                let predicted_view: [&[f64]; JOINT_COUNT] =
                    std::array::from_fn(|j| predicted[j].as_slice());
                rayon::join(
                    || metrics.add(&plant.model, measured, predicted_view),
                    || {
                        diagnosis_sums.add(&diagnosis::Part {
                            times_secs: part.hold_times_secs,
                            duty: part.duty,
                            measured: part.measured_q_rad,
                            predicted: predicted_view,
                            window_starts: &starts,
                            summed: summed.clone(),
                        })
                    },
                );
                let sums_secs = start.elapsed().as_secs_f64() - k_step_secs;
                (predicted, k_step_secs, sums_secs)
            },
        );
        self.times.k_step += k_step_secs;
        self.times.sums += sums_secs;
        if let Some(rows) = &mut self.viewer_rows {
            for k in summed.clone() {
                rows.push_tick(k + lo, log_times[k], || PlotRow {
                    measured_q_rad: std::array::from_fn(|j| part.measured_q_rad[j][k]),
                    predicted_q_rad: std::array::from_fn(|j| predicted[j][k - summed.start]),
                    duty: std::array::from_fn(|j| part.duty[j][k]),
                });
            }
        }
        if let Some(columns) = &mut self.k_step_q_rad {
            for (column, p) in columns.iter_mut().zip(predicted) {
                column.extend(p);
            }
        }
    }

    /// Drops the ticks no later segment, nor the open loop, reads (none with `keep_columns`).
    fn drop_analysed(&mut self) {
        if self.options.keep_columns {
            return;
        }
        let Some(&a) = self.window_starts.get(self.next_window) else {
            return;
        };
        let times = &self.buffer.hold_times_secs;
        let delay = self.replay.delay_secs;
        let lo = segments::view_start(times, a - self.base, delay);
        if lo == 0 && !segments::reaches(times, 0, a - self.base, delay) {
            // Not enough ticks before the next segment yet (or the recording's first ones).
            return;
        }
        let mut keep_from = self.base + lo;
        if let Some(run) = &self.open_loop.run {
            keep_from = keep_from.min(run.first_tick_read());
        }
        let n = keep_from - self.base;
        self.log_time_nanos.drain(..n);
        let b = &mut self.buffer;
        b.hold_times_secs.drain(..n);
        for j in 0..JOINT_COUNT {
            b.sample_times_secs[j].drain(..n);
            b.duty[j].drain(..n);
            b.measured_q_rad[j].drain(..n);
        }
        self.base = keep_from;
    }

    /// The ticks held now.
    #[cfg(test)]
    pub fn held_ticks(&self) -> usize {
        self.buffer.len()
    }

    /// Analyses the rest, and hands over what was found.
    pub fn finish(mut self) -> Found {
        self.analyse_segments(true);
        log::info!(
            "detail_secs open_loop={:.3} ({} of {} ticks)",
            self.times.open_loop,
            self.open_loop.ticks,
            self.ticks
        );
        log::info!("detail_secs k_step={:.3}", self.times.k_step);
        log::info!("detail_secs metrics={:.3}", self.times.sums);
        let duration_secs = self.buffer.hold_times_secs.last().copied().unwrap_or(0.0);
        Found {
            ticks: self.ticks,
            duration_secs,
            window_starts: self.window_starts,
            k_step_q_rad: self.k_step_q_rad,
            open_loop_q_rad: self.open_loop.q_rad,
            k_step: self.metrics.finish(),
            diagnosis: self.diagnosis.finish(),
            open_loop_span: self.open_loop.spans.each_ref().map(SpanSums::finish),
            data: self.buffer,
            log_time_nanos: self.log_time_nanos,
            viewer_rows: self.viewer_rows.map(|mut rows| {
                if let Some(drawn) = self.open_loop.drawn {
                    rows.open_loop = drawn;
                }
                rows
            }),
        }
    }
}

impl OpenLoopRun {
    /// Predicts on to tick `b` on `part` (the recording's ticks from `lo`), the errors into the
    /// spans, unless it has gone as far as `extent` asks: [`OpenLoopExtent::SpansOnly`] and
    /// [`OpenLoopExtent::Drawn`] stop at the first block end (every
    /// [`OPEN_LOOP_BLOCK_TICKS`]) where every joint's span is known, `Drawn` once that is
    /// [`OPEN_LOOP_DRAWN_PAST_SPANS_SECS`] past.
    fn run_on(
        &mut self,
        plant: &Plant<SpatialLeg>,
        replay: &ReplayOptions,
        extent: OpenLoopExtent,
        (part, log_times, lo): (&ReplayInput<'_>, &[i64], usize),
        b: usize,
    ) {
        let t = part.hold_times_secs;
        let Self {
            run,
            started,
            spans,
            passed_at_secs,
            q_rad,
            drawn,
            ticks,
        } = self;
        // Tick k's prediction: its errors into the spans, its angles into the columns and the
        // viewer's rows.
        let record = |spans: &mut [SpanSums; JOINT_COUNT],
                      q_rad: &mut Option<[Vec<f64>; JOINT_COUNT]>,
                      drawn: &mut Option<DrawnOpenLoop>,
                      ticks: &mut usize,
                      k: usize,
                      q: Vector3<f64>| {
            *ticks += 1;
            for j in 0..JOINT_COUNT {
                spans[j].push(t[k - lo], q[j] - part.measured_q_rad[j][k - lo]);
                if let Some(columns) = q_rad.as_mut() {
                    columns[j].push(q[j]);
                }
            }
            if let Some(drawn) = drawn.as_mut() {
                drawn.push(k, t[k - lo], log_times[k - lo], q.into());
            }
        };
        if !*started {
            *started = true;
            *run = Some(OpenLoop::start(plant, part, replay, |k, q| {
                record(spans, q_rad, drawn, ticks, k, q)
            }));
        }
        let past_secs = match extent {
            OpenLoopExtent::Whole => f64::INFINITY,
            OpenLoopExtent::Drawn => OPEN_LOOP_DRAWN_PAST_SPANS_SECS,
            OpenLoopExtent::SpansOnly => 0.0,
        };
        while let Some(going) = run {
            let k = going.next_tick();
            if k >= b {
                return;
            }
            let e = ((k / OPEN_LOOP_BLOCK_TICKS + 1) * OPEN_LOOP_BLOCK_TICKS).min(b);
            going.run_to(plant, (part, lo), replay, e, |k, q| {
                record(spans, q_rad, drawn, ticks, k, q)
            });
            if e.is_multiple_of(OPEN_LOOP_BLOCK_TICKS) && extent != OpenLoopExtent::Whole {
                let last_secs = t[e - 1 - lo];
                if passed_at_secs.is_none() && spans.iter().all(SpanSums::exceeded) {
                    *passed_at_secs = Some(last_secs);
                }
                if passed_at_secs.is_some_and(|at| last_secs - at >= past_secs) {
                    *run = None;
                }
            }
        }
    }
}
