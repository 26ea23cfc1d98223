//! The three-process co-simulation, started exactly as a user would: `plant`, `controller run`
//! and `fault-injector` as separate OS processes on one domain, in a chosen order. Reads the
//! plant's CSV log back, compares it with the in-process runner, and summarises it.
//!
//! Every process a [`Session`] starts is killed and reaped when the session is dropped, even
//! if the caller panics, so a failing test leaves no process behind. Each child also gets
//! `PR_SET_PDEATHSIG(SIGTERM)`: if the process that started it dies (even by SIGKILL), the
//! kernel sends it SIGTERM, and it stops as on Ctrl-C. The signal is tied to the *thread* that
//! spawned the child, so start a session from a thread that outlives it (the main thread, or
//! the test's thread). [`Session::finish_unless`] stops the children on request (SIGTERM, then
//! SIGKILL after [`STOP_GRACE`]) and removes the run's files; [`run_dir`] and
//! [`remove_stale_run_dirs`] keep `bench cosim`'s files in one directory per run, so those of a
//! killed run are removed by the next.

use controller::swap::SwapSchedule;
use controller::{Algorithm, Design};
use fault_injector::Scenario;
use plant::core::LogRow;
use quad_sim::runner::{RunConfig, run};
use quad_wire::TickRecord;
use quad_wire::ipc::NONE;
use std::fs::File;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// How long [`Children::stop`] waits after SIGTERM before it sends SIGKILL.
pub const STOP_GRACE: Duration = Duration::from_secs(3);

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
    pub fn next_to_current_exe() -> Result<Self, CosimError> {
        let exe = std::env::current_exe().map_err(CosimError::CurrentExe)?;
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
        Err(CosimError::NoBinaries(exe))
    }

    pub fn path(&self, role: Role) -> PathBuf {
        self.dir.join(role.name())
    }
}

/// Why a co-simulation could not be started or finished.
#[derive(Debug, thiserror::Error)]
pub enum CosimError {
    #[error("cannot find this executable: {0}")]
    CurrentExe(std::io::Error),
    #[error(
        "cannot find the plant, controller and fault-injector executables next to {}: build them first (cargo build --release --workspace)",
        .0.display()
    )]
    NoBinaries(PathBuf),
    #[error("cannot write {}: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot start {}: {source}", program.display())]
    Start {
        program: PathBuf,
        source: std::io::Error,
    },
    #[error("the co-simulation did not finish within {seconds} s: {report}")]
    Timeout { seconds: f64, report: String },
    #[error("interrupted by {signal}: stopped {stopped} and removed the run's temporary files")]
    Interrupted {
        signal: &'static str,
        stopped: String,
    },
    #[error(transparent)]
    Log(#[from] LogError),
}

