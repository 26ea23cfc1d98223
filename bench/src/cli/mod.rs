//! The `bench` command line, one module per group of subcommands: [`run`] (`bench run`,
//! `threshold`, `speed`, `services`: the in-process engine), [`closed_loop`] (`bench
//! closed-loop`: the linearised closed loop under a fault), [`cosim`] (`bench cosim`: the
//! three processes) and [`timing`] (`bench step`, `lockstep`, `loop`). This module holds what
//! they share: the scenario arguments (the presets of `quad_engine::scenario::preset`), the
//! design from the L1 options, output files. The `bench` binary only parses and dispatches.

pub mod closed_loop;
pub mod cosim;
pub mod run;
pub mod timing;

use anyhow::{Context, Result};
use quad_cli::effects::EffectArgs;
use quad_cli::l1::L1Args;
use quad_cli::preset::PresetArgs;
use quad_engine::control::Design;
use quad_engine::control::design::Weights;
use quad_engine::control::swap::{Swap, SwapSchedule};
use quad_engine::scenario::Scenario;
use quad_engine::{TickRecord, Vehicle};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;

/// `--scenario NAME` and the presets' parameters (`--rotor`, `--delta`, `--at`, `--from`,
/// `--to`, `--duration`): `quad_engine::scenario::preset`'s, the ones the `fault-injector`
/// subcommands take; or `--scenario-file FILE`, a scenario file as `fault-injector scenario`
/// reads it (not both); and the plant effects (`--effect NAME=VALUE`, `--published-effects`),
/// which change the file's `[effects]`.
#[derive(clap::Args, Clone, Debug)]
pub struct ScenarioArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    #[command(flatten)]
    pub effects: EffectArgs,
    /// A scenario file (TOML, as `fault-injector scenario FILE` reads it) instead of a preset.
    #[arg(
        long,
        value_name = "FILE",
        conflicts_with_all = PresetArgs::arg_ids()
    )]
    pub scenario_file: Option<PathBuf>,
}

impl ScenarioArgs {
    /// The scenario the arguments name: the file's, else the preset's, with the effects the
    /// options make of its own.
    pub fn build(&self) -> Result<Scenario> {
        let mut s = match &self.scenario_file {
            Some(f) => quad_engine::scenario::file::load(f)?,
            None => self.preset.scenario()?,
        };
        s.effects = self.effects.effects_on(s.effects)?;
        Ok(s)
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
    /// The controller sleeps until this many microseconds before each state is due, then
    /// busy-polls for it (`controller run --wake-before-us`).
    #[arg(long)]
    pub controller_wake_before_us: Option<u64>,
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
    /// Hold the CPU latency limit (/dev/cpu_dma_latency) at 0 us: idle CPUs poll instead of
    /// halting (`plant --poll-idle`; `bench loop` holds it for its baselines too).
    #[arg(long)]
    pub poll_idle: bool,
}

impl RtArgs {
    pub fn settings(&self) -> Result<crate::timing::settings::LoopSettings> {
        Ok(crate::timing::settings::LoopSettings {
            plant_wait: self.wait.parse().map_err(anyhow::Error::msg)?,
            spin_margin_us: self.spin_margin_us.min(1000),
            controller_spin: self.spin_controller,
            controller_wake_before_us: self.controller_wake_before_us,
            plant_fifo: self.fifo,
            controller_fifo: self.controller_fifo.or(self.fifo.map(|p| (p - 1).max(1))),
            plant_cpu: self.plant_cpu,
            controller_cpu: self.controller_cpu,
            mlockall: self.mlockall,
            poll_idle: self.poll_idle,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_command_line_s_effects_change_the_scenario_s_own() {
        use clap::Parser;
        use quad_engine::plant::effects::Effects;
        #[derive(Parser)]
        struct Cli {
            #[command(flatten)]
            scenario: ScenarioArgs,
        }
        let dir = std::env::temp_dir().join(format!("bench-effects-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("s.toml");
        std::fs::write(
            &file,
            "duration = 1.0\n[effects]\nnoise_rate = 0.002\nseed = 4\n",
        )
        .unwrap();
        let build = |extra: &[&str]| {
            let mut argv = vec!["x", "--scenario-file", file.to_str().unwrap()];
            argv.extend(extra);
            Cli::try_parse_from(argv).unwrap().scenario.build()
        };
        let own = build(&[]).unwrap().effects;
        assert_eq!((own.noise.rate, own.seed), (0.002, 4));
        let changed = build(&["--effect", "seed=9", "--effect", "rotor_tau=0.02"])
            .unwrap()
            .effects;
        assert_eq!(
            (changed.noise.rate, changed.seed, changed.rotor.tau),
            (0.002, 9, [0.02; 4])
        );
        let published = build(&["--published-effects"]).unwrap().effects;
        assert_eq!(published, Effects::published());
        let e = build(&["--effect", "turbulence=1", "--effect", "wind_speed=0"]).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("plant effect `turbulence`: needs a mean wind"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
