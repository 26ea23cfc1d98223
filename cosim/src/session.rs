//! A running co-simulation ([`Session`]): starting its processes in order, more processes and
//! tools beside them, stopping them, and what a finished one left ([`Outcome`]): every
//! process's exit and output, and the plant's log read back with `plant::log::read_log` (its
//! answer table with `plant::log::read_answers`).

use crate::binaries::{Children, Output, Role, STOP_GRACE};
use crate::config::{CosimConfig, Injector, Launch};
use crate::error::CosimError;
use quad_engine::TickRecord;
use quad_engine::control::Algorithm;
use quad_engine::plant::core::LogRow;
use quad_engine::plant::effects::Effects;
use quad_engine::record::answers::AnswerRow;
use quad_engine::scenario::Scenario;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// A running co-simulation.
pub struct Session {
    pub cfg: CosimConfig,
    pub children: Children,
    roles: Vec<Role>,
    /// The scenario files written for fault injectors, removed with the run's other files.
    files: Vec<PathBuf>,
    /// The processes [`Session::kill`] killed, by name.
    killed: Vec<String>,
}

/// Writes `scenario` to `path` as the fault injector reads it (`quad_engine::scenario::file::write`:
/// it reads back to the same scenario bit for bit).
fn write_scenario(path: &Path, scenario: &Scenario) -> Result<(), CosimError> {
    let text = quad_engine::scenario::file::write(scenario)?;
    std::fs::write(path, text).map_err(|e| CosimError::write(path, e))
}

