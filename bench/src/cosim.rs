//! The three-process co-simulation, started exactly as a user would: `plant`, `controller run`
//! and `fault-injector` as separate OS processes on one domain, in a chosen order. Reads the
//! plant's CSV log back, compares it with the in-process runner, and summarises it.
//!
//! Every process a [`Session`] starts is killed and reaped when the session is dropped, even
//! if the caller panics, so a failing test leaves no process behind.

use crate::runner::{RunConfig, run};
use controller::{Algorithm, Design};
use fault_injector::Scenario;
use quad_wire::TickRecord;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// One of the three processes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Role {
    Plant,
    Controller,
    Injector,
}

impl Role {
    pub const ALL: [Role; 3] = [Role::Plant, Role::Controller, Role::Injector];
    pub fn name(self) -> &'static str {
        match self {
            Role::Plant => "plant",
            Role::Controller => "controller",
            Role::Injector => "fault-injector",
        }
    }
}

/// Where the `plant`, `controller` and `fault-injector` executables are.
#[derive(Clone, Debug)]
pub struct Binaries {
    pub dir: PathBuf,
}

impl Binaries {
    /// The directory of the running executable, or its parent (test executables live in
    /// `target/<profile>/deps`, the binaries in `target/<profile>`).
    pub fn next_to_current_exe() -> Result<Self, String> {
        let exe =
            std::env::current_exe().map_err(|e| format!("cannot find this executable: {e}"))?;
        let mut dir = exe.parent().map(Path::to_path_buf);
        while let Some(d) = dir {
            if d.join("plant").is_file()
                && d.join("controller").is_file()
                && d.join("fault-injector").is_file()
            {
                return Ok(Self { dir: d });
            }
            dir = d.parent().map(Path::to_path_buf);
            if dir.as_ref().is_some_and(|p| p.ends_with("target")) {
                break;
            }
        }
        Err(format!(
            "cannot find the plant, controller and fault-injector executables next to {}: build them first (cargo build --release --workspace)",
            exe.display()
        ))
    }

    pub fn path(&self, role: Role) -> PathBuf {
        self.dir.join(role.name())
    }
}

/// Kills and reaps its children when dropped.
#[derive(Default)]
pub struct Children {
    pub list: Vec<(String, Child)>,
}

impl Drop for Children {
    fn drop(&mut self) {
        let mut killed = false;
        for (_, c) in self.list.iter_mut() {
            if let Ok(None) = c.try_wait() {
                let _ = c.kill();
                killed = true;
            }
            let _ = c.wait();
        }
        if killed {
            // A killed process cannot release its iceoryx2 resources; remove them now.
            quad_wire::ipc::cleanup_dead_nodes();
        }
    }
}

/// How to run a co-simulation.
#[derive(Clone, Debug)]
pub struct CosimConfig {
    pub bins: Binaries,
    pub domain: String,
    /// `lockstep` or `realtime`.
    pub clock: String,
    /// Further plant arguments (`--wait spin`, `--rate 1`, ...).
    pub plant_args: Vec<String>,
    pub algorithm: Algorithm,
    /// Scheduled swaps `(tick, algorithm)`, passed to `controller run --swap`.
    pub swaps: Vec<(u64, Algorithm)>,
    /// Further `controller run` arguments (`--spin`, `--fifo 80`, ...).
    pub controller_args: Vec<String>,
    /// `fault-injector` arguments after `--domain D` (e.g. `hover-fault --rotor 1 ...`).
    pub injector_args: Vec<String>,
    /// Start order.
    pub order: [Role; 3],
    /// Pause between starting two processes.
    pub stagger: Duration,
    /// Directory for the plant's log and every process's output (removed after the run).
    pub dir: PathBuf,
    /// Keep a copy of the plant's CSV log here.
    pub keep_log: Option<PathBuf>,
}

impl CosimConfig {
    pub fn log_path(&self) -> PathBuf {
        self.dir.join(format!("{}-plant.csv", self.domain))
    }
    pub fn output_path(&self, name: &str) -> PathBuf {
        self.dir.join(format!("{}-{name}.out", self.domain))
    }
    fn args(&self, role: Role) -> Vec<String> {
        let d = self.domain.clone();
        match role {
            Role::Plant => {
                let mut a = vec![
                    "--domain".into(),
                    d,
                    "--clock".into(),
                    self.clock.clone(),
                    "--log".into(),
                    self.log_path().display().to_string(),
                ];
                a.extend(self.plant_args.iter().cloned());
                a
            }
            Role::Controller => {
                let mut a = vec![
                    "run".into(),
                    "--domain".into(),
                    d,
                    "--algorithm".into(),
                    self.algorithm.name().into(),
                ];
                for (t, alg) in &self.swaps {
                    a.push("--swap".into());
                    a.push(format!("{t}:{alg}"));
                }
                a.extend(self.controller_args.iter().cloned());
                a
            }
            Role::Injector => {
                let mut a = vec!["--domain".into(), d];
                a.extend(self.injector_args.iter().cloned());
                a
            }
        }
    }
}

