//! `analyzer fit` on the sim leg, whose true parameters are in the file's `sim_truth` record:
//! recovered within 5 %, a better model on a second, different recording, honest about what a
//! recording does not excite, and clear errors on bad input.

use std::path::Path;
use std::process::Command;

use minibot_tests::{run, scratch};

use super::{analyze_json, max_over_joints, record, record_with};

/// The link masses as the user would weigh them, here the sim plant's own (`sim_truth`), read
/// with the independent PyPI `mcap` reader and written as a `--params` file. The fit takes the
/// masses as given: with the drive gain unknown, one torque scale is not observable from duty
/// and angle (docs/sysid.md), and the masses fix it.
fn weighed_masses(file: &Path, out: &Path) {
    let script = r#"
import sys
from mcap.reader import make_reader
with open(sys.argv[1], "rb") as f:
    truth = next(m.metadata for m in make_reader(f).iter_metadata() if m.name == "sim_truth")
print("[leg]")
for key in ("m1_kg", "m2_kg", "m3_kg"):
    print(f"{key} = {float(truth['leg.' + key])!r}")
"#;
    let output = Command::new("python3")
        .args(["-c", script, file.to_str().unwrap()])
        .output()
        .expect("python3 with the PyPI mcap package (scripts/setup.sh)");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    std::fs::write(out, &output.stdout).unwrap();
}

/// Runs `analyzer fit FILE --out OUT --json extra…` and returns the JSON and the exit code.
fn fit_json(file: &Path, out: &Path, extra: &[&str]) -> (serde_json::Value, Option<i32>) {
    let mut args = vec![
        "fit",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ];
    args.extend_from_slice(extra);
    let output = run("analyzer", &args);
    let value = serde_json::from_slice(&output.stdout).unwrap_or_else(|e| {
        panic!(
            "analyzer fit printed no JSON ({e}); status {}, stderr: {}",
            output.status,
            String::from_utf8_lossy(&output.stderr)
        )
    });
    (value, output.status.code())
}

fn parameters(fit: &serde_json::Value) -> &Vec<serde_json::Value> {
    fit["parameters"].as_array().unwrap()
}

fn find<'a>(fit: &'a serde_json::Value, key: &str) -> &'a serde_json::Value {
    parameters(fit)
        .iter()
        .find(|p| p["key"] == key)
        .unwrap_or_else(|| panic!("no parameter {key} in {fit}"))
}