impl CosimError {
    fn write(path: &Path, source: std::io::Error) -> Self {
        Self::Write {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Kills and reaps its children when dropped.
#[derive(Default)]
pub struct Children {
    pub list: Vec<(String, Child)>,
}

/// Sends `signal` to a child that has not been reaped.
fn signal(c: &Child, signal: i32) {
    // SAFETY: kill(2) takes plain integers and touches no memory of ours; the pid is that of a
    // child we have not reaped yet, so it cannot have been reused by another process.
    unsafe {
        libc::kill(c.id() as i32, signal);
    }
}

impl Children {
    /// Stops every child still running: SIGTERM (each stops as on Ctrl-C), then SIGKILL to any
    /// still running after `grace`; reaps them all and cleans up after any it had to kill.
    /// Returns their names.
    pub fn stop(&mut self, grace: Duration) -> Vec<String> {
        let mut names = Vec::new();
        for (n, c) in self.list.iter_mut() {
            if let Ok(None) = c.try_wait() {
                signal(c, libc::SIGTERM);
                names.push(n.clone());
            }
        }
        let t0 = Instant::now();
        while t0.elapsed() < grace
            && self
                .list
                .iter_mut()
                .any(|(_, c)| matches!(c.try_wait(), Ok(None)))
        {
            std::thread::sleep(Duration::from_millis(10));
        }
        drop(std::mem::take(self));
        names
    }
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
    /// Scheduled swaps, passed to `controller run --swap`.
    pub swaps: SwapSchedule,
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
    /// A controller of your own in place of `controller run` (`docs/protocol.md`): its
    /// executable and every argument it needs (the domain included); `algorithm`, `swaps` and
    /// `controller_args` then do not apply.
    pub own_controller: Option<(PathBuf, Vec<String>)>,
}

impl CosimConfig {
    /// A lockstep run of `algorithm` on `domain`, the scenario given as `fault-injector`
    /// arguments, started plant, controller, fault injector, 50 ms apart; no extra arguments.
    pub fn new(
        bins: Binaries,
        domain: &str,
        algorithm: Algorithm,
        injector_args: Vec<String>,
    ) -> Self {
        Self {
            bins,
            domain: domain.into(),
            clock: "lockstep".into(),
            plant_args: Vec::new(),
            algorithm,
            swaps: SwapSchedule::none(),
            controller_args: Vec::new(),
            injector_args,
            order: [Role::Plant, Role::Controller, Role::Injector],
            stagger: Duration::from_millis(50),
            dir: std::env::temp_dir().join("quad-cosim"),
            keep_log: None,
            own_controller: None,
        }
    }

    pub fn log_path(&self) -> PathBuf {
        self.dir.join(format!("{}-plant.csv", self.domain))
    }
    pub fn output_path(&self, name: &str) -> PathBuf {
        self.dir.join(format!("{}-{name}.out", self.domain))
    }
    /// The executable of `role` and its arguments.
    fn program(&self, role: Role) -> (PathBuf, Vec<String>) {
        match (&self.own_controller, role) {
            (Some((path, args)), Role::Controller) => (path.clone(), args.clone()),
            _ => (self.bins.path(role), self.args(role)),
        }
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
                for swap in self.swaps.swaps() {
                    a.push("--swap".into());
                    a.push(swap.to_string());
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

/// In the child, before exec: SIGTERM when the spawning thread's process dies; refuses to start
/// if it already has (the child was re-parented before the request took effect).
fn die_with_parent(parent: libc::pid_t) -> std::io::Result<()> {
    // SAFETY: prctl(PR_SET_PDEATHSIG) and getppid are async-signal-safe system calls that take
    // and return plain integers; nothing here allocates or touches shared memory, as required
    // between fork and exec.
    unsafe {
        if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM as libc::c_ulong) != 0 {
            return Err(std::io::Error::last_os_error());
        }
        if libc::getppid() != parent {
            return Err(std::io::Error::from_raw_os_error(libc::ESRCH));
        }
    }
    Ok(())
}

fn spawn(program: &Path, args: &[String], out: &Path) -> Result<Child, CosimError> {
    let f = File::create(out).map_err(|e| CosimError::write(out, e))?;
    let g = f.try_clone().map_err(|e| CosimError::write(out, e))?;
    let parent = std::process::id() as libc::pid_t;
    let mut cmd = Command::new(program);
    cmd.args(args).stdin(Stdio::null()).stdout(f).stderr(g);
    // SAFETY: the hook runs in the forked child before exec and only makes async-signal-safe
    // system calls (see `die_with_parent`).
    unsafe {
        cmd.pre_exec(move || die_with_parent(parent));
    }
    cmd.spawn().map_err(|source| CosimError::Start {
        program: program.to_path_buf(),
        source,
    })
}

/// What a finished co-simulation left.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The plant's log, row by row, as the plant wrote it.
    pub rows: Vec<LogRow>,
    /// The algorithm active at tick 0 (named in the records of ticks before the first command).
    pub initial: Algorithm,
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
        self.rows.iter().map(|r| r.record(self.initial)).collect()
    }
    /// The first process that did not exit successfully, in one line: name, how it ended, and
    /// its output.
    pub fn failure(&self) -> Option<String> {
        self.processes.iter().find_map(|(name, status, out)| {
            if status.is_some_and(|s| s.success()) {
                return None;
            }
            let how = status.map_or("did not exit".to_string(), |s| s.to_string());
            Some(format!(
                "{name} failed ({how}): {}",
                out.trim().replace('\n', " | ")
            ))
        })
    }

    pub fn misses(&self) -> usize {
        self.rows.iter().filter(|r| r.miss).count()
    }
}

impl Session {
    /// Starts the three processes in `cfg.order`.
    pub fn start(cfg: CosimConfig) -> Result<Self, CosimError> {
        std::fs::create_dir_all(&cfg.dir).map_err(|e| CosimError::write(&cfg.dir, e))?;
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
            let (program, args) = s.cfg.program(role);
            let child = spawn(&program, &args, &s.cfg.output_path(role.name()))?;
            s.children.list.push((role.name().to_string(), child));
            s.roles.push(role);
        }
        Ok(s)
    }

    /// Runs one more tool to completion (e.g. `controller select ...`) and returns its output.
    pub fn tool(&self, role: Role, args: &[&str]) -> Result<(ExitStatus, String), CosimError> {
        let out = Command::new(self.cfg.bins.path(role))
            .args(args)
            .stdin(Stdio::null())
            .output()
            .map_err(|source| CosimError::Start {
                program: self.cfg.bins.path(role),
                source,
            })?;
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
        self.wait_output_of(role.name(), timeout, pred)
    }

    /// Starts one more process of `role` under `name` (its output goes to the run's
    /// directory, as the others'), reaped with the others.
    pub fn add(&mut self, name: &str, role: Role, args: &[String]) -> Result<(), CosimError> {
        let child = spawn(&self.cfg.bins.path(role), args, &self.cfg.output_path(name))?;
        self.children.list.push((name.to_string(), child));
        Ok(())
    }

    /// Output so far of the process started under `name`.
    pub fn output_of(&self, name: &str) -> String {
        std::fs::read_to_string(self.cfg.output_path(name)).unwrap_or_default()
    }

    /// Waits until `pred` holds for the output of the process started under `name` (or
    /// `timeout`).
    pub fn wait_output_of(
        &self,
        name: &str,
        timeout: Duration,
        pred: impl Fn(&str) -> bool,
    ) -> bool {
        let t0 = Instant::now();
        while t0.elapsed() < timeout {
            if pred(&self.output_of(name)) {
                return true;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        false
    }

    /// Kills the process started under `name` with SIGKILL (it cannot clean up or say
    /// goodbye) and reaps it. Returns whether it was running.
    pub fn kill(&mut self, name: &str) -> bool {
        let Some((_, c)) = self.children.list.iter_mut().find(|(n, _)| n == name) else {
            return false;
        };
        let running = c.try_wait().ok().flatten().is_none();
        let _ = c.kill();
        let _ = c.wait();
        running
    }

    /// The process id of the process started under `name`.
    pub fn pid(&self, name: &str) -> Option<u32> {
        self.children
            .list
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, c)| c.id())
    }

    /// Sends SIGTERM to one process.
    pub fn terminate(&self, role: Role) {
        if let Some((_, c)) = self.children.list.iter().find(|(n, _)| n == role.name()) {
            signal(c, libc::SIGTERM);
        }
    }

    /// Removes the plant's log and every process's output file.
    fn remove_files(&self) {
        let _ = std::fs::remove_file(self.cfg.log_path());
        for r in &self.roles {
            let _ = std::fs::remove_file(self.cfg.output_path(r.name()));
        }
        for (name, _) in &self.children.list {
            let _ = std::fs::remove_file(self.cfg.output_path(name));
        }
    }

    /// Waits until every process has exited, `timeout` has passed, or `interrupted` names a
    /// signal; returns each exit status so far.
    fn wait_all(
        &mut self,
        timeout: Duration,
        interrupted: &dyn Fn() -> Option<&'static str>,
    ) -> Result<Vec<Option<ExitStatus>>, &'static str> {
        let t0 = Instant::now();
        let mut statuses: Vec<Option<ExitStatus>> = vec![None; self.children.list.len()];
        loop {
            if let Some(sig) = interrupted() {
                return Err(sig);
            }
            for (i, (_, c)) in self.children.list.iter_mut().enumerate() {
                if statuses[i].is_none() {
                    statuses[i] = c.try_wait().ok().flatten();
                }
            }
            if statuses.iter().all(Option::is_some) || t0.elapsed() > timeout {
                return Ok(statuses);
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// [`Session::finish`], unless `interrupted` names a signal first: then every process is
    /// stopped ([`Children::stop`], SIGTERM then SIGKILL after [`STOP_GRACE`]), the run's
    /// files are removed, and the error is [`CosimError::Interrupted`].
    pub fn finish_unless(
        mut self,
        timeout: Duration,
        interrupted: impl Fn() -> Option<&'static str>,
    ) -> Result<Outcome, CosimError> {
        match self.wait_all(timeout, &interrupted) {
            Ok(statuses) => self.collect(statuses, timeout),
            Err(signal) => {
                let stopped = self.children.stop(STOP_GRACE);
                self.remove_files();
                Err(CosimError::Interrupted {
                    signal,
                    stopped: if stopped.is_empty() {
                        "nothing (every process had exited)".into()
                    } else {
                        stopped.join(", ")
                    },
                })
            }
        }
    }

    /// Waits for every process to exit (at most `timeout` in all), then reads the plant's log.
    pub fn finish(self, timeout: Duration) -> Result<Outcome, CosimError> {
        self.finish_unless(timeout, || None)
    }

    /// Reads every output and the plant's log after [`Session::wait_all`], reaps the
    /// processes, and removes the run's files.
    fn collect(
        mut self,
        statuses: Vec<Option<ExitStatus>>,
        timeout: Duration,
    ) -> Result<Outcome, CosimError> {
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
                .map(|(n, s, o)| {
                    let how = s.map_or("still running".to_string(), |s| s.to_string());
                    format!("{n} ({how}): {}", o.trim().replace('\n', " | "))
                })
                .collect();
            return Err(CosimError::Timeout {
                seconds: timeout.as_secs_f64(),
                report: report.join("; "),
            });
        }
        let rows = read_log(&self.cfg.log_path())?;
        if let Some(p) = &self.cfg.keep_log {
            std::fs::copy(self.cfg.log_path(), p).map_err(|e| CosimError::write(p, e))?;
        }
        // Everything is in memory now; leave nothing behind.
        let _ = std::fs::remove_file(self.cfg.log_path());
        for (n, _, _) in &processes {
            let _ = std::fs::remove_file(self.cfg.output_path(n));
        }
        Ok(Outcome {
            rows,
            initial: self.cfg.algorithm,
            processes,
        })
    }
}

/// One line of the plant's log as the `csv` crate reads it, keyed by header name
/// (`plant::log::csv_header`).
#[derive(Debug, serde::Deserialize)]
#[allow(non_snake_case)]
struct LogLine {
    t: f64,
    U: f64,
    V: f64,
    W: f64,
    P: f64,
    Q: f64,
    R: f64,
    X: f64,
    Y: f64,
    Z: f64,
    phi: f64,
    theta: f64,
    psi: f64,
    U1: f64,
    U2: f64,
    U3: f64,
    U4: f64,
    delta1: f64,
    delta2: f64,
    delta3: f64,
    delta4: f64,
    controller: String,
    X_ref: f64,
    Y_ref: f64,
    Z_ref: f64,
    psi_ref: f64,
    source: String,
    miss: u8,
    command_tick: i64,
    tick_start_ns: u64,
    state_publish_ns: u64,
    tick_deadline_ns: u64,
    state_receive_ns: u64,
    command_publish_ns: u64,
    command_receive_ns: u64,
    compute_ns: u64,
    #[serde(default)]
    failsafe: u8,
}

/// The plant's log could not be read.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    #[error("cannot read the plant log {path}: {source}")]
    Open { path: PathBuf, source: csv::Error },
    #[error("{path}: {source}")]
    Row { path: PathBuf, source: csv::Error },
    #[error("{path} line {line}: bad controller or source '{name}'")]
    Value {
        path: PathBuf,
        line: u64,
        name: String,
    },
}

impl LogLine {
    /// The row the plant wrote (`plant::log::write_row` is the inverse); `Err` names a bad
    /// `controller` or `source` value.
    fn row(self) -> Result<LogRow, String> {
        let algorithm = match self.controller.as_str() {
            "none" => None,
            name => Some(name.parse::<Algorithm>().map_err(|_| name.to_string())?),
        };
        let controller_id = match self.source.as_str() {
            "none" => NONE,
            id => id.parse().map_err(|_| id.to_string())?,
        };
        let x = [
            self.U, self.V, self.W, self.P, self.Q, self.R, self.X, self.Y, self.Z, self.phi,
            self.theta, self.psi,
        ];
        Ok(LogRow {
            tick: (self.t * 1000.0).round() as u64,
            x: quad_wire::State::from(x),
            u: quad_wire::Input::new(self.U1, self.U2, self.U3, self.U4),
            delta: [self.delta1, self.delta2, self.delta3, self.delta4],
            reference: quad_wire::Reference::new(self.X_ref, self.Y_ref, self.Z_ref, self.psi_ref),
            algorithm,
            controller_id,
            command_tick: u64::try_from(self.command_tick).unwrap_or(NONE),
            miss: self.miss == 1,
            tick_start_ns: self.tick_start_ns,
            state_publish_ns: self.state_publish_ns,
            tick_deadline_ns: self.tick_deadline_ns,
            state_receive_ns: self.state_receive_ns,
            command_publish_ns: self.command_publish_ns,
            command_receive_ns: self.command_receive_ns,
            compute_ns: self.compute_ns,
            failsafe: self.failsafe == 1,
        })
    }
}

/// Reads the plant's CSV log back into the rows the plant wrote.
pub fn read_log(path: &Path) -> Result<Vec<LogRow>, LogError> {
    let mut reader = csv::Reader::from_path(path).map_err(|source| LogError::Open {
        path: path.to_path_buf(),
        source,
    })?;
    let mut rows = Vec::new();
    for line in reader.deserialize::<LogLine>() {
        let line = line.map_err(|source| LogError::Row {
            path: path.to_path_buf(),
            source,
        })?;
        let n = rows.len() as u64 + 2;
        rows.push(line.row().map_err(|name| LogError::Value {
            path: path.to_path_buf(),
            line: n,
            name,
        })?);
    }
    Ok(rows)
}

/// A change the plant's log shows: what `bench cosim` reports, read from the rows (facts), not
/// from what the processes print.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LogEvent {
    /// Rotor `rotor` (1-based) has `delta` from `tick` on.
    Fault { tick: u64, rotor: usize, delta: f64 },
    /// The reference in force from `tick` on.
    Reference { tick: u64, r: [f64; 4] },
    /// The applied command comes from `to` from `tick` on.
    Switch {
        tick: u64,
        from: Algorithm,
        to: Algorithm,
    },
}

impl std::fmt::Display for LogEvent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Self::Fault { tick, rotor, delta } => write!(
                f,
                "tick {tick} (t = {:.3} s): rotor {rotor} delta {delta}",
                tick as f64 / 1000.0
            ),
            Self::Reference { tick, r } => write!(
                f,
                "tick {tick} (t = {:.3} s): reference X {} Y {} Z {} psi {}",
                tick as f64 / 1000.0,
                r[0],
                r[1],
                r[2],
                r[3]
            ),
            Self::Switch { tick, from, to } => write!(
                f,
                "tick {tick} (t = {:.3} s): controller {from} -> {to}",
                tick as f64 / 1000.0
            ),
        }
    }
}

