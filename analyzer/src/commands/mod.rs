//! One file per subcommand.

pub mod analyze;
pub mod fit;
pub mod info;
pub mod join;
pub mod recover;
pub mod simulate;

/// The outcome of a rewrite (`recover`, `join`) that kept all it could read: complete, or data
/// loss with one warning line per thing lost.
pub fn outcome_of_losses(lost: impl IntoIterator<Item = String>) -> crate::Outcome {
    let mut outcome = crate::Outcome::Complete;
    for why in lost {
        eprintln!("warning: {why}");
        outcome = crate::Outcome::DataLoss;
    }
    outcome
}

/// A spinner on stderr when it is a terminal, `None` in pipes and CI: what `analyze` and `fit`
/// show while they work.
pub fn spinner_on_a_terminal() -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal;
    std::io::stderr().is_terminal().then(|| {
        let bar = indicatif::ProgressBar::new_spinner();
        bar.enable_steady_tick(std::time::Duration::from_millis(120));
        bar
    })
}

/// `--horizon` and `--state-fit`, as `analyze` and `fit` both take them: a positive horizon and a
/// state fit that is shorter than it.
pub fn check_prediction_window(horizon_secs: f64, state_fit_secs: f64) -> anyhow::Result<()> {
    if !(horizon_secs > 0.0 && horizon_secs.is_finite()) {
        anyhow::bail!("--horizon must be a positive number of seconds, got {horizon_secs}");
    }
    if !(state_fit_secs >= 0.0 && state_fit_secs < horizon_secs) {
        anyhow::bail!(
            "--state-fit must be ≥ 0 and shorter than --horizon ({horizon_secs} s), got {state_fit_secs}"
        );
    }
    Ok(())
}