#[test]
fn fit_recovers_the_plant_within_5_percent_and_predicts_another_recording_3x_better() {
    let dir = scratch("fit_recovers");
    let fit_file = dir.join("sysid.mcap");
    let score_file = dir.join("chirp.mcap");
    // Same plant (seed 1), different commands: the fit never sees the scored recording.
    record(
        &fit_file,
        20.0,
        &["--profile", "sysid", "--amplitude", "0.5", "--seed", "1"],
    );
    record(
        &score_file,
        20.0,
        &["--profile", "chirp", "--amplitude", "0.3", "--seed", "1"],
    );
    let masses = dir.join("masses.toml");
    weighed_masses(&fit_file, &masses);
    let params = dir.join("params.toml");
    let (fit, code) = fit_json(&fit_file, &params, &["--params", masses.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{fit}");

    let identified: Vec<&serde_json::Value> = parameters(&fit)
        .iter()
        .filter(|p| p["identifiable"] == true)
        .collect();
    for p in &identified {
        let error = p["error_pct"].as_f64().unwrap();
        assert!(
            error.abs() < 5.0,
            "{} is {error} % off the truth: {p}",
            p["key"]
        );
    }
    // Teeth: the fit identifies something, and at least the rotor inertia of every joint (the
    // sim draws it 15–30 % off nominal, so the nominal value would fail the 5 % check).
    assert!(
        identified.len() >= 4,
        "only {} identified: {fit}",
        identified.len()
    );
    for j in 0..3 {
        let key = format!("joint{j}.motor.rotor_inertia_kg_m2");
        assert_eq!(find(&fit, &key)["identifiable"], true, "{key}: {fit}");
    }
    // Whatever is listed as not identifiable is named in the JSON and in the file.
    let text = std::fs::read_to_string(&params).unwrap();
    for key in fit["not_identifiable"].as_array().unwrap() {
        assert!(text.contains(key.as_str().unwrap()), "{key} not in {text}");
    }

    // The second recording: the fitted model predicts it at least 3× better than the nominal.
    let (report, code, stderr) = analyze_json(
        &score_file,
        &["--params", params.to_str().unwrap(), "--no-rerun"],
    );
    assert_eq!(code, Some(0), "{stderr}");
    let fitted = max_over_joints(&report["k_step"], "rmse_rad");
    let nominal = max_over_joints(&report["nominal"]["k_step"], "rmse_rad");
    assert!(fitted.is_finite() && fitted > 0.0, "{report}");
    assert!(
        nominal >= 3.0 * fitted,
        "k-step RMSE nominal {nominal:e} rad vs fitted {fitted:e} rad: ratio {}",
        nominal / fitted
    );
    eprintln!(
        "fit: k-step RMSE on the second recording nominal {nominal:.3e} rad, fitted {fitted:.3e} rad, ratio {:.1}",
        nominal / fitted
    );
}

/// Issue 13's count: of the 15 drive parameters (R, bridge drop, Coulomb, viscous, rotor inertia
/// per joint), the ones the fit calls identifiable and that are within 5 % of the plant's.
fn drive_parameters_identified_within_5_percent(fit: &serde_json::Value) -> Vec<String> {
    const DRIVE: [&str; 5] = [
        "motor.resistance_ohm",
        "driver.drop_offset_v",
        "friction.coulomb_nm",
        "friction.viscous_nm_s_per_rad",
        "motor.rotor_inertia_kg_m2",
    ];
    let drive: Vec<&serde_json::Value> = parameters(fit)
        .iter()
        .filter(|p| {
            DRIVE
                .iter()
                .any(|d| p["key"].as_str().unwrap().ends_with(d))
        })
        .collect();
    assert_eq!(drive.len(), 15, "{fit}");
    drive
        .iter()
        .filter(|p| p["identifiable"] == true && p["error_pct"].as_f64().unwrap().abs() < 5.0)
        .map(|p| p["key"].as_str().unwrap().to_string())
        .collect()
}

/// 30 s of the `sysid` profile at its defaults (the duty limit) on a sim leg of seed 2 (seeds
/// 11–20 are kept out of the tests for `scripts/sysid-seeds.py`, issue 13's "unseen seeds").
#[test]
fn thirty_seconds_of_sysid_identify_12_of_the_15_drive_parameters_within_5_percent() {
    let dir = scratch("fit_sysid_30s");
    let file = dir.join("sysid.mcap");
    record(&file, 30.0, &["--profile", "sysid", "--seed", "2"]);
    let masses = dir.join("masses.toml");
    weighed_masses(&file, &masses);
    let (fit, code) = fit_json(
        &file,
        &dir.join("params.toml"),
        &["--params", masses.to_str().unwrap()],
    );
    assert_eq!(code, Some(0), "{fit}");
    let identified = drive_parameters_identified_within_5_percent(&fit);
    eprintln!(
        "sysid 30 s, seed 2: {} of 15: {identified:?}",
        identified.len()
    );
    assert!(identified.len() >= 12, "{} of 15: {fit}", identified.len());
}

/// Regression: without `--validate` the ladder's levels are fitted to the first 75 % and the
/// chosen one again to all of it. That refit once replaced the level's own fit in the report,
/// so the kept start's RMS (whole recording) stood beside the other start's (first part) and
/// could look the worse one (MuJoCo draw 12: 5.335e-4 kept against 5.328e-4 rad).
#[test]
fn a_ladder_reports_each_levels_starts_on_the_part_it_fitted_and_the_refit_apart() {
    let dir = scratch("fit_ladder_refit");
    let file = dir.join("sysid.mcap");
    record(
        &file,
        2.0,
        &[
            "--profile",
            "sysid",
            "--seed",
            "3",
            "--sim-friction",
            "stiction",
        ],
    );
    let (fit, code) = fit_json(&file, &dir.join("params.toml"), &["--friction", "auto"]);
    assert_eq!(code, Some(0), "{fit}");
    let levels = fit["ladder"]["levels"].as_array().unwrap();
    assert_eq!(levels.len(), 3, "{fit}");
    let mut compared = 0;
    for level in levels {
        if let Some(other) = level["other_start_fitted_rms_rad"].as_f64() {
            let kept = level["fitted_rms_rad"].as_f64().unwrap();
            assert!(
                kept <= other,
                "kept {kept:e} rad against {other:e}: {level}"
            );
            compared += 1;
        }
    }
    assert_eq!(compared, 2, "both starts for stribeck and stiction: {fit}");
    // The parameters written are the refit's, and the headline figure is its RMS.
    let refit = &fit["ladder"]["refit_whole_recording"];
    let refit_rms = refit["fitted_rms_rad"]
        .as_f64()
        .expect("a refit without --validate");
    assert!(refit_rms.is_finite() && refit_rms > 0.0, "{refit}");
    assert_eq!(fit["rms_fitted_rad"].as_f64(), Some(refit_rms), "{fit}");
}

#[test]
fn a_recording_with_no_command_identifies_nothing_and_invents_no_drive() {
    let dir = scratch("fit_zero");
    let file = dir.join("zero.mcap");
    record(&file, 2.0, &["--profile", "zero"]);
    let params = dir.join("params.toml");
    let (fit, code) = fit_json(&file, &params, &[]);
    assert_eq!(code, Some(0), "{fit}");
    assert_eq!(
        fit["not_identifiable"].as_array().unwrap().len(),
        parameters(&fit).len(),
        "{fit}"
    );
    // Every drive parameter of the chosen friction level at least (and its friction's extras
    // and the delay): nothing is identifiable.
    assert!(parameters(&fit).len() >= 15, "{fit}");
    for p in parameters(&fit) {
        assert_eq!(p["identifiable"], false, "{p}");
        // The drives were never commanded: nothing at all is known about them. (Gravity still
        // swings the hip-roll joint a little, so its friction and inertia are weakly excited and
        // listed as too uncertain instead.)
        let key = p["key"].as_str().unwrap();
        if key.ends_with("resistance_ohm") || key.ends_with("drop_offset_v") {
            assert_eq!(p["value"], p["start"], "a value was invented: {p}");
            assert!(p["status"].as_str().unwrap().contains("not excited"), "{p}");
        }
    }
    // The file it wrote is a valid `--params` file.
    let (report, code, stderr) =
        analyze_json(&file, &["--params", params.to_str().unwrap(), "--no-rerun"]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(max_over_joints(&report["k_step"], "rmse_rad").is_finite());
}

#[test]
fn a_single_joint_recording_reports_the_other_drives_as_not_identifiable() {
    let dir = scratch("fit_single_joint");
    let file = dir.join("hip_roll.mcap");
    record(
        &file,
        10.0,
        &["--profile", "sysid", "--amplitude", "0.5,0,0"],
    );
    let params = dir.join("params.toml");
    let (fit, code) = fit_json(&file, &params, &[]);
    assert_eq!(code, Some(0), "{fit}");
    // Joints 1 and 2 were never driven: nothing about their drives can be known.
    for j in 1..3 {
        for field in ["motor.resistance_ohm", "driver.drop_offset_v"] {
            let p = find(&fit, &format!("joint{j}.{field}"));
            assert_eq!(p["identifiable"], false, "{p}");
            assert_eq!(p["value"], p["start"], "a value was invented: {p}");
        }
    }
    // The driven joint's drive was estimated (with whatever error bar 10 s allow).
    assert!(
        find(&fit, "joint0.motor.resistance_ohm")["std"].is_number(),
        "{fit}"
    );
}

#[test]
fn fit_of_a_missing_or_damaged_file_is_a_clear_error() {
    let dir = scratch("fit_bad_input");
    let out = dir.join("params.toml");
    let missing = dir.join("nothing.mcap");
    let o = run(
        "analyzer",
        &[
            "fit",
            missing.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("nothing.mcap"), "{stderr}");

    let garbage = dir.join("garbage.mcap");
    std::fs::write(&garbage, b"definitely not a recording").unwrap();
    let o = run(
        "analyzer",
        &[
            "fit",
            garbage.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("garbage.mcap") && stderr.contains("not an MCAP file"),
        "{stderr}"
    );
    assert!(!out.exists(), "no parameter file from a failed fit");

    // A recording cut off by a crash: fitted on what was read, exit code 3, the loss named.
    let whole = dir.join("whole.mcap");
    // In real time, so chunks are flushed as on the robot and a cut leaves whole chunks.
    record_with(&whole, 2.0, &["--profile", "sysid", "--amplitude", "0.5"]);
    let bytes = std::fs::read(&whole).unwrap();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let o = run(
        "analyzer",
        &["fit", cut.to_str().unwrap(), "--out", out.to_str().unwrap()],
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains("cut.mcap") && stderr.contains("cut off"),
        "{stderr}"
    );
    assert!(out.exists(), "the good part is fitted and written");

    // No --out: a usage error.
    let o = run("analyzer", &["fit", garbage.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
}
