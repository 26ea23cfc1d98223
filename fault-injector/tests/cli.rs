//! The fault-injector command line refuses bad input before it touches any service: one line,
//! naming what was wrong (for scenario files, the line and the field), non-zero exit, no panic.
//!
//! (This integration test also makes `cargo test --workspace` build the `fault-injector` binary
//! that the end-to-end tests in `tests/` start.)

use std::process::{Command, Output};

fn injector(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fault-injector"))
        .args(args)
        .output()
        .unwrap()
}

fn assert_refused(out: &Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "expected failure: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    for n in needles {
        assert!(err.contains(n), "stderr does not name '{n}': {err}");
    }
}

#[test]
fn bad_presets_are_refused() {
    let domain = format!("fi-cli-{}", std::process::id());
    assert_refused(
        &injector(&["--domain", &domain, "hover-fault", "--delta", "1.5"]),
        &["delta"],
    );
    assert_refused(
        &injector(&["--domain", &domain, "hover-fault", "--rotor", "9"]),
        &["rotor"],
    );
    assert_refused(
        &injector(&["--domain", &domain, "set", "--rotor", "1", "--delta", "NaN"]),
        &["delta"],
    );
    assert_refused(
        &injector(&["--domain", "bad domain!", "hover"]),
        &["domain"],
    );
}

#[test]
fn a_malformed_scenario_file_names_the_line_and_field() {
    let dir = std::env::temp_dir().join(format!("fi-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad.toml");
    std::fs::write(
        &file,
        "duration = 5.0\n\n[[fault]]\nat = 1.0\nrotor = 1\ndelta = 1.5\n",
    )
    .unwrap();
    let domain = format!("fi-cli-file-{}", std::process::id());
    let out = injector(&["--domain", &domain, "scenario", file.to_str().unwrap()]);
    assert_refused(&out, &["line", "delta"]);
    let missing = dir.join("missing.toml");
    assert_refused(
        &injector(&["--domain", &domain, "scenario", missing.to_str().unwrap()]),
        &["missing.toml"],
    );
    std::fs::remove_dir_all(&dir).ok();
}
