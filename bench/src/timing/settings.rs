//! The real-time settings of one co-simulation loop, in one place: how the plant and the
//! controller wait (block, hybrid, busy-poll), at which SCHED_FIFO priority and on which CPU
//! each runs. `bench cosim`, `bench loop` and `bench lockstep` set them on the processes'
//! command lines ([`LoopSettings::apply`], on `plant::args::PlantArgs` and
//! `controller::args::RunArgs`), check them before anything starts (refusing combinations that cannot work on
//! this machine, with the reason), and name them beside every figure they print.
//!
//! ```
//! use bench::timing::settings::LoopSettings;
//! use controller::args::RunArgs;
//! use plant::args::{ClockKind, PlantArgs};
//! use quad_engine::control::Algorithm;
//! let mut s = LoopSettings::default();
//! s.plant_cpu = Some(0);
//! let (mut plant, mut controller) =
//!     (PlantArgs::new("d", ClockKind::Realtime), RunArgs::new("d", Algorithm::L1));
//! s.apply(&mut plant, &mut controller);
//! assert_eq!(plant.cpu, Some(0));
//! assert!(s.describe(true).contains("plant hybrid wait"));
//! ```

use controller::args::RunArgs;
use plant::args::{ClockKind, DEFAULT_SPIN_MARGIN_US, DEFAULT_WAIT, PlantArgs};
use plant::realtime::WaitStrategy;
use quad_cosim::CosimConfig;
use quad_wire::ipc::IpcError;
use quad_wire::ipc::rt::{allowed_cpus, check_settings};
use serde::Serialize;

/// How the plant and the controller wait, and where they run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LoopSettings {
    /// Realtime: how the plant waits for each deadline and command; lockstep: `spin`
    /// busy-polls for the command, the others block on the controller's event.
    #[serde(serialize_with = "display")]
    pub plant_wait: WaitStrategy,
    /// Hybrid: spin this long before each deadline, us.
    pub spin_margin_us: u64,
    /// The controller busy-polls for states instead of blocking on the plant's event.
    pub controller_spin: bool,
    /// The controller sleeps until this long before each state is due, then busy-polls for it
    /// (`controller run --wake-before-us`), us.
    pub controller_wake_before_us: Option<u64>,
    /// SCHED_FIFO priorities (realtime clock only; the plant applies none in lockstep).
    pub plant_fifo: Option<i32>,
    pub controller_fifo: Option<i32>,
    pub plant_cpu: Option<usize>,
    pub controller_cpu: Option<usize>,
    /// Lock the plant's memory (mlockall).
    pub mlockall: bool,
    /// Idle CPUs poll: the plant holds the CPU latency limit at 0 us for its run
    /// (`plant --poll-idle`, either clock).
    pub poll_idle: bool,
}

fn display<T: std::fmt::Display, S: serde::Serializer>(v: &T, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(v)
}

impl Default for LoopSettings {
    fn default() -> Self {
        Self {
            plant_wait: DEFAULT_WAIT,
            spin_margin_us: DEFAULT_SPIN_MARGIN_US,
            controller_spin: false,
            controller_wake_before_us: None,
            plant_fifo: None,
            controller_fifo: None,
            plant_cpu: None,
            controller_cpu: None,
            mlockall: false,
            poll_idle: false,
        }
    }
}

/// Why a combination of settings was refused before the run.
#[derive(Debug, thiserror::Error)]
pub enum SettingsError {
    #[error(transparent)]
    Refused(#[from] IpcError),
    #[error(
        "plant and controller would both busy-poll pinned to CPU {0}: two spinning threads on one CPU take turns by scheduler time slice (milliseconds), not by message; pin them to different CPUs or let one of them block"
    )]
    SpinnersShareCpu(usize),
}

impl LoopSettings {
    /// Whether the plant busy-polls (for the whole tick, not just a hybrid margin).
    pub fn plant_spins(&self) -> bool {
        self.plant_wait == WaitStrategy::Spin
    }

    /// Sets these settings on the plant's and the controller's command lines. The plant's
    /// spin margin, priority and memory lock apply on the realtime clock only (the lockstep
    /// plant applies none), so they are set there only.
    pub fn apply(&self, plant: &mut PlantArgs, controller: &mut RunArgs) {
        plant.wait = self.plant_wait;
        plant.cpu = self.plant_cpu;
        plant.poll_idle = self.poll_idle;
        if plant.clock == ClockKind::Realtime {
            plant.spin_margin_us = self.spin_margin_us;
            plant.fifo = self.plant_fifo;
            plant.mlockall = self.mlockall;
        }
        controller.spin = self.controller_spin;
        controller.wake_before_us = self.controller_wake_before_us;
        controller.fifo = self.controller_fifo;
        controller.cpu = self.controller_cpu;
    }

    /// [`LoopSettings::apply`] to a session's plant and controller.
    pub fn apply_to(&self, cfg: &mut CosimConfig) {
        self.apply(&mut cfg.plant, &mut cfg.controller);
    }