/// A running co-simulation.
pub struct Session {
    pub cfg: CosimConfig,
    pub children: Children,
    roles: Vec<Role>,
}

fn spawn(program: &Path, args: &[String], out: &Path) -> Result<Child, String> {
    let f = File::create(out).map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    let g = f
        .try_clone()
        .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    Command::new(program)
        .args(args)
        .stdin(Stdio::null())
        .stdout(f)
        .stderr(g)
        .spawn()
        .map_err(|e| format!("cannot start {}: {e}", program.display()))
}

/// What a finished co-simulation left.
#[derive(Clone, Debug)]
pub struct Outcome {
    pub rows: Vec<PlantRow>,
    /// Exit status and output of each process, by name.
    pub processes: Vec<(String, Option<ExitStatus>, String)>,
}

impl Outcome {
    pub fn output(&self, name: &str) -> &str {
        self.processes
            .iter()
            .find(|p| p.0 == name)
            .map(|p| p.2.as_str())
            .unwrap_or("")
    }
    pub fn records(&self) -> Vec<TickRecord> {
        self.rows.iter().map(|r| r.record).collect()
    }
    pub fn misses(&self) -> usize {
        self.rows.iter().filter(|r| r.miss).count()
    }
}

impl Session {
    /// Starts the three processes in `cfg.order`.
    pub fn start(cfg: CosimConfig) -> Result<Self, String> {
        std::fs::create_dir_all(&cfg.dir)
            .map_err(|e| format!("cannot create {}: {e}", cfg.dir.display()))?;
        let _ = std::fs::remove_file(cfg.log_path());
        let mut s = Session {
            cfg,
            children: Children::default(),
            roles: Vec::new(),
        };
        for (i, role) in s.cfg.order.into_iter().enumerate() {
            if i > 0 && !s.cfg.stagger.is_zero() {
                std::thread::sleep(s.cfg.stagger);
            }
            let child = spawn(
                &s.cfg.bins.path(role),
                &s.cfg.args(role),
                &s.cfg.output_path(role.name()),
            )?;
            s.children.list.push((role.name().to_string(), child));
            s.roles.push(role);
        }
        Ok(s)
    }

    /// Runs one more tool to completion (e.g. `controller select ...`) and returns its output.
    pub fn tool(&self, role: Role, args: &[&str]) -> Result<(ExitStatus, String), String> {
        let out = Command::new(self.cfg.bins.path(role))
            .args(args)
            .stdin(Stdio::null())
            .output()
            .map_err(|e| format!("cannot start {}: {e}", role.name()))?;
        let mut text = String::from_utf8_lossy(&out.stdout).to_string();
        text.push_str(&String::from_utf8_lossy(&out.stderr));
        Ok((out.status, text))
    }

    /// Output of a process so far.
    pub fn output(&self, role: Role) -> String {
        std::fs::read_to_string(self.cfg.output_path(role.name())).unwrap_or_default()
    }