/// The faults, reference changes and switches of a run, in tick order, as its rows show them
/// (a fault in force from tick 0 shows at tick 0; the reference at tick 0 only if non-zero).
pub fn log_events(records: &[TickRecord]) -> Vec<LogEvent> {
    let mut out = Vec::new();
    let mut before: Option<&TickRecord> = None;
    for r in records {
        let (delta0, ref0, alg0) = match before {
            Some(p) => (p.delta, p.reference, Some(p.controller)),
            None => ([1.0; 4], quad_wire::Reference::zeros(), None),
        };
        for (i, (&now, &was)) in r.delta.iter().zip(&delta0).enumerate() {
            if now != was {
                out.push(LogEvent::Fault {
                    tick: r.tick,
                    rotor: i + 1,
                    delta: now,
                });
            }
        }
        if r.reference != ref0 {
            out.push(LogEvent::Reference {
                tick: r.tick,
                r: r.reference.into(),
            });
        }
        if let Some(a) = alg0.filter(|&a| a != r.controller) {
            out.push(LogEvent::Switch {
                tick: r.tick,
                from: a,
                to: r.controller,
            });
        }
        before = Some(r);
    }
    out
}

/// The first tick at which the co-simulation's state or command differs in any bit from the
/// in-process runner's (`None`: identical over every tick, and the same number of ticks).
pub fn first_difference(rows: &[TickRecord], reference: &[TickRecord]) -> Option<u64> {
    let same_bits = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(p, q)| p.to_bits() == q.to_bits());
    for (i, (a, b)) in rows.iter().zip(reference).enumerate() {
        let same = a.tick == b.tick
            && same_bits(a.x.as_slice(), b.x.as_slice())
            && same_bits(a.u.as_slice(), b.u.as_slice())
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
    swaps: &SwapSchedule,
) -> Result<Vec<TickRecord>, quad_sim::runner::DirectError> {
    let mut cfg = RunConfig::new(algorithm);
    cfg.swaps = swaps.clone();
    run(design, scenario, &cfg)
}

