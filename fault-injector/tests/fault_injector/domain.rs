//! The fault-injector binary on a domain with no plant: one-shot commands give up after their
//! timeout with one line naming the domain, and a domain takes one schedule sender at a time
//! (a second is refused at start; after the first is killed with SIGKILL, a new one is taken).
//!
//! Every process a test starts is killed and reaped by a guard, also when the test fails; each
//! test uses its own domain.

use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// A domain no other test (or engineer) uses.
fn domain(label: &str) -> String {
    static N: AtomicUsize = AtomicUsize::new(0);
    format!(
        "fi-{label}-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    )
}

/// A started fault-injector, its stdout and stderr in files; killed and reaped on drop.
struct Injector {
    child: Child,
    out: PathBuf,
    err: PathBuf,
}

impl Injector {
    fn start(domain: &str, args: &[&str]) -> Self {
        let dir = std::env::temp_dir().join("fi-domain-tests");
        std::fs::create_dir_all(&dir).unwrap();
        static N: AtomicUsize = AtomicUsize::new(0);
        let stem = format!(
            "{}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        );
        let out = dir.join(format!("{stem}.out"));
        let err = dir.join(format!("{stem}.err"));
        let child = Command::new(env!("CARGO_BIN_EXE_fault-injector"))
            .args(["--domain", domain])
            .args(args)
            .stdin(Stdio::null())
            .stdout(std::fs::File::create(&out).unwrap())
            .stderr(std::fs::File::create(&err).unwrap())
            .spawn()
            .unwrap();
        Self { child, out, err }
    }

    fn stdout(&self) -> String {
        std::fs::read_to_string(&self.out).unwrap_or_default()
    }

    fn stderr(&self) -> String {
        std::fs::read_to_string(&self.err).unwrap_or_default()
    }

    /// The exit status, if it exits within `limit`.
    fn exit_within(&mut self, limit: Duration) -> Option<ExitStatus> {
        let t0 = Instant::now();
        while t0.elapsed() < limit {
            if let Some(s) = self.child.try_wait().unwrap() {
                return Some(s);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        None
    }

    /// Whether stdout contains `needle` within `limit` (and the process still runs).
    fn says_within(&mut self, needle: &str, limit: Duration) -> bool {
        let t0 = Instant::now();
        while t0.elapsed() < limit {
            if self.stdout().contains(needle) {
                return matches!(self.child.try_wait(), Ok(None));
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        false
    }

    fn kill_9(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for Injector {
    fn drop(&mut self) {
        self.kill_9();
        let _ = std::fs::remove_file(&self.out);
        let _ = std::fs::remove_file(&self.err);
    }
}

#[test]
fn one_shot_commands_give_up_without_a_plant() {
    let d = domain("noplant");
    let started = Instant::now();
    let commands: [&[&str]; 3] = [
        &["set", "--rotor", "1", "--delta", "0.5", "--timeout", "2"],
        &["reference", "--x", "1", "--timeout", "2"],
        // `status` waits 2 s by default.
        &["status"],
    ];
    // Started 100 ms apart, so that they also give up 100 ms apart: processes that open and
    // leave the same services at the same instants race inside iceoryx2, and one of them may
    // warn "The static storage was already removed" (a service's static config removed
    // twice), a line this test would count.
    let mut runs = commands.map(|args| {
        std::thread::sleep(Duration::from_millis(100));
        Injector::start(&d, args)
    });
    for run in runs.iter_mut() {
        let status = run.exit_within(Duration::from_secs(20));
        let err = run.stderr();
        assert!(status.is_some(), "still waiting after 20 s: {err}");
        assert!(!status.unwrap().success(), "succeeded without a plant");
        assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
        assert!(
            err.contains(&format!("no plant on domain {d} after 2 s")),
            "{err}"
        );
    }
    assert!(started.elapsed() >= Duration::from_secs(2));
    let mut zero = Injector::start(&d, &["status", "--timeout", "0"]);
    assert!(!zero.exit_within(Duration::from_secs(10)).unwrap().success());
    assert!(zero.stderr().contains("--timeout"), "{}", zero.stderr());
}

#[test]
fn a_second_schedule_sender_is_refused_until_the_first_is_killed() {
    let d = domain("senders");
    let waiting = "waiting for a plant";
    let mut first = Injector::start(&d, &["hover", "--duration", "60"]);
    assert!(
        first.says_within(waiting, Duration::from_secs(20)),
        "{}{}",
        first.stdout(),
        first.stderr()
    );
    let mut second = Injector::start(&d, &["hover-fault", "--duration", "60"]);
    let status = second.exit_within(Duration::from_secs(20));
    let err = second.stderr();
    assert!(
        status.is_some_and(|s| !s.success()),
        "not refused: {status:?} {err}"
    );
    assert!(
        err.contains(&format!("already sending a schedule on domain {d}")),
        "{err}"
    );
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(
        !second.stdout().contains("schedule ("),
        "{}",
        second.stdout()
    );
    // A one-shot command is no schedule sender: it is not refused (it waits for a plant).
    let mut status = Injector::start(&d, &["status", "--timeout", "1"]);
    status.exit_within(Duration::from_secs(20));
    assert!(
        status.stderr().contains("no plant on domain"),
        "{}",
        status.stderr()
    );
    // The first one dies without releasing its marker; the next sender cleans it up.
    first.kill_9();
    let mut third = Injector::start(&d, &["hover", "--duration", "60"]);
    assert!(
        third.says_within(waiting, Duration::from_secs(20)),
        "not accepted after the first was killed: {}{}",
        third.stdout(),
        third.stderr()
    );
}
