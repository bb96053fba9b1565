//! `analyzer run.mcap`: simulate the logged commands, compare with the measured leg, report,
//! and show it all in Rerun.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use minibot_log::{
    KEY_REALTIME_MINUS_MONOTONIC_NANOS, META_RECORDER, META_ROBOT, META_SIM_TRUTH, Recording,
    TOPIC_TF,
};

mod analysed;

use analysed::Analysed;

use crate::Outcome;
use crate::aligned_table;
use crate::analysis::{AnalysisOptions, OpenLoopExtent};
use crate::mcap_out;
use crate::report;
use crate::viewer;
use minibot_log::ModelParams;

#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    /// The recording to analyse (from `recorder --out`).
    pub input: Option<PathBuf>,

    /// Parameters to simulate with, laid over the file's nominal ones (TOML; keys as in the
    /// file's `robot` metadata, e.g. `[leg] m2_kg = 0.37`).
    #[arg(long, value_name = "FILE.toml")]
    pub params: Option<PathBuf>,

    /// Simulate with the sim plant's true parameters from the file (`sim_truth`) instead of the
    /// nominal ones: the model is then the plant, and only noise, jitter and quantisation remain.
    #[arg(long, conflicts_with = "params")]
    pub true_params: bool,

    /// Restart the prediction from the measured state this often, for the k-step-ahead error, s.
    #[arg(long, value_name = "SECS", default_value_t = 0.5)]
    pub horizon: f64,

    /// Measurements used to fit the velocity at each restart, s (0: no fit, each restart starts
    /// at rest at the readings).
    #[arg(long, value_name = "SECS", default_value_t = 0.05)]
    pub state_fit: f64,

    /// Print the summary as JSON instead of a table.
    #[arg(long)]
    pub json: bool,

    /// Write the aligned table (one row per tick) to a .parquet or .csv file.
    #[arg(long, value_name = "FILE")]
    pub export: Option<PathBuf>,

    /// Write a copy of the recording with the predicted and error channels beside the measured
    /// ones (`/analysis/joints`, the predicted leg on `/analysis/tf`), for Foxglove.
    #[arg(long, value_name = "FILE.mcap")]
    pub mcap_out: Option<PathBuf>,

    /// Do not log to Rerun at all (report only).
    #[arg(long)]
    pub no_rerun: bool,

    #[command(flatten)]
    pub rerun: rerun::clap::RerunArgs,
}

/// Whether the user chose a Rerun sink on the command line (else: spawn if a viewer can start,
/// save next to the input if not).
#[derive(Debug, Clone, Copy)]
pub struct SinkChoice {
    pub explicit: bool,
}

pub fn run(args: &AnalyzeArgs, sink: SinkChoice, out: &mut impl Write) -> Result<Outcome> {
    let Some(input) = &args.input else {
        bail!("no recording given: `analyzer RUN.mcap` (or `analyzer --help`)");
    };
    super::check_prediction_window(args.horizon, args.state_fit)?;
    let progress = Progress::new();
    let options = AnalysisOptions {
        horizon_secs: args.horizon,
        state_fit_secs: args.state_fit,
        // The two per-tick files write every tick of the open loop; the viewer draws it until
        // it has spun off; the report needs only its spans.
        open_loop: if args.export.is_some() || args.mcap_out.is_some() {
            OpenLoopExtent::Whole
        } else if !args.no_rerun {
            OpenLoopExtent::Drawn
        } else {
            OpenLoopExtent::SpansOnly
        },
        // The two per-tick files write every tick; the viewer draws rows thinned to a budget
        // and the report needs only the figures: without the files the recording is read in
        // blocks, the memory flat.
        keep_columns: args.export.is_some() || args.mcap_out.is_some(),
        // The viewer's rows (without `--no-rerun`) are set up from the file's `/tf` once its
        // metadata is read (`analysed.rs`).
        viewer: None,
    };
    let Analysed {
        rec,
        a,
        nominal,
        source,
        loss,
    } = analysed::read_and_analyse(input, args, options, &progress)?;

    progress.stage("report", "writing the report");
    if args.json {
        report::print_json(out, &rec, &a, &source, loss.as_deref(), nominal.as_ref())?;
    } else {
        report::print_table(out, &rec, &a, &source)?;
        if let Some(n) = &nominal {
            report::print_side_by_side(out, n, &a)?;
        }
        report::print_diagnosis(out, &a)?;
    }
    if let Some(path) = &args.export {
        progress.stage("export", &format!("writing {}", path.display()));
        let mut df = aligned_table::aligned(&a)?;
        aligned_table::export(&mut df, path)?;
        eprintln!(
            "wrote the aligned table ({} rows × {} columns) to {}",
            df.height(),
            df.width(),
            path.display()
        );
    }
    if let Some(path) = &args.mcap_out {
        progress.stage("mcap_out", &format!("writing {}", path.display()));
        let written = mcap_out::write(input, path, &a, &source)?;
        eprintln!(
            "wrote {} ({} messages copied, {} predictions, {} predicted legs)",
            path.display(),
            written.copied_messages,
            written.prediction_messages,
            written.predicted_transforms
        );
    }
    if !args.no_rerun {
        progress.stage("rerun", "logging to Rerun");
        let options = viewer::ViewerOptions {
            wall_offset_nanos: rec
                .meta(META_RECORDER, KEY_REALTIME_MINUS_MONOTONIC_NANOS)
                .and_then(|v| v.parse::<i64>().ok()),
        };
        let rec_stream = if sink.explicit || viewer_can_start() {
            let (stream, _guard) = args.rerun.init("minibot_analyzer")?;
            stream
        } else {
            let rrd = input.with_extension("rrd");
            let stream = rerun::RecordingStreamBuilder::new("minibot_analyzer")
                .save(&rrd)
                .with_context(|| format!("cannot write {}", rrd.display()))?;
            eprintln!(
                "no Rerun viewer can start here (no display, or no `rerun` on PATH): saved {} — open it with `rerun {}`",
                rrd.display(),
                rrd.display()
            );
            stream
        };
        viewer::blueprint::send(&rec_stream, &a, nominal.as_ref())?;
        viewer::log_analysis(&rec_stream, &a, nominal.as_ref(), &options)?;
        rec_stream
            .flush_blocking()
            .context("flushing the Rerun stream")?;
    }
    progress.done();
    Ok(if loss.is_some() {
        Outcome::DataLoss
    } else {
        Outcome::Complete
    })
}

