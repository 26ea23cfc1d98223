//! `bench run`, `threshold`, `speed` and `services`: the in-process engine and the domain's
//! services.

use super::{ScenarioArgs, create, design, swap_schedule, write_csv};
use anyhow::{Context, Result, bail};
use quad_cli::effects::EffectArgs;
use quad_cli::l1::L1Args;
use quad_cosim::log_events;
use quad_engine::control::Algorithm;
use quad_engine::control::swap::Swap;
use quad_engine::plant::effects::Effects;
use quad_engine::scenario::Scenario;
use quad_engine::sim::metrics::{StabilityCriteria, settled_command_ripple, summarise, verdict};
use quad_engine::sim::runner::{RunConfig, run};
use quad_engine::sim::threshold::{ThresholdSearch, report};
use quad_engine::stats::Summary;
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct RunArgs {
    /// Control algorithm (lqr, lqri, l1).
    #[arg(long, default_value = "lqri")]
    pub controller: Algorithm,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Write one CSV row per tick to this file.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// Swap the controller at a tick boundary: SECONDS:ALGORITHM (repeatable).
    #[arg(long)]
    pub swap: Vec<Swap>,
    /// Delay every command by this many ticks (the hover voltage before the first).
    #[arg(long, default_value_t = 0)]
    pub delay_ticks: usize,
    #[command(flatten)]
    pub l1: L1Args,
}

#[derive(clap::Args)]
pub struct ThresholdArgs {
    #[arg(long, default_value = "lqri")]
    pub controller: Algorithm,
    #[arg(long, default_value_t = 1)]
    pub rotor: usize,
    /// Bracket width at which to stop.
    #[arg(long, default_value_t = 0.001)]
    pub resolution: f64,
    /// Run length per trial, s.
    #[arg(long, default_value_t = 20.0)]
    pub duration: f64,
    /// Delay every command by this many ticks (robustness probe).
    #[arg(long, default_value_t = 0)]
    pub delay_ticks: usize,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub l1: L1Args,
    #[command(flatten)]
    pub effects: EffectArgs,
}

#[derive(clap::Args)]
pub struct SpeedArgs {
    #[arg(long, default_value = "lqri")]
    pub controller: Algorithm,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Number of timed runs.
    #[arg(long, default_value_t = 30)]
    pub runs: usize,
    /// Print the timings as JSON (`median_ms`, `rt_factor`, ...).
    #[arg(long)]
    pub json: bool,
    /// Also time the same scenario with every plant effect off, alternating with the timed runs,
    /// and report the effects' cost: the ratio of the two medians (`effects_cost`).
    #[arg(long)]
    pub versus_off: bool,
    #[command(flatten)]
    pub l1: L1Args,
}

pub fn cmd_run(a: RunArgs) -> Result<()> {
    let scenario = a.scenario.build()?;
    let mut out = create(&a.csv, "CSV")?;
    let d = design(&a.l1)?;
    let mut cfg = RunConfig::new(a.controller);
    cfg.swaps = swap_schedule(&a.swap)?;
    cfg.delay_ticks = a.delay_ticks;
    let started = Instant::now();
    let records = run(&d, &scenario, &cfg)?;
    let elapsed = started.elapsed();
    if let (Some(w), Some(p)) = (out.as_mut(), &a.csv) {
        write_csv(w, &records).with_context(|| format!("writing {}", p.display()))?;
    }
    let from = scenario.first_fault_tick().unwrap_or(0);
    let summary = summarise(&records, from, d.vehicle.u_max());
    let v = verdict(&records, &StabilityCriteria::default());
    let ripple = settled_command_ripple(&records);
    if a.json {
        let j = json!({
            "controller": a.controller.name(), "scenario": scenario.name,
            "ticks": records.len(), "delay_ticks": a.delay_ticks, "verdict": v,
            "summary_from_tick": from,
            "summary": summary, "wall_seconds": elapsed.as_secs_f64(),
            "settled_ripple_v": ripple, "effects": scenario.effects.to_pairs(),
        });
        println!("{}", serde_json::to_string_pretty(&j)?);
        return Ok(());
    }
    println!(
        "{} on {}: {} ticks ({:.1} s simulated) in {:.1} ms; verdict: {v}",
        a.controller,
        scenario.name,
        records.len(),
        quad_wire::Tick(records.len() as u64).seconds(),
        elapsed.as_secs_f64() * 1e3,
    );
    println!("{}", summary.peak_line(from));
    println!(
        "settled command ripple {ripple:.4} V (from 1 s after the last event); plant effects: {}",
        match scenario.effects.to_pairs() {
            p if p.is_empty() => "off".to_string(),
            p => p.join(" "),
        }
    );
    for e in log_events(&records) {
        println!("  {e}");
    }
    Ok(())
}