/// Tick period (ns) between consecutive tick starts.
pub fn periods(rows: &[LogRow]) -> Vec<f64> {
    rows.windows(2)
        .map(|w| w[1].tick_start_ns as f64 - w[0].tick_start_ns as f64)
        .collect()
}

/// State publish to command receipt (ns), over the ticks that were answered in time.
pub fn round_trips(rows: &[LogRow]) -> Vec<f64> {
    rows.iter()
        .filter(|r| !r.miss && r.command_receive_ns > 0)
        .map(|r| r.command_receive_ns as f64 - r.state_publish_ns as f64)
        .collect()
}

/// The prefix of a per-run directory made by [`run_dir`].
const RUN_DIR_PREFIX: &str = "run-";

/// `base/run-<pid>`: the directory for this process's run (its plant log and process outputs),
/// so that what a killed run left is found by [`remove_stale_run_dirs`].
pub fn run_dir(base: &Path) -> PathBuf {
    base.join(format!("{RUN_DIR_PREFIX}{}", std::process::id()))
}

/// Whether a process `pid` exists now (a zombie counts as gone: it runs nothing).
pub fn process_alive(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        // The state follows the command name in parentheses, which may itself contain ')'.
        Ok(stat) => stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().next())
            .is_some_and(|state| state != "Z" && state != "X"),
        Err(_) => false,
    }
}