/// What a finished co-simulation left.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The plant's log, row by row, as the plant wrote it.
    pub rows: Vec<LogRow>,
    /// The plant's answer table beside its log (`plant::log::answers_path`), row by row.
    pub answers: Vec<AnswerRow>,
    /// The plant effects the plant wrote beside its log (`plant::log::effects_path`), or
    /// [`Effects::OFF`] where it wrote none (the paper's plant).
    pub effects: Effects,
    /// The algorithm active at tick 0 (named in the records of ticks before the first command).
    pub initial: Algorithm,
    /// Exit status and output of each process, by name.
    pub processes: Vec<(String, Option<ExitStatus>, String)>,
    /// The processes the session killed with SIGKILL ([`Session::kill`]), by name.
    pub killed: Vec<String>,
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
    /// its output. A process ended by the SIGKILL the session sent it ([`Outcome::killed`]) did
    /// not fail; one started again under the same name and failing on its own did.
    pub fn failure(&self) -> Option<String> {
        use std::os::unix::process::ExitStatusExt;
        self.processes.iter().find_map(|(name, status, out)| {
            let killed_here = self.killed.contains(name)
                && status.is_some_and(|s| s.signal() == Some(libc::SIGKILL));
            if status.is_some_and(|s| s.success()) || killed_here {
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
    /// Starts the three processes in `cfg.order`, having written the fault injector's scenario
    /// file first ([`Injector::Scenario`]).
    pub fn start(cfg: CosimConfig) -> Result<Self, CosimError> {
        std::fs::create_dir_all(&cfg.dir).map_err(|e| CosimError::write(&cfg.dir, e))?;
        let _ = std::fs::remove_file(cfg.log_path());
        let _ = std::fs::remove_file(plant::log::answers_path(&cfg.log_path()));
        let _ = std::fs::remove_file(plant::log::effects_path(&cfg.log_path()));
        let mut s = Session {
            cfg,
            children: Children::default(),
            roles: Vec::new(),
            files: Vec::new(),
            killed: Vec::new(),
        };
        if let Injector::Scenario(scenario) = &s.cfg.injector {
            let path = s.cfg.scenario_path(Role::Injector.name());
            write_scenario(&path, scenario)?;
            s.files.push(path);
        }
        for (i, role) in s.cfg.order.into_iter().enumerate() {
            if i > 0 && !s.cfg.stagger.is_zero() {
                std::thread::sleep(s.cfg.stagger);
            }
            let (program, args) = s.cfg.program(role);
            let out = Output::File(s.cfg.output_path(role.name()));
            s.children.start(role.name(), &program, &args, out)?;
            s.roles.push(role);
        }
        Ok(s)
    }

    /// Runs one more tool on the session's domain to completion (e.g. `controller select`, a
    /// [`controller::args::SelectArgs`]) and returns its exit status and output.
    pub fn tool(&self, launch: impl Into<Launch>) -> Result<(ExitStatus, String), CosimError> {
        let (program, args) = self.cfg.command(launch);
        let out = Command::new(&program)
            .args(args)
            .stdin(Stdio::null())
            .output()
            .map_err(|source| CosimError::Start { program, source })?;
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

    /// Starts one more process under `name` on the session's domain (its output goes to the
    /// run's directory, as the others'), reaped with the others.
    pub fn add(&mut self, name: &str, launch: impl Into<Launch>) -> Result<(), CosimError> {
        let (program, args) = self.cfg.command(launch);
        let out = Output::File(self.cfg.output_path(name));
        self.children.start(name, &program, &args, out)?;
        Ok(())
    }

    /// Starts one more fault injector under `name`, sending `scenario` as the session's own
    /// does (a scenario file in the run's directory), reaped with the others.
    pub fn add_injector(&mut self, name: &str, scenario: &Scenario) -> Result<(), CosimError> {
        let path = self.cfg.scenario_path(name);
        write_scenario(&path, scenario)?;
        self.files.push(path.clone());
        let launch = self.cfg.scenario_injector(&path);
        self.add(name, launch)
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

    /// Waits until the plant has published the state of tick `tick` or a later one (or
    /// `timeout`), watching the state service itself: the plant's own progress, which its log
    /// is not (the log's writer thread trails the plant by thousands of ticks on a loaded
    /// machine). Returns the latest tick seen, `None` if `tick` was not reached.
    pub fn wait_tick(&self, tick: u64, timeout: Duration) -> Result<Option<u64>, CosimError> {
        let domain = quad_wire::ipc::Domain::join_quietly(&self.cfg.domain, "progress")?;
        let states = quad_wire::ipc::subscriber(
            &domain.state_service()?,
            "cannot create the progress subscriber",
        )?;
        let t0 = Instant::now();
        let mut seen = None;
        while t0.elapsed() < timeout {
            while let Ok(Some(state)) = states.receive() {
                seen = seen.max(Some(state.tick));
            }
            if seen >= Some(tick) {
                return Ok(seen);
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        Ok(None)
    }

    /// Kills the process started under `name` with SIGKILL (it cannot clean up or say
    /// goodbye) and reaps it. Returns whether it was running.
    pub fn kill(&mut self, name: &str) -> bool {
        let running = self.children.kill(name);
        if running {
            self.killed.push(name.to_string());
        }
        running
    }

    /// The process id of the process started under `name`.
    pub fn pid(&self, name: &str) -> Option<u32> {
        self.children.pid(name)
    }

    /// Sends SIGTERM to one process.
    pub fn terminate(&mut self, role: Role) {
        self.children.signal(role.name(), libc::SIGTERM);
    }

    /// Removes the plant's log, the scenario files and every process's output file.
    fn remove_files(&self) {
        let _ = std::fs::remove_file(self.cfg.log_path());
        let _ = std::fs::remove_file(plant::log::answers_path(&self.cfg.log_path()));
        let _ = std::fs::remove_file(plant::log::effects_path(&self.cfg.log_path()));
        for f in &self.files {
            let _ = std::fs::remove_file(f);
        }
        for r in &self.roles {
            let _ = std::fs::remove_file(self.cfg.output_path(r.name()));
        }
        for name in self.children.names() {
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
        let mut statuses: Vec<Option<ExitStatus>> = vec![None; self.children.names().count()];
        loop {
            if let Some(sig) = interrupted() {
                return Err(sig);
            }
            for (i, (_, c)) in self.children.iter_mut().enumerate() {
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
            .names()
            .zip(&statuses)
            .map(|(n, s)| {
                let out = std::fs::read_to_string(self.cfg.output_path(n)).unwrap_or_default();
                (n.to_string(), *s, out)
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
        let rows = plant::log::read_log(&self.cfg.log_path())?;
        let answers_path = plant::log::answers_path(&self.cfg.log_path());
        let answers = plant::log::read_answers(&answers_path)?;
        let effects_path = plant::log::effects_path(&self.cfg.log_path());
        let effects = match effects_path.exists() {
            true => plant::log::read_effects(&effects_path)?,
            false => Effects::OFF,
        };
        if let Some(p) = &self.cfg.keep_log {
            std::fs::copy(self.cfg.log_path(), p).map_err(|e| CosimError::write(p, e))?;
            let kept = plant::log::answers_path(p);
            std::fs::copy(&answers_path, &kept).map_err(|e| CosimError::write(&kept, e))?;
            plant::log::write_effects(p, &effects)
                .map_err(|e| CosimError::write(&plant::log::effects_path(p), e))?;
        }
        // Everything is in memory now; leave nothing behind.
        self.remove_files();
        for (n, _, _) in &processes {
            let _ = std::fs::remove_file(self.cfg.output_path(n));
        }
        Ok(Outcome {
            rows,
            answers,
            effects,
            initial: self.cfg.algorithm(),
            processes,
            killed: std::mem::take(&mut self.killed),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::process::ExitStatusExt;

    fn outcome(processes: &[(&str, i32)], killed: &[&str]) -> Outcome {
        Outcome {
            rows: Vec::new(),
            answers: Vec::new(),
            effects: Effects::OFF,
            initial: Algorithm::Lqri,
            // A raw wait status: the exit code in the second byte, or the signal in the first.
            processes: processes
                .iter()
                .map(|(n, raw)| {
                    (
                        n.to_string(),
                        Some(ExitStatus::from_raw(*raw)),
                        String::new(),
                    )
                })
                .collect(),
            killed: killed.iter().map(|n| n.to_string()).collect(),
        }
    }

    #[test]
    fn only_a_process_that_failed_on_its_own_is_a_failure() {
        let sigkill = libc::SIGKILL;
        let ok = outcome(&[("plant", 0), ("controller", sigkill)], &["controller"]);
        assert_eq!(ok.failure(), None);
        // Killed by someone else than the session.
        let other = outcome(&[("plant", 0), ("controller", sigkill)], &[]);
        assert!(
            other
                .failure()
                .unwrap()
                .starts_with("controller failed (signal: 9")
        );
        // Killed by the session, started again under the same name, failing on its own.
        let again = outcome(&[("controller", 1 << 8)], &["controller"]);
        assert!(
            again
                .failure()
                .unwrap()
                .starts_with("controller failed (exit status: 1)")
        );
    }
}
