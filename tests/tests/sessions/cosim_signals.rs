//! `bench cosim` on signals: SIGTERM or SIGINT sent to it alone stops its three processes,
//! removes its temporary files and exits non-zero saying it was interrupted; after SIGKILL its
//! processes die too (`PR_SET_PDEATHSIG`), and the next run removes the files it left.
//!
//! Each test runs the real `bench` (found next to the other binaries: run `cargo build` first)
//! on a lockstep run paced at real time, with its own `TMPDIR` (so its own file directory) and
//! its own domain; the guard kills and reaps `bench` and kills its children, also when the test
//! fails.

use quad_cosim::{Binaries, process_alive};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// A private temporary directory and domain for one test.
fn unique(label: &str) -> (PathBuf, String) {
    static N: AtomicUsize = AtomicUsize::new(0);
    let id = format!(
        "sig-{label}-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    );
    let dir = std::env::temp_dir().join(&id);
    std::fs::create_dir_all(&dir).unwrap();
    (dir, id)
}

/// The processes whose parent is `pid` (from `/proc/*/stat`).
fn children_of(pid: u32) -> Vec<u32> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Some(p) = entry
            .file_name()
            .to_str()
            .and_then(|n| n.parse::<u32>().ok())
        else {
            continue;
        };
        let stat = std::fs::read_to_string(entry.path().join("stat")).unwrap_or_default();
        let ppid = stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().nth(1))
            .and_then(|s| s.parse::<u32>().ok());
        if ppid == Some(pid) {
            out.push(p);
        }
    }
    out
}

/// A running `bench cosim`, with the pids of its three processes; on drop kills them all.
struct Bench {
    child: Child,
    pids: Vec<u32>,
    tmp: PathBuf,
}

impl Bench {
    fn start(tmp: &Path, domain: &str, duration: &str) -> Self {
        let bins = Binaries::next_to_current_exe().expect("binaries built by cargo build");
        let child = Command::new(bins.dir.join("bench"))
            .args(["cosim", "--controller", "lqri", "--scenario", "hover"])
            .args(["--duration", duration, "--rate", "1", "--domain", domain])
            .env("TMPDIR", tmp)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        Self {
            child,
            pids: Vec::new(),
            tmp: tmp.to_path_buf(),
        }
    }

    /// Waits until the three processes run and the plant has started its run.
    fn wait_running(&mut self) {
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(30) {
            self.pids = children_of(self.child.id());
            if self.pids.len() == 3 && self.plant_running() {
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        panic!(
            "bench cosim did not start its run: children {:?}",
            self.pids
        );
    }

    /// Whether a plant output file in bench's directory says the run is going.
    fn plant_running(&self) -> bool {
        let run = self.tmp.join("quad-cosim");
        walk(&run).iter().any(|f| {
            f.to_string_lossy().ends_with("-plant.out")
                && std::fs::read_to_string(f).is_ok_and(|t| t.contains("running"))
        })
    }

    fn send(&self, signal: i32) {
        // SAFETY: kill(2) takes plain integers; the pid is our unreaped child's.
        unsafe {
            libc::kill(self.child.id() as i32, signal);
        }
    }

    /// Exit status and stderr, if bench exits within `limit`.
    fn exit_within(&mut self, limit: Duration) -> Option<(ExitStatus, String)> {
        let t0 = Instant::now();
        while t0.elapsed() < limit {
            if let Some(status) = self.child.try_wait().unwrap() {
                let mut err = String::new();
                if let Some(mut e) = self.child.stderr.take() {
                    let _ = std::io::Read::read_to_string(&mut e, &mut err);
                }
                return Some((status, err));
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        None
    }

    /// Whether every one of its processes has gone within `limit`.
    fn children_gone_within(&self, limit: Duration) -> bool {
        let t0 = Instant::now();
        while t0.elapsed() < limit {
            if !self.pids.iter().any(|&p| process_alive(p)) {
                return true;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        false
    }
}

impl Drop for Bench {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        for &p in &self.pids {
            if process_alive(p) {
                // SAFETY: as in `send`; a pid of the run's processes, checked alive just now.
                unsafe {
                    libc::kill(p as i32, libc::SIGKILL);
                }
            }
        }
        let _ = std::fs::remove_dir_all(&self.tmp);
    }
}

/// Every file under `dir`.
fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        }
        out.push(p);
    }
    out
}

fn interrupted_cleanly(signal: i32, name: &str) {
    let (tmp, domain) = unique(name);
    let mut b = Bench::start(&tmp, &domain, "60");
    b.wait_running();
    b.send(signal);
    let (status, err) = b
        .exit_within(Duration::from_secs(20))
        .unwrap_or_else(|| panic!("bench cosim still running 20 s after {name}"));
    assert!(!status.success(), "exited successfully after {name}: {err}");
    assert!(err.contains(&format!("interrupted by {name}")), "{err}");
    assert!(
        b.children_gone_within(Duration::from_secs(5)),
        "processes left running after {name}: {:?}",
        b.pids
    );
    let left = walk(&tmp.join("quad-cosim"));
    assert!(left.is_empty(), "files left after {name}: {left:?}");
}

#[test]
fn sigterm_stops_the_processes_and_removes_the_files() {
    interrupted_cleanly(libc::SIGTERM, "SIGTERM");
}

#[test]
fn sigint_stops_the_processes_and_removes_the_files() {
    interrupted_cleanly(libc::SIGINT, "SIGINT");
}

#[test]
fn after_sigkill_the_processes_die_and_the_next_run_removes_the_files() {
    let (tmp, domain) = unique("SIGKILL");
    let mut killed = Bench::start(&tmp, &domain, "60");
    killed.wait_running();
    let pid = killed.child.id();
    killed.send(libc::SIGKILL);
    assert!(killed.exit_within(Duration::from_secs(5)).is_some());
    assert!(
        killed.children_gone_within(Duration::from_secs(10)),
        "processes left running after bench was killed: {:?}",
        killed.pids
    );
    let before = walk(&tmp.join("quad-cosim"));
    assert!(!before.is_empty(), "the killed run left no files to clean");
    let mut next = Bench::start(&tmp, &format!("{domain}-next"), "0.2");
    let (status, err) = next
        .exit_within(Duration::from_secs(60))
        .expect("the next run did not finish");
    assert!(status.success(), "{err}");
    let left = walk(&tmp.join("quad-cosim"));
    assert!(left.is_empty(), "files of run {pid} left: {left:?}");
    // Both guards clean up; `killed` owns `tmp`.
    drop(next);
}