    /// Checks the settings before anything starts. Refuses what cannot work (a priority
    /// outside 1-99, a CPU this process may not use, a busy-polling SCHED_FIFO thread under RT
    /// throttling, two spinners pinned to one CPU); returns warnings for what works badly.
    pub fn check(&self, realtime: bool) -> Result<Vec<String>, SettingsError> {
        // The same checks the processes make at their start (the plant applies its priority
        // only on the realtime clock, but a bad one is refused on either).
        let plant_spins = (realtime && self.plant_spins()).then_some("the plant (--wait spin)");
        check_settings(self.plant_fifo, self.plant_cpu, plant_spins)?;
        let controller_spins = self.controller_spin.then_some("the controller (--spin)");
        check_settings(self.controller_fifo, self.controller_cpu, controller_spins)?;
        if let (true, true, Some(a), Some(b)) = (
            self.plant_spins(),
            self.controller_spin,
            self.plant_cpu,
            self.controller_cpu,
        ) && a == b
        {
            return Err(SettingsError::SpinnersShareCpu(a));
        }
        Ok(self.warnings(allowed_cpus().len()))
    }

    /// What works but badly on a machine with `cpus` CPUs.
    fn warnings(&self, cpus: usize) -> Vec<String> {
        let spinners = usize::from(self.plant_spins()) + usize::from(self.controller_spin);
        let mut w = Vec::new();
        if spinners > 0 && spinners >= cpus {
            w.push(format!(
                "{spinners} busy-polling process(es) on {cpus} CPU(s): no CPU is left for the plant's log writer, the fault injector and the system, which take their turn by preempting a spinner (stalls of a scheduler time slice)"
            ));
        }
        w
    }

    /// One line naming the configuration a figure was taken in.
    pub fn describe(&self, realtime: bool) -> String {
        let fifo = |p: Option<i32>| p.map_or("SCHED_OTHER".to_string(), |p| format!("FIFO {p}"));
        let cpu = |c: Option<usize>| c.map_or("any CPU".to_string(), |c| format!("CPU {c}"));
        let plant_wait = match (realtime, self.plant_wait) {
            (true, WaitStrategy::Hybrid) => {
                format!("hybrid wait ({} us spin)", self.spin_margin_us)
            }
            (true, w) => format!("{w} wait"),
            (false, WaitStrategy::Spin) => "busy-polls for commands".to_string(),
            (false, _) => "blocks for commands".to_string(),
        };
        let controller_wait = match (self.controller_spin, self.controller_wake_before_us) {
            (true, _) => "busy-polls".to_string(),
            (false, Some(us)) => format!("wakes {us} us before each state"),
            (false, None) => "blocks".to_string(),
        };
        let (pf, cf) = if realtime {
            (fifo(self.plant_fifo), fifo(self.controller_fifo))
        } else {
            ("SCHED_OTHER".to_string(), fifo(self.controller_fifo))
        };
        let idle = if self.poll_idle {
            "idle CPUs poll; "
        } else {
            ""
        };
        format!(
            "plant {plant_wait}, {pf}, {}; controller {controller_wait}, {cf}, {}; {idle}CLOCK_MONOTONIC",
            cpu(self.plant_cpu),
            cpu(self.controller_cpu)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_become_the_processes_arguments() {
        use quad_engine::control::Algorithm;
        let s = LoopSettings {
            plant_wait: WaitStrategy::Sleep,
            controller_spin: true,
            controller_wake_before_us: Some(40),
            plant_fifo: Some(80),
            controller_fifo: None,
            plant_cpu: Some(1),
            controller_cpu: Some(0),
            mlockall: true,
            poll_idle: true,
            spin_margin_us: 50,
        };
        for clock in [ClockKind::Realtime, ClockKind::Lockstep] {
            let mut plant = PlantArgs::new("d", clock);
            let mut controller = RunArgs::new("d", Algorithm::L1);
            s.apply(&mut plant, &mut controller);
            let realtime = clock == ClockKind::Realtime;
            let mut want = PlantArgs::new("d", clock);
            want.wait = WaitStrategy::Sleep;
            want.cpu = Some(1);
            want.poll_idle = true;
            if realtime {
                (want.fifo, want.mlockall, want.spin_margin_us) = (Some(80), true, 50);
            }
            assert_eq!(plant, want, "{clock}");
            let (spin, fifo, cpu) = (controller.spin, controller.fifo, controller.cpu);
            assert_eq!((spin, fifo, cpu), (true, None, Some(0)));
            assert_eq!(controller.wake_before_us, Some(40));
        }
        assert!(
            s.describe(true)
                .ends_with("CPU 0; idle CPUs poll; CLOCK_MONOTONIC")
        );
        let halting = LoopSettings::default().describe(true);
        assert!(halting.ends_with("any CPU; CLOCK_MONOTONIC"), "{halting}");
    }

    #[test]
    fn combinations_that_cannot_work_are_refused_with_the_reason() {
        let first = allowed_cpus()[0];
        let s = LoopSettings {
            plant_wait: WaitStrategy::Spin,
            controller_spin: true,
            plant_cpu: Some(first),
            controller_cpu: Some(first),
            ..Default::default()
        };
        let e = s.check(false).unwrap_err().to_string();
        assert!(e.contains("both busy-poll pinned to CPU"), "{e}");
        let bad = LoopSettings {
            plant_fifo: Some(100),
            ..Default::default()
        };
        assert!(bad.check(true).unwrap_err().to_string().contains("1-99"));
    }

    #[test]
    fn two_spinners_on_two_cpus_are_warned_about() {
        let s = LoopSettings {
            plant_wait: WaitStrategy::Spin,
            controller_spin: true,
            ..Default::default()
        };
        assert_eq!(s.warnings(2).len(), 1);
        assert!(s.warnings(16).is_empty());
        assert!(LoopSettings::default().warnings(1).is_empty());
    }
}
