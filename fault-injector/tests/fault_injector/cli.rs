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

/// [`injector`], killed (and reaped) after `limit` if it has not exited: a command that should
/// be refused at once, but waits for a plant instead, fails the test rather than hanging it.
fn injector_within(args: &[&str], limit: std::time::Duration) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_fault-injector"))
        .args(args)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() && t0.elapsed() < limit {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let _ = child.kill();
    child.wait_with_output().unwrap()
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

#[test]
fn events_at_or_after_the_end_of_the_run_are_refused() {
    let domain = format!("fi-cli-late-{}", std::process::id());
    let run = |args: &[&str]| injector_within(args, std::time::Duration::from_secs(10));
    let at = |at: &str| {
        run(&[
            "--domain",
            &domain,
            "hover-fault",
            "--at",
            at,
            "--duration",
            "20",
        ])
    };
    assert_refused(
        &at("30"),
        &["fault at tick 30000", "at or after the end of the run"],
    );
    assert_refused(&at("20"), &["fault at tick 20000", "duration 20 s"]);
    assert_refused(
        &run(&[
            "--domain",
            &domain,
            "intermittent",
            "--from",
            "1",
            "--to",
            "5",
            "--duration",
            "4",
        ]),
        &["fault at tick 5000", "at or after the end"],
    );
    let dir = std::env::temp_dir().join(format!("fi-cli-late-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("late.toml");
    std::fs::write(
        &file,
        "duration = 20.0\n\n[[reference]]\nat = 1.0\nx = 1.0\n\n[[fault]]\nrotor = 1\ndelta = 0.4\ntick = 20000\n",
    )
    .unwrap();
    let out = run(&["--domain", &domain, "scenario", file.to_str().unwrap()]);
    assert_refused(
        &out,
        &["late.toml: line 10, field `tick`", "fault at tick 20000"],
    );
    std::fs::remove_dir_all(&dir).ok();
}