/// Removes the `run-<pid>` directories under `base` whose process no longer exists (left by a
/// run killed with SIGKILL); returns how many. A directory whose pid was reused by another
/// process stays until that process has gone too.
pub fn remove_stale_run_dirs(base: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(base) else {
        return 0;
    };
    let mut removed = 0;
    for entry in entries.flatten() {
        let name = entry.file_name();
        let pid = name
            .to_str()
            .and_then(|n| n.strip_prefix(RUN_DIR_PREFIX))
            .and_then(|p| p.parse::<u32>().ok());
        if let Some(pid) = pid
            && pid != std::process::id()
            && !process_alive(pid)
            && std::fs::remove_dir_all(entry.path()).is_ok()
        {
            removed += 1;
        }
    }
    removed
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn row(tick: u64, algorithm: Option<Algorithm>, controller_id: u64) -> LogRow {
        LogRow {
            tick,
            x: quad_wire::State::from_fn(|i, _| (i as f64 + 0.1) * 1e-3 + 1e-17),
            u: quad_wire::Input::new(52.5, 1.0 / 3.0, 0.0, 219.04),
            delta: [1.0, 0.4, 1.0, 1.0],
            reference: quad_wire::Reference::new(1.0, -1.0, 0.0, 0.25),
            algorithm,
            controller_id,
            command_tick: if algorithm.is_some() { tick } else { NONE },
            miss: algorithm.is_none(),
            failsafe: tick % 3 == 1,
            tick_start_ns: 10 + tick,
            state_publish_ns: 20 + tick,
            tick_deadline_ns: 5 + tick,
            state_receive_ns: 25 + tick,
            command_publish_ns: 30,
            command_receive_ns: 40,
            compute_ns: 50,
        }
    }

    #[test]
    fn stale_run_directories_are_removed_and_live_ones_kept() {
        let base = std::env::temp_dir().join(format!("cosim-rundirs-{}", std::process::id()));
        let mine = run_dir(&base);
        std::fs::create_dir_all(&mine).unwrap();
        // A child that has exited and been reaped: its pid names a dead run.
        let mut child = Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        let stale = base.join(format!("run-{dead}"));
        std::fs::create_dir_all(&stale).unwrap();
        std::fs::write(stale.join("x-plant.csv"), "t\n").unwrap();
        let other = base.join("not-a-run");
        std::fs::create_dir_all(&other).unwrap();
        assert!(process_alive(std::process::id()));
        assert!(!process_alive(dead));
        assert_eq!(remove_stale_run_dirs(&base), 1);
        assert!(!stale.exists() && mine.exists() && other.exists());
        std::fs::remove_dir_all(&base).unwrap();
    }

    #[test]
    fn the_log_reads_back_to_the_rows_the_plant_wrote() {
        let rows = [
            row(0, None, NONE),
            row(1, Some(Algorithm::L1), 4242),
            row(2, Some(Algorithm::Lqri), 4242),
        ];
        let path = std::env::temp_dir().join(format!("log-roundtrip-{}.csv", std::process::id()));
        let mut f = std::fs::File::create(&path).unwrap();
        writeln!(f, "{}", plant::log::csv_header()).unwrap();
        for r in &rows {
            plant::log::write_row(&mut f, r).unwrap();
        }
        drop(f);
        let back = read_log(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(back, rows);
    }
}
