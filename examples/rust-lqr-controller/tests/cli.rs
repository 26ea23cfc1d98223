//! The example's refusals, each a clear line and exit code 1: a missing or unreadable design,
//! a bad priority, and a priority another controller on the domain already holds.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn example() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rust-lqr-controller"))
}

fn refused(args: &[&str]) -> String {
    let out = example().args(args).output().unwrap();
    assert_eq!(out.status.code(), Some(1), "{args:?}");
    let err = String::from_utf8_lossy(&out.stderr).trim().to_string();
    assert_eq!(err.lines().count(), 1, "{err}");
    err
}

#[test]
fn bad_options_are_refused_by_name() {
    assert!(refused(&[]).contains("--design FILE is required"));
    assert!(
        refused(&["--design", "/nonexistent/d.json"]).contains("cannot read /nonexistent/d.json")
    );
    assert!(
        refused(&["--design", "x", "--priority", "0"]).contains("--priority 0: expected 1-255")
    );
    assert!(refused(&["--bogus"]).contains("unknown option --bogus"));
    let dir = std::env::temp_dir().join(format!("own-lqr-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.json");
    std::fs::write(
        &bad,
        r#"{"K1": [[1, 2]], "Kg": [], "u_hover": 1, "vehicle": {"v_max": 14.8}}"#,
    )
    .unwrap();
    let err = refused(&["--design", &bad.display().to_string()]);
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(err.contains("K1 row 1 does not have 12 entries"), "{err}");
}

/// A design file with the right shapes (the values do not matter for the claim).
fn design(dir: &std::path::Path) -> String {
    let row = |n: usize| format!("[{}]", vec!["0.0"; n].join(", "));
    let m = |n: usize| format!("[{}]", vec![row(n); 4].join(", "));
    let text = format!(
        r#"{{"K1": {}, "Kg": {}, "u_hover": 52.5, "vehicle": {{"v_max": 14.8}}}}"#,
        m(12),
        m(4)
    );
    let p = dir.join("design.json");
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn a_priority_already_held_on_the_domain_is_refused() {
    let dir = std::env::temp_dir().join(format!("own-lqr-claim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = design(&dir);
    let domain = format!("own-lqr-claim-{}", std::process::id());
    let args = ["--design", &file, "--domain", &domain, "--priority", "7"];
    let out = dir.join("first.out");
    let mut first = example()
        .args(args)
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while !std::fs::read_to_string(&out)
        .unwrap_or_default()
        .contains("waiting for the plant")
    {
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "the first never started"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let err = refused(&args);
    let _ = first.kill();
    let _ = first.wait();
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(
        err.contains(&format!("priority 7 is taken on domain {domain}")),
        "{err}"
    );
}