pub fn cmd_threshold(a: ThresholdArgs) -> Result<()> {
    let s = ThresholdSearch {
        rotor: a.rotor,
        resolution: a.resolution,
        duration: a.duration,
        effects: a.effects.effects()?,
        ..Default::default()
    };
    s.check()?;
    let d = design(&a.l1)?;
    let cfg = RunConfig {
        delay_ticks: a.delay_ticks,
        ..RunConfig::new(a.controller)
    };
    let r = report(&d, &cfg, &s)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
        return Ok(());
    }
    let (c, rotor) = (a.controller, a.rotor);
    match r.unstable {
        Some(u) => println!(
            "{c}, rotor {rotor}: stable at delta = {:.4}, unstable at {u:.4}",
            r.stable
        ),
        None => println!("{c}, rotor {rotor}: stable down to delta = {:.4}", r.stable),
    }
    Ok(())
}

pub fn cmd_services(domain: Option<String>) -> Result<()> {
    if let Some(d) = &domain {
        quad_wire::ipc::check_domain(d)?;
    }
    let list = quad_wire::ipc::list_services_detailed(domain.as_deref());
    if list.is_empty() {
        println!("no quad/ services exist now");
    }
    for (name, pattern) in list {
        println!("{name}  {pattern}");
    }
    Ok(())
}

pub fn cmd_speed(a: SpeedArgs) -> Result<()> {
    if a.runs == 0 {
        bail!("--runs must be at least 1");
    }
    let scenario = a.scenario.build()?;
    let d = design(&a.l1)?;
    let cfg = RunConfig::new(a.controller);
    if a.versus_off && scenario.effects.is_off() {
        bail!("--versus-off needs plant effects to compare (--effect or --published-effects)");
    }
    let without = Scenario {
        effects: Effects::OFF,
        ..scenario.clone()
    };
    let time = |s: &Scenario, sink: &mut f64| -> Result<f64> {
        let t0 = Instant::now();
        quad_engine::sim::runner::run_with(&d, s, &cfg, |r| *sink += r.x[8])?;
        Ok(t0.elapsed().as_secs_f64() * 1e3)
    };
    let (mut ms, mut off_ms) = (Vec::with_capacity(a.runs), Vec::with_capacity(a.runs));
    let (mut sink, mut off_sink) = (0.0, 0.0);
    for _ in 0..a.runs {
        ms.push(time(&scenario, &mut sink)?);
        if a.versus_off {
            off_ms.push(time(&without, &mut off_sink)?);
        }
    }
    let s = Summary::of(&ms).expect("at least one run");
    let off = Summary::of(&off_ms);
    if a.json {
        let mut j = json!({
            "controller": a.controller.name(), "scenario": scenario.name,
            "ticks": scenario.duration_ticks, "runs": a.runs, "median_ms": s.median,
            "p90_ms": s.p90, "max_ms": s.max,
            "rt_factor": scenario.duration_ticks as f64 / s.median, "checksum": sink,
        });
        if let Some(o) = &off {
            j["off_median_ms"] = json!(o.median);
            j["off_p90_ms"] = json!(o.p90);
            j["off_checksum"] = json!(off_sink);
            j["effects_cost"] = json!(s.median / o.median);
        }
        println!("{}", serde_json::to_string_pretty(&j)?);
        return Ok(());
    }
    println!(
        "{} on {} ({} ticks), {} runs: wall time median {:.2} ms, p90 {:.2} ms, max {:.2} ms ({:.0}x real time at the median) [checksum {:.3e}]",
        a.controller,
        scenario.name,
        scenario.duration_ticks,
        a.runs,
        s.median,
        s.p90,
        s.max,
        scenario.duration_ticks as f64 / s.median,
        sink
    );
    if let Some(o) = off {
        println!(
            "with every effect off, alternating: median {:.2} ms, p90 {:.2} ms [checksum {:.3e}]; the effects cost {:.2}x (ratio of the medians)",
            o.median,
            o.p90,
            off_sink,
            s.median / o.median
        );
    }
    Ok(())
}
