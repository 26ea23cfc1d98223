//! `bench watch` in a real terminal (a tmux pane on a private tmux server): started before the
//! co-simulation, it shows the tick of a paced lockstep run advancing, notices a restarted
//! plant, and leaves with exit status 0 on `q`. Every process (tmux server, the three
//! co-simulation processes) is stopped and reaped when the test ends, passed or failed. Needs
//! tmux, and the `plant`, `controller` and `fault-injector` binaries (`cargo build --workspace`).

use quad_cosim::{Binaries, CosimConfig, Role, Session, unique_domain};
use quad_engine::control::Algorithm;
use quad_engine::scenario::Scenario;
use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

/// A private tmux server (its own socket), killed on drop.
struct Tmux {
    socket: String,
}

impl Tmux {
    fn run(&self, args: &[&str]) -> std::process::Output {
        Command::new("tmux")
            .args(["-L", &self.socket])
            .args(args)
            .output()
            .expect("tmux runs")
    }
    fn screen(&self) -> String {
        String::from_utf8_lossy(&self.run(&["capture-pane", "-p", "-t", "watch"]).stdout).into()
    }
    /// Waits until the screen satisfies `pred`; the last screen either way.
    fn wait_for(&self, timeout: Duration, pred: impl Fn(&str) -> bool) -> (bool, String) {
        let t0 = Instant::now();
        loop {
            let s = self.screen();
            if pred(&s) || t0.elapsed() > timeout {
                return (pred(&s), s);
            }
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = self.run(&["kill-server"]);
    }
}

/// The tick the screen shows (`tick: N of M`).
fn shown_tick(screen: &str) -> Option<u64> {
    let rest = &screen[screen.find("tick: ")? + 6..];
    rest.split_whitespace().next()?.parse().ok()
}

/// A paced (real-time) lockstep hover of `seconds` on `domain`.
fn start_run(domain: &str, seconds: u32) -> Session {
    let bins = Binaries::next_to_current_exe().expect("build the workspace first");
    let hover = Scenario::hover(f64::from(seconds)).expect("a valid hover");
    let mut c = CosimConfig::new(bins, domain, Algorithm::Lqri, hover);
    c.plant.rate = 1.0;
    Session::start(c).expect("the co-simulation starts")
}

#[test]
fn watch_follows_a_running_loop_survives_a_plant_restart_and_quits_on_q() {
    // The terminal is the thing under test: without tmux the test fails (CI installs it).
    Command::new("tmux")
        .arg("-V")
        .output()
        .expect("tmux is required for the terminal test (apt-get install tmux)");
    let domain = unique_domain("watch-test");
    let status = std::env::temp_dir().join(format!("{domain}.status"));
    let _ = std::fs::remove_file(&status);
    let tmux = Tmux {
        socket: domain.clone(),
    };
    let cmd = format!(
        "{} --domain {domain}; echo $? > {}",
        env!("CARGO_BIN_EXE_bench-watch"),
        status.display()
    );
    let out = tmux.run(&[
        "new-session",
        "-d",
        "-s",
        "watch",
        "-x",
        "110",
        "-y",
        "40",
        &cmd,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (ok, s) = tmux.wait_for(Duration::from_secs(20), |s| {
        s.contains("waiting for a plant")
    });
    assert!(ok, "watch did not start waiting:\n{s}");

    let mut first = start_run(&domain, 120);
    let (ok, s) = tmux.wait_for(Duration::from_secs(30), |s| {
        shown_tick(s).is_some_and(|t| t > 0)
    });
    assert!(ok, "no tick shown:\n{s}");
    let t1 = shown_tick(&s).unwrap();
    assert!(
        s.contains("clock: lockstep") && s.contains("controller: lqri"),
        "{s}"
    );
    let (ok, s) = tmux.wait_for(Duration::from_secs(10), |s| {
        shown_tick(s).is_some_and(|t| t >= t1 + 300)
    });
    assert!(ok, "the tick did not advance from {t1}:\n{s}");

    // Stop the plant (the others follow), start a new run: the view goes on with a new plant.
    first.terminate(Role::Plant);
    let _ = first.finish(Duration::from_secs(20));
    let _second = start_run(&domain, 120);
    let (ok, s) = tmux.wait_for(Duration::from_secs(30), |s| {
        s.contains("(1 restart(s) seen)") && s.contains("status: live")
    });
    assert!(ok, "the restart was not followed:\n{s}");

    tmux.run(&["send-keys", "-t", "watch", "q"]);
    let t0 = Instant::now();
    while !status.exists() && t0.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(50));
    }
    let code = std::fs::read_to_string(&status)
        .unwrap_or_else(|_| panic!("watch did not exit after q:\n{}", tmux.screen()));
    let _ = std::fs::remove_file(PathBuf::from(&status));
    assert_eq!(code.trim(), "0", "watch exit status");
}
