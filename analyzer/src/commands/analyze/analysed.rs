//! The recording read and analysed. Unless a per-tick file is asked for, in blocks as it is
//! read (`Recording::open_in_blocks`): each block is converted and pushed into the analysis,
//! which sums it segment by segment and keeps the viewer's rows within their budget, so the
//! memory held does not grow with the recording. With `--export` or `--mcap-out`, read whole,
//! every tick's columns kept.

use std::time::Instant;

use anyhow::{Context, Result};
use minibot_log::{META_ROBOT, ModelParams, ReadOptions, Recording, Ticks};

use super::{AnalyzeArgs, Progress, parameters, tf_rate_hz};
use crate::analysis::Analysis;
use crate::analysis::{
    AnalysisOptions, AnalysisRun, OpenLoopExtent, SEGMENT_TICKS, ViewerRowsOptions,
};
use crate::replay_data::TickConverter;
use crate::report;
use crate::viewer;

/// What `analyzer RUN.mcap` reports on.
pub struct Analysed {
    pub rec: Recording,
    pub a: Analysis,
    /// The file's nominal model, beside other parameters (`--params`, `--true-params`).
    pub nominal: Option<Analysis>,
    /// Where the parameters came from, in words.
    pub source: String,
    /// What was lost reading the file, in one sentence (also printed as a warning).
    pub loss: Option<String>,
}

/// Ticks read per block: a segment's worth.
const BLOCK_TICKS: usize = SEGMENT_TICKS;

/// The analyses under way and the converter that feeds them.
struct Runs {
    converter: TickConverter,
    a: AnalysisRun,
    nominal: Option<AnalysisRun>,
    source: String,
    /// Spent converting the ticks, s (for `-v`).
    convert_secs: f64,
}

impl Runs {
    /// From the recording's metadata (read before its ticks in the recorder's files).
    fn new(rec: &Recording, args: &AnalyzeArgs, options: AnalysisOptions) -> Result<Runs> {
        let (params, source) = parameters(rec, args)?;
        let converter = TickConverter::new(rec)?;
        // The 3D leg every n-th tick, as the recorder writes `/tf`: n from the rate of the
        // `/tf` read so far (a block's worth, ~65 s at 1 kHz), the same from any part of it.
        let loop_rate_hz = converter.empty().loop_rate_hz;
        let leg_rate_hz = tf_rate_hz(rec).unwrap_or(viewer::DEFAULT_LEG_RATE_HZ);
        let options = AnalysisOptions {
            viewer: (!args.no_rerun).then(|| ViewerRowsOptions {
                leg_ticks_per_frame: (loop_rate_hz / leg_rate_hz).round().max(1.0) as u64,
            }),
            ..options
        };
        // With other parameters than the nominal ones, the nominal model's errors go beside
        // them; its open loop is reported (spans), never drawn or written.
        let nominal = if args.params.is_some() || args.true_params {
            let values = rec.metadata.get(META_ROBOT).with_context(|| {
                format!(
                    "{} has no `{META_ROBOT}` metadata record",
                    rec.path.display()
                )
            })?;
            let params = ModelParams::from_metadata(values, META_ROBOT)
                .with_context(|| format!("in {}", rec.path.display()))?;
            let options = AnalysisOptions {
                open_loop: OpenLoopExtent::SpansOnly,
                ..options
            };
            Some(AnalysisRun::new(converter.empty(), &params, options))
        } else {
            None
        };
        Ok(Runs {
            a: AnalysisRun::new(converter.empty(), &params, options),
            converter,
            nominal,
            source,
            convert_secs: 0.0,
        })
    }

    fn push(&mut self, ticks: Ticks) {
        let start = Instant::now();
        let (data, log_time_nanos) = self.converter.convert(ticks);
        self.convert_secs += start.elapsed().as_secs_f64();
        if let Some(nominal) = &mut self.nominal {
            nominal.push(data.clone(), log_time_nanos.clone());
        }
        self.a.push(data, log_time_nanos);
    }

    fn finish(self, rec: Recording, loss: Option<String>) -> Analysed {
        log::info!("detail_secs convert={:.3}", self.convert_secs);
        Analysed {
            a: self.a.finish(),
            nominal: self.nominal.map(AnalysisRun::finish),
            source: self.source,
            rec,
            loss,
        }
    }
}