fn parameters(rec: &Recording, args: &AnalyzeArgs) -> Result<(ModelParams, String)> {
    let record = if args.true_params {
        META_SIM_TRUTH
    } else {
        META_ROBOT
    };
    let values = rec.metadata.get(record).with_context(|| {
        format!(
            "{} has no `{record}` metadata record{}",
            rec.path.display(),
            if args.true_params {
                " (only sim recordings carry the plant's true parameters)"
            } else {
                ""
            }
        )
    })?;
    let params = match &args.params {
        Some(path) => (
            crate::model_params::with_overrides_from(values, path)?,
            format!("{} over the file's `{record}`", path.display()),
        ),
        None => (
            ModelParams::from_metadata(values, record)
                .with_context(|| format!("in {}", rec.path.display()))?,
            format!("the file's `{record}` record"),
        ),
    };
    Ok(params)
}

/// The rate of the file's `/tf` (the recorder's `viz_rate_hz`) as far as it is read, Hz: what
/// the 3D leg is drawn at.
fn tf_rate_hz(rec: &Recording) -> Option<f64> {
    let tf = rec.channels.iter().find(|c| c.topic == TOPIC_TF)?;
    let (first, last) = tf.log_time_range_nanos?;
    (tf.message_count >= 2 && last > first)
        .then(|| (tf.message_count - 1) as f64 / ((last - first) as f64 * 1e-9))
}

/// A viewer can start when `rerun` is on PATH and there is a display to show it on.
fn viewer_can_start() -> bool {
    let on_path = std::env::var_os("PATH").is_some_and(|paths| {
        std::env::split_paths(&paths).any(|dir| is_executable(&dir.join("rerun")))
    });
    let display = cfg!(not(target_os = "linux"))
        || std::env::var_os("DISPLAY").is_some_and(|d| !d.is_empty())
        || std::env::var_os("WAYLAND_DISPLAY").is_some_and(|d| !d.is_empty());
    on_path && display
}

fn is_executable(path: &Path) -> bool {
    path.is_file()
}

/// A one-line progress display on a terminal (silent in pipes and CI), and the time each stage
/// took, logged at `-v` as `stage_secs name=…` lines the benchmark script reads.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    current: std::cell::RefCell<Option<(&'static str, std::time::Instant)>>,
}

impl Progress {
    fn new() -> Self {
        Self {
            bar: super::spinner_on_a_terminal(),
            current: std::cell::RefCell::new(None),
        }
    }
    fn stage(&self, name: &'static str, what: &str) {
        self.finish_stage();
        log::info!("{what}");
        *self.current.borrow_mut() = Some((name, std::time::Instant::now()));
        if let Some(bar) = &self.bar {
            bar.set_message(what.to_owned());
        }
    }
    fn finish_stage(&self) {
        if let Some((name, start)) = self.current.borrow_mut().take() {
            log::info!("stage_secs {name}={:.3}", start.elapsed().as_secs_f64());
        }
    }
    fn done(&self) {
        self.finish_stage();
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
