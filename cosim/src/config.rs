//! How to run a co-simulation: [`CosimConfig`], what the fault injector is given
//! ([`Injector`]), and the domains runs are named by ([`unique_domain`]).

use crate::binaries::{Binaries, Role};
use quad_engine::control::Algorithm;
use quad_engine::control::swap::SwapSchedule;
use quad_engine::scenario::Scenario;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

/// What the session's fault injector is given.
#[derive(Clone, Debug, PartialEq)]
pub enum Injector {
    /// A scenario, handed over as a scenario: the session writes it to
    /// [`CosimConfig::scenario_path`] (`quad_engine::scenario::file::write`, which reads back bit for
    /// bit) and starts `fault-injector --domain D scenario FILE`. Compare the run with the
    /// in-process runner ([`crate::in_process`]) on this same value.
    Scenario(Scenario),
    /// Any other `fault-injector` command, given after `--domain D`: `status --timeout 30`
    /// beside a plant that runs without a schedule (`plant --no-injector`), a live `set` or
    /// `reference`. A scenario goes as [`Injector::Scenario`].
    Command(Vec<String>),
}

impl From<Scenario> for Injector {
    fn from(s: Scenario) -> Self {
        Self::Scenario(s)
    }
}

impl From<Vec<String>> for Injector {
    fn from(args: Vec<String>) -> Self {
        Self::Command(args)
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
    /// What the fault injector is given: the scenario of the run, or another command.
    pub injector: Injector,
    /// Start order.
    pub order: [Role; 3],
    /// Pause between starting two processes.
    pub stagger: Duration,
    /// Directory for the plant's log, the scenario file and every process's output (removed
    /// after the run).
    pub dir: PathBuf,
    /// Keep a copy of the plant's CSV log here.
    pub keep_log: Option<PathBuf>,
    /// A controller of your own in place of `controller run` (`docs/protocol.md`): its
    /// executable and every argument it needs (the domain included); `algorithm`, `swaps` and
    /// `controller_args` then do not apply.
    pub own_controller: Option<(PathBuf, Vec<String>)>,
}

impl CosimConfig {
    /// A lockstep run of `algorithm` on `domain`, the fault injector given `injector` (a
    /// [`Scenario`], or an [`Injector`]), started plant, controller, fault injector, 50 ms
    /// apart; no extra arguments.
    pub fn new(
        bins: Binaries,
        domain: &str,
        algorithm: Algorithm,
        injector: impl Into<Injector>,
    ) -> Self {
        Self {
            bins,
            domain: domain.into(),
            clock: "lockstep".into(),
            plant_args: Vec::new(),
            algorithm,
            swaps: SwapSchedule::none(),
            controller_args: Vec::new(),
            injector: injector.into(),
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
    /// The scenario file the process started under `name` is given (`fault-injector` for the
    /// session's own, see [`Injector::Scenario`]).
    pub fn scenario_path(&self, name: &str) -> PathBuf {
        self.dir.join(format!("{}-{name}.toml", self.domain))
    }

    /// The executable of `role` and its arguments.
    pub(crate) fn program(&self, role: Role) -> (PathBuf, Vec<String>) {
        match (&self.own_controller, role) {
            (Some((path, args)), Role::Controller) => (path.clone(), args.clone()),
            _ => (self.bins.path(role), self.args(role)),
        }
    }

    /// `fault-injector` arguments: `--domain D scenario FILE` for a scenario in `file`.
    pub(crate) fn scenario_args(&self, file: &std::path::Path) -> Vec<String> {
        let words = ["--domain", &self.domain, "scenario"];
        let mut a: Vec<String> = words.map(String::from).to_vec();
        a.push(file.display().to_string());
        a
    }

    fn args(&self, role: Role) -> Vec<String> {
        let d = self.domain.as_str();
        let words = |w: &[&str]| w.iter().map(|s| s.to_string()).collect::<Vec<String>>();
        match role {
            Role::Plant => {
                let log = self.log_path().display().to_string();
                let mut a = words(&["--domain", d, "--clock", &self.clock, "--log", &log]);
                a.extend(self.plant_args.iter().cloned());
                a
            }
            Role::Controller => {
                let mut a = words(&["run", "--domain", d, "--algorithm", self.algorithm.name()]);
                for swap in self.swaps.swaps() {
                    a.extend(["--swap".to_string(), swap.to_string()]);
                }
                a.extend(self.controller_args.iter().cloned());
                a
            }
            Role::Injector => match &self.injector {
                Injector::Scenario(_) => self.scenario_args(&self.scenario_path(role.name())),
                Injector::Command(args) => {
                    let mut a = words(&["--domain", d]);
                    a.extend(args.iter().cloned());
                    a
                }
            },
        }
    }
}

/// A domain name no other run uses: `label` (made of letters, digits and `-`, at most 40
/// characters), this process's id and a count of the calls in this process. For tests,
/// `bench cosim` and the bench's baselines.
pub fn unique_domain(label: &str) -> String {
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let clean: String = label
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
        .take(40)
        .collect();
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    format!("{clean}-{}-{n}", std::process::id())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(injector: impl Into<Injector>) -> CosimConfig {
        let bins = Binaries {
            dir: PathBuf::from("/opt/quad/bin"),
        };
        let mut c = CosimConfig::new(bins, "d-1", Algorithm::L1, injector);
        c.dir = PathBuf::from("/tmp/runs");
        c
    }

    #[test]
    fn a_scenario_reaches_the_injector_as_a_scenario_file() {
        let c = config(Scenario::hover(1.0).unwrap());
        let (program, args) = c.program(Role::Injector);
        assert_eq!(program, PathBuf::from("/opt/quad/bin/fault-injector"));
        assert_eq!(
            args.join(" "),
            "--domain d-1 scenario /tmp/runs/d-1-fault-injector.toml"
        );
        let c = config(vec!["status".to_string(), "--timeout".into(), "30".into()]);
        assert_eq!(
            c.program(Role::Injector).1.join(" "),
            "--domain d-1 status --timeout 30"
        );
    }

    #[test]
    fn the_plant_and_controller_get_their_arguments() {
        let mut c = config(Scenario::hover(1.0).unwrap());
        c.plant_args = vec!["--rate".into(), "1".into()];
        c.controller_args = vec!["--spin".into()];
        c.swaps = SwapSchedule::from_ticks(&[(2000, Algorithm::Lqri)]).unwrap();
        assert_eq!(
            c.program(Role::Plant).1.join(" "),
            "--domain d-1 --clock lockstep --log /tmp/runs/d-1-plant.csv --rate 1"
        );
        let swap = c.swaps.swaps()[0].to_string();
        assert_eq!(
            c.program(Role::Controller).1.join(" "),
            format!("run --domain d-1 --algorithm l1 --swap {swap} --spin")
        );
        c.own_controller = Some((PathBuf::from("/x/mine"), vec!["--domain".into()]));
        assert_eq!(
            c.program(Role::Controller),
            (PathBuf::from("/x/mine"), vec!["--domain".to_string()])
        );
    }

    #[test]
    fn domains_are_unique_and_valid() {
        let (a, b) = (unique_domain("a b/c"), unique_domain("a b/c"));
        assert_ne!(a, b);
        assert!(
            a.starts_with(&format!("a-b-c-{}-", std::process::id())),
            "{a}"
        );
        let long = unique_domain(&"x".repeat(100));
        assert!(quad_wire::ipc::check_domain(&long).is_ok(), "{long}");
        assert!(quad_wire::ipc::check_domain(&a).is_ok(), "{a}");
    }
}
