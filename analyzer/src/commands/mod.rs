//! One file per subcommand.

pub mod analyze;
pub mod fit;
pub mod info;
pub mod join;
pub mod recover;
pub mod simulate;

/// Scans `bytes` record by record (as [`crate::recording::scan_records`]) with a visitor that may
/// fail for its own reasons (writing a copy): the first such error stops the scan and is returned
/// as it is, and damage to the input is reported in the returned scan as usual.
pub fn scan_with(
    path: &std::path::Path,
    bytes: &[u8],
    mut visit: impl FnMut(mcap::records::Record<'_>) -> anyhow::Result<()>,
) -> anyhow::Result<crate::recording::Scan> {
    let mut failure: Option<anyhow::Error> = None;
    let scan = crate::recording::scan_records(path, bytes, &mut |record| {
        visit(record).map_err(|e| {
            failure = Some(e);
            // Only stops the scan; the error returned is `failure`.
            crate::error::ReadError::NoTicks {
                path: path.to_owned(),
            }
        })
    });
    match failure {
        Some(e) => Err(e),
        None => Ok(scan?),
    }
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