    /// Waits until `pred` holds for a process's output (or `timeout`).
    pub fn wait_output(&self, role: Role, timeout: Duration, pred: impl Fn(&str) -> bool) -> bool {
        let t0 = Instant::now();
        while t0.elapsed() < timeout {
            if pred(&self.output(role)) {
                return true;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        false
    }

    /// Sends SIGTERM to one process.
    pub fn terminate(&self, role: Role) {
        if let Some((_, c)) = self.children.list.iter().find(|(n, _)| n == role.name()) {
            unsafe {
                libc::kill(c.id() as i32, libc::SIGTERM);
            }
        }
    }

    /// Waits for every process to exit (at most `timeout` in all), then reads the plant's log.
    pub fn finish(mut self, timeout: Duration) -> Result<Outcome, String> {
        let t0 = Instant::now();
        let mut statuses: Vec<Option<ExitStatus>> = vec![None; self.children.list.len()];
        loop {
            for (i, (_, c)) in self.children.list.iter_mut().enumerate() {
                if statuses[i].is_none() {
                    statuses[i] = c.try_wait().ok().flatten();
                }
            }
            if statuses.iter().all(Option::is_some) || t0.elapsed() > timeout {
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let processes: Vec<(String, Option<ExitStatus>, String)> = self
            .children
            .list
            .iter()
            .zip(&statuses)
            .map(|((n, _), s)| {
                (
                    n.clone(),
                    *s,
                    std::fs::read_to_string(self.cfg.output_path(n)).unwrap_or_default(),
                )
            })
            .collect();
        drop(std::mem::take(&mut self.children));
        if statuses.iter().any(Option::is_none) {
            let report: Vec<String> = processes
                .iter()
                .map(|(n, s, o)| format!("{n} {s:?}: {}", o.trim().replace('\n', " | ")))
                .collect();
            return Err(format!(
                "the co-simulation did not finish within {timeout:?}: {}",
                report.join("; ")
            ));
        }
        let rows = read_log(&self.cfg.log_path())?;
        if let Some(p) = &self.cfg.keep_log {
            std::fs::copy(self.cfg.log_path(), p)
                .map_err(|e| format!("cannot write {}: {e}", p.display()))?;
        }
        // Everything is in memory now; leave nothing behind.
        let _ = std::fs::remove_file(self.cfg.log_path());
        for (n, _, _) in &processes {
            let _ = std::fs::remove_file(self.cfg.output_path(n));
        }
        Ok(Outcome { rows, processes })
    }
}

/// One row of the plant's CSV log, read back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantRow {
    /// The `bench run` columns. `controller` is the algorithm of the command applied (the
    /// run's first algorithm where the plant held the hover voltage before any command).
    pub record: TickRecord,
    pub answered: bool,
    pub miss: bool,
    pub command_tick: i64,
    pub tick_start_ns: u64,
    pub state_publish_ns: u64,
    pub command_publish_ns: u64,
    pub command_receive_ns: u64,
    pub compute_ns: u64,
}

/// Reads the plant's CSV log.
pub fn read_log(path: &Path) -> Result<Vec<PlantRow>, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read the plant log {}: {e}", path.display()))?;
    let mut rows = Vec::new();
    for (n, line) in text.lines().enumerate().skip(1) {
        let bad = |what: &str| format!("{} line {}: bad {what}", path.display(), n + 1);
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 34 {
            return Err(bad("number of columns"));
        }
        let num = |i: usize| {
            f[i].parse::<f64>()
                .map_err(|_| bad(&format!("column {}", i + 1)))
        };
        let int = |i: usize| {
            f[i].parse::<u64>()
                .map_err(|_| bad(&format!("column {}", i + 1)))
        };
        let t = num(0)?;
        let mut x = quad_wire::State::zeros();
        for i in 0..12 {
            x[i] = num(1 + i)?;
        }
        let mut u = quad_wire::Input::zeros();
        let mut delta = [0.0; 4];
        let mut r = quad_wire::Reference::zeros();
        for i in 0..4 {
            u[i] = num(13 + i)?;
            delta[i] = num(17 + i)?;
            r[i] = num(22 + i)?;
        }
        let controller: Option<Algorithm> = f[21].parse().ok();
        rows.push(PlantRow {
            record: TickRecord {
                tick: (t * 1000.0).round() as u64,
                x,
                u,
                delta,
                reference: r,
                controller: controller.unwrap_or(Algorithm::ALL[0]),
            },
            answered: controller.is_some(),
            miss: f[27] == "1",
            command_tick: f[28].parse().map_err(|_| bad("command_tick"))?,
            tick_start_ns: int(29)?,
            state_publish_ns: int(30)?,
            command_publish_ns: int(31)?,
            command_receive_ns: int(32)?,
            compute_ns: int(33)?,
        });
    }
    Ok(rows)
}

/// The first tick at which the co-simulation's state or command differs in any bit from the
/// in-process runner's (`None`: identical over every tick, and the same number of ticks).
pub fn first_difference(rows: &[PlantRow], reference: &[TickRecord]) -> Option<u64> {
    for (i, (a, b)) in rows.iter().zip(reference).enumerate() {
        let a = &a.record;
        let same = a.tick == b.tick
            && a.x
                .iter()
                .zip(b.x.iter())
                .all(|(p, q)| p.to_bits() == q.to_bits())
            && a.u
                .iter()
                .zip(b.u.iter())
                .all(|(p, q)| p.to_bits() == q.to_bits())
            && a.delta == b.delta
            && a.reference == b.reference
            && a.controller == b.controller;
        if !same {
            return Some(i as u64);
        }
    }
    if rows.len() != reference.len() {
        return Some(rows.len().min(reference.len()) as u64);
    }
    None
}

/// The in-process run of the same scenario, design, controller and swaps.
pub fn in_process(
    design: &Design,
    scenario: &Scenario,
    algorithm: Algorithm,
    swaps: &[(u64, Algorithm)],
) -> Result<Vec<TickRecord>, String> {
    let mut cfg = RunConfig::new(algorithm);
    cfg.swaps = swaps.to_vec();
    Ok(run(design, scenario, &cfg))
}

pub use plant::realtime::percentiles;

/// Tick period (ns) between consecutive tick starts.
pub fn periods(rows: &[PlantRow]) -> Vec<f64> {
    rows.windows(2)
        .map(|w| w[1].tick_start_ns as f64 - w[0].tick_start_ns as f64)
        .collect()
}

/// State publish to command receipt (ns), over the ticks that were answered in time.
pub fn round_trips(rows: &[PlantRow]) -> Vec<f64> {
    rows.iter()
        .filter(|r| !r.miss && r.command_receive_ns > 0)
        .map(|r| r.command_receive_ns as f64 - r.state_publish_ns as f64)
        .collect()
}

/// A domain name unique to this process and a label (for tests and `bench cosim`).
pub fn unique_domain(label: &str) -> String {
    let clean: String = label
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
        .take(40)
        .collect();
    format!("{clean}-{}", std::process::id())
}
