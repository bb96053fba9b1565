use minibot_tests::{ok, run, scratch};

use super::{analyze_json, record_with};

#[test]
fn a_cut_off_file_is_analysed_up_to_the_damage_with_exit_code_3() {
    let dir = scratch("cut");
    let file = dir.join("run.mcap");
    record_with(&file, 2.0, &["--profile", "sine"]);
    let bytes = std::fs::read(&file).unwrap();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let (report, code, stderr) = analyze_json(&cut, &["--no-rerun"]);
    assert_eq!(code, Some(3), "{stderr}");
    assert!(
        stderr.contains("cut.mcap") && stderr.contains("recovered"),
        "{stderr}"
    );
    let ticks = report["ticks"].as_u64().unwrap();
    assert!(ticks > 100 && ticks < 1000, "recovered {ticks} ticks");
    assert_eq!(report["closed_cleanly"], false);

    // `info` says so, `recover` makes a complete file of what is left.
    let info = run("analyzer", &["info", cut.to_str().unwrap()]);
    assert_eq!(info.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&info.stdout).contains("without a footer"));
    let fixed = dir.join("fixed.mcap");
    let out = run(
        "analyzer",
        &[
            "recover",
            cut.to_str().unwrap(),
            "--out",
            fixed.to_str().unwrap(),
        ],
    );
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let info = ok(&run("analyzer", &["info", fixed.to_str().unwrap()]));
    assert!(info.contains("no run_end record"), "{info}");
    assert!(
        info.contains("config.toml"),
        "the attachment survives: {info}"
    );
    let (again, code, _) = analyze_json(&fixed, &["--no-rerun"]);
    assert_eq!(code, Some(0));
    assert_eq!(again["ticks"].as_u64().unwrap(), ticks);
}

#[test]
fn files_that_are_not_recordings_get_one_clear_error() {
    let dir = scratch("bad");
    let not_mcap = dir.join("notes.mcap");
    std::fs::write(&not_mcap, b"these are not the bytes you are looking for").unwrap();
    let out = run("analyzer", &[not_mcap.to_str().unwrap(), "--no-rerun"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("notes.mcap") && err.contains("not an MCAP file"),
        "{err}"
    );
    assert_eq!(err.matches("error:").count(), 1, "{err}");

    let empty = dir.join("empty.mcap");
    std::fs::write(&empty, b"").unwrap();
    let out = run("analyzer", &[empty.to_str().unwrap(), "--no-rerun"]);
    assert_eq!(out.status.code(), Some(1));

    let missing = dir.join("missing.mcap");
    let out = run("analyzer", &[missing.to_str().unwrap(), "--no-rerun"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.mcap"));
}
