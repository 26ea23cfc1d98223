//! The `bench` command line, one module per group of subcommands: [`run`] (`bench run`,
//! `threshold`, `speed`, `compare`, `services`: the in-process engine), [`cosim`] (`bench cosim`:
//! the three processes), [`timing`] (`bench step`, `lockstep`, `loop`) and [`paper`]
//! (`bench paper`, `watch`). This module holds what they share: the scenario arguments, the
//! design from the L1 options, output files. The `bench` binary only parses and dispatches.

pub mod cosim;
pub mod paper;
pub mod run;
pub mod timing;

use anyhow::{Context, Result};
use clap::ValueEnum;
use controller::Design;
use controller::cli::L1Args;
use controller::design::Weights;
use controller::swap::{Swap, SwapSchedule};
use fault_injector::Scenario;
use quad_wire::{TickRecord, Vehicle};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;

#[derive(Clone, Copy, ValueEnum)]
pub enum Preset {
    /// Hover at the origin, no fault.
    Hover,
    /// Paper 5.1: rotor --rotor drops to --delta at --at seconds.
    HoverFault,
    /// Paper Fig. 6: 1 m step in X and Y, no fault.
    Step,
    /// Paper 5.2: 1 m XY step, rotor --rotor at --delta for --from <= t < --to.
    Intermittent,
}

#[derive(clap::Args)]
pub struct ScenarioArgs {
    /// Scenario preset.
    #[arg(long, value_enum, default_value = "hover-fault")]
    pub scenario: Preset,
    /// Faulty rotor (1-4).
    #[arg(long, default_value_t = 1)]
    pub rotor: usize,
    /// Fraction of thrust/torque left on the faulty rotor, in (0, 1].
    #[arg(long, default_value_t = 0.4, allow_negative_numbers = true)]
    pub delta: f64,
    /// Fault time for hover-fault, s.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub at: f64,
    /// Fault start for intermittent, s.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub from: f64,
    /// Fault end for intermittent, s.
    #[arg(long, default_value_t = 3.0, allow_negative_numbers = true)]
    pub to: f64,
    /// Run length, s.
    #[arg(long, default_value_t = 20.0, allow_negative_numbers = true)]
    pub duration: f64,
}

impl ScenarioArgs {
    /// The same scenario as `fault-injector` arguments.
    pub fn injector_args(&self) -> Vec<String> {
        let f = |v: f64| v.to_string();
        let mut a: Vec<String> = match self.scenario {
            Preset::Hover => vec!["hover".into()],
            Preset::HoverFault => vec![
                "hover-fault".into(),
                "--rotor".into(),
                self.rotor.to_string(),
                "--delta".into(),
                f(self.delta),
                "--at".into(),
                f(self.at),
            ],
            Preset::Step => vec!["step".into()],
            Preset::Intermittent => vec![
                "intermittent".into(),
                "--rotor".into(),
                self.rotor.to_string(),
                "--delta".into(),
                f(self.delta),
                "--from".into(),
                f(self.from),
                "--to".into(),
                f(self.to),
            ],
        };
        a.push("--duration".into());
        a.push(f(self.duration));
        a
    }

    pub fn build(&self) -> Result<Scenario, fault_injector::scenario::ScenarioError> {
        match self.scenario {
            Preset::Hover => Scenario::hover(self.duration),
            Preset::HoverFault => {
                Scenario::hover_fault(self.rotor, self.delta, self.at, self.duration)
            }
            Preset::Step => Scenario::step(self.duration),
            Preset::Intermittent => {
                Scenario::intermittent(self.rotor, self.delta, self.from, self.to, self.duration)
            }
        }
    }
}

pub fn design(l1: &L1Args) -> Result<Design> {
    Ok(Design::with_params(
        &Vehicle::DRAGANFLY_X_PRO,
        Weights::default(),
        l1.params(),
    )?)
}

/// Opens `path` for writing (before any long work, so an unwritable path fails fast).
pub fn create(path: &Option<PathBuf>, what: &str) -> Result<Option<BufWriter<File>>> {
    path.as_ref()
        .map(|p| {
            File::create(p)
                .map(BufWriter::new)
                .with_context(|| format!("cannot write {what} file {}", p.display()))
        })
        .transpose()
}

pub fn swap_schedule(swaps: &[Swap]) -> Result<SwapSchedule> {
    Ok(SwapSchedule::new(swaps.to_vec())?)
}

pub fn write_csv(w: &mut impl Write, records: &[TickRecord]) -> std::io::Result<()> {
    writeln!(w, "{}", TickRecord::csv_header())?;
    for r in records {
        r.write_csv(w)?;
        writeln!(w)?;
    }
    w.flush()
}

/// How the plant and the controller wait and where they run (crate::timing::settings::LoopSettings).
#[derive(clap::Args, Clone)]
pub struct RtArgs {
    /// How the plant waits. Realtime: for each deadline and command. Lockstep: spin
    /// busy-polls for each command, sleep and hybrid block on the controller's event.
    #[arg(long, default_value = "hybrid", value_parser = ["sleep", "hybrid", "spin"])]
    pub wait: String,
    /// Realtime, hybrid wait: spin this many microseconds before each deadline.
    #[arg(long, default_value_t = 300)]
    pub spin_margin_us: u64,
    /// The controller busy-polls for states instead of blocking.
    #[arg(long)]
    pub spin_controller: bool,
    /// Realtime: SCHED_FIFO priority of the plant (1-99); the controller gets one less unless
    /// --controller-fifo says otherwise.
    #[arg(long)]
    pub fifo: Option<i32>,
    /// SCHED_FIFO priority of the controller (1-99).
    #[arg(long)]
    pub controller_fifo: Option<i32>,
    /// Pin the plant's tick loop to this CPU (realtime).
    #[arg(long)]
    pub plant_cpu: Option<usize>,
    /// Pin the controller's answer loop to this CPU.
    #[arg(long)]
    pub controller_cpu: Option<usize>,
    /// Realtime: lock the plant's memory (mlockall).
    #[arg(long)]
    pub mlockall: bool,
}

impl RtArgs {
    pub fn settings(&self) -> Result<crate::timing::settings::LoopSettings> {
        Ok(crate::timing::settings::LoopSettings {
            plant_wait: self.wait.parse().map_err(anyhow::Error::msg)?,
            spin_margin_us: self.spin_margin_us.min(1000),
            controller_spin: self.spin_controller,
            plant_fifo: self.fifo,
            controller_fifo: self.controller_fifo.or(self.fifo.map(|p| (p - 1).max(1))),
            plant_cpu: self.plant_cpu,
            controller_cpu: self.controller_cpu,
            mlockall: self.mlockall,
        })
    }
}

/// Checks `settings` for a run on `clock`, printing each warning; refuses what cannot work.
pub fn checked(settings: &crate::timing::settings::LoopSettings, realtime: bool) -> Result<()> {
    for w in settings.check(realtime)? {
        eprintln!("bench: warning: {w}");
    }
    Ok(())
}