/// Reads `input` and analyses it with `options`: in blocks unless every tick's columns are kept.
pub fn read_and_analyse(
    input: &std::path::Path,
    args: &AnalyzeArgs,
    options: AnalysisOptions,
    progress: &Progress,
) -> Result<Analysed> {
    if options.keep_columns {
        progress.stage("read", &format!("reading {}", input.display()));
        let mut rec = Recording::open_with(input, ReadOptions::analysis())?;
        rec.require_joints()?;
        let loss = warn_of_loss(&rec);
        let mut runs = Runs::new(&rec, args, options)?;
        progress.stage(
            "simulate_align_metrics",
            &format!("simulating {} ticks", rec.tick_count),
        );
        // The tick columns become the analysis's columns without a copy: an hour at 1 kHz is
        // ~270 MB of raw columns.
        runs.push(std::mem::take(&mut rec.ticks));
        return Ok(runs.finish(rec, loss));
    }
    progress.stage(
        "read_simulate_align_metrics",
        &format!("reading and simulating {}", input.display()),
    );
    // The analysis takes the blocks on its own thread (and the rayon pool), while this one
    // decodes the next: they run side by side, a block or two apart.
    let (rec, started, waiting) = std::thread::scope(|scope| {
        let (to_analysis, blocks) = std::sync::mpsc::sync_channel::<Block>(1);
        let analysis = scope.spawn(move || {
            let mut runs: Option<Result<Runs>> = None;
            let mut waited_secs = 0.0;
            loop {
                let start = Instant::now();
                let Ok(block) = blocks.recv() else { break };
                waited_secs += start.elapsed().as_secs_f64();
                match (block, &mut runs) {
                    (Block::Start(r), _) => runs = Some(r),
                    (Block::Ticks(ticks), Some(Ok(r))) => r.push(ticks),
                    // Its error is the one to report, once the file is read.
                    (Block::Ticks(_), _) => {}
                }
            }
            log::info!("detail_secs analysis_waits_for_blocks={waited_secs:.3}");
            runs
        });
        // Started at the first block of a file that the analysis can use so far; blocks that
        // come before its metadata wait (the recorder writes it first; other writers may not).
        let mut started = false;
        let mut waiting: Vec<Ticks> = Vec::new();
        let mut send_secs = 0.0;
        let mut send = |block: Block| {
            let start = Instant::now();
            // A send fails only once the analysis thread has panicked: `join` says so.
            let _ = to_analysis.send(block);
            send_secs += start.elapsed().as_secs_f64();
        };
        let mut on_block = |so_far: &Recording, ticks: Ticks| {
            if !started && so_far.require_joints().is_ok() {
                started = true;
                let runs = Runs::new(so_far, args, options);
                let early = std::mem::take(&mut waiting).into_iter().map(Block::Ticks);
                std::iter::once(Block::Start(runs))
                    .chain(early)
                    .for_each(&mut send);
            }
            if started {
                send(Block::Ticks(ticks));
            } else {
                waiting.push(ticks);
            }
        };
        let read_start = Instant::now();
        let rec =
            Recording::open_in_blocks(input, ReadOptions::analysis(), BLOCK_TICKS, &mut on_block);
        drop(to_analysis);
        // Where the two threads' time went, for `-v`: the reading thread's (decoding, and
        // waiting for the analysis to take a block) and the analysis's wait for blocks.
        log::info!("detail_secs read={:.3}", read_start.elapsed().as_secs_f64());
        log::info!("detail_secs read_waits_for_analysis={send_secs:.3}");
        let runs = analysis
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        (rec, runs, waiting)
    });
    let rec = rec?;
    rec.require_joints()?;
    let loss = warn_of_loss(&rec);
    let runs = match started {
        Some(runs) => runs?,
        // The metadata came after the last block was handed over: the blocks all waited.
        None => {
            let mut runs = Runs::new(&rec, args, options)?;
            for ticks in waiting {
                runs.push(ticks);
            }
            runs
        }
    };
    Ok(runs.finish(rec, loss))
}

/// What the reading thread hands the analysis thread. (Two or three a minute of recording at
/// 1 kHz: their size is nothing.)
#[allow(clippy::large_enum_variant)]
enum Block {
    /// The analyses, set up from the metadata read so far (or why they cannot be).
    Start(Result<Runs>),
    Ticks(Ticks),
}

/// What was lost reading the file, printed as a warning.
fn warn_of_loss(rec: &Recording) -> Option<String> {
    let loss = report::describe_loss(rec);
    if let Some(why) = &loss {
        eprintln!("warning: {why}");
    }
    loss
}
