//! The `bench` command: in-process runs, fault-threshold searches and timing.

use anyhow::{Context, Result, bail};
use bench::metrics::{StabilityCriteria, summarise, verdict};
use bench::runner::{RunConfig, run};
use bench::threshold::{ThresholdSearch, search};
use clap::{Parser, Subcommand, ValueEnum};
use controller::cli::L1Args;
use controller::design::Weights;
use controller::{Algorithm, Design};
use fault_injector::Scenario;
use quad_wire::{TickRecord, Vehicle};
use serde_json::json;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::time::Instant;

/// Experiments on the L1 fault-tolerant quadrotor.
#[derive(Parser)]
#[command(
    version,
    about,
    after_help = "Examples:\n  bench run --controller lqri --scenario hover-fault --rotor 1 --delta 0.4 --csv run.csv\n  bench threshold --controller lqri --rotor 1 --json"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum Preset {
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
struct ScenarioArgs {
    /// Scenario preset.
    #[arg(long, value_enum, default_value = "hover-fault")]
    scenario: Preset,
    /// Faulty rotor (1-4).
    #[arg(long, default_value_t = 1)]
    rotor: usize,
    /// Fraction of thrust/torque left on the faulty rotor, in (0, 1].
    #[arg(long, default_value_t = 0.4, allow_negative_numbers = true)]
    delta: f64,
    /// Fault time for hover-fault, s.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    at: f64,
    /// Fault start for intermittent, s.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    from: f64,
    /// Fault end for intermittent, s.
    #[arg(long, default_value_t = 3.0, allow_negative_numbers = true)]
    to: f64,
    /// Run length, s.
    #[arg(long, default_value_t = 20.0, allow_negative_numbers = true)]
    duration: f64,
}

impl ScenarioArgs {
    fn build(&self) -> Result<Scenario, String> {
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

#[derive(Subcommand)]
enum Command {
    /// Run one scenario in-process and print a summary (optionally write every tick as CSV).
    #[command(
        after_help = "Example:\n  bench run --controller lqri --scenario hover-fault --rotor 1 --delta 0.4 --csv run.csv"
    )]
    Run {
        /// Control algorithm (lqr, lqri, l1).
        #[arg(long, default_value = "lqri")]
        controller: Algorithm,
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// Write one CSV row per tick to this file.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Print the summary as JSON.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        l1: L1Args,
    },
    /// Bisect for the deepest stable fault of one rotor from hover (paper 5.1).
    #[command(after_help = "Example:\n  bench threshold --controller lqri --rotor 1 --json")]
    Threshold {
        #[arg(long, default_value = "lqri")]
        controller: Algorithm,
        #[arg(long, default_value_t = 1)]
        rotor: usize,
        /// Bracket width at which to stop.
        #[arg(long, default_value_t = 0.001)]
        resolution: f64,
        /// Run length per trial, s.
        #[arg(long, default_value_t = 20.0)]
        duration: f64,
        /// Delay every command by this many ticks (robustness probe).
        #[arg(long, default_value_t = 0)]
        delay_ticks: usize,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        l1: L1Args,
    },
    /// Time in-process runs of a scenario (median and percentiles of wall time).
    #[command(after_help = "Example:\n  bench speed --controller lqri --runs 50")]
    Speed {
        #[arg(long, default_value = "lqri")]
        controller: Algorithm,
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// Number of timed runs.
        #[arg(long, default_value_t = 30)]
        runs: usize,
        #[command(flatten)]
        l1: L1Args,
    },
    /// Time the hot path per call: the L1 adaptation step, each algorithm's command, the plant
    /// step, beside the cost of reading the clock (HdrHistogram percentiles, ns).
    #[command(after_help = "Example:\n  bench compute --ticks 200000")]
    Compute {
        /// Ticks to time.
        #[arg(long, default_value_t = 100_000)]
        ticks: u64,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        l1: L1Args,
    },
    /// Reproduce the paper's section-5 comparisons in-process: claim-by-claim tables for the
    /// step, hover-fault and intermittent cases on every rotor, and the fault thresholds.
    #[command(after_help = "Example:\n  bench compare --sweep --json compare.json")]
    Compare {
        /// Also sweep the L1 threshold over k, Gamma and the eta_2m / discretisation choices.
        #[arg(long)]
        sweep: bool,
        /// Write every number as JSON to this file.
        #[arg(long)]
        json: Option<PathBuf>,
        #[command(flatten)]
        l1: L1Args,
    },
}

fn main() {
    let cli = quad_wire::cli::parse_or_exit::<Cli>("bench");
    if let Err(e) = dispatch(cli) {
        quad_wire::cli::fail("bench", &format!("{e:#}"));
    }
}

fn design(l1: &L1Args) -> Result<Design> {
    Ok(Design::with_params(
        &Vehicle::DRAGANFLY_X_PRO,
        Weights::default(),
        l1.params(),
    )?)
}

fn dispatch(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run {
            controller,
            scenario,
            csv,
            json,
            l1,
        } => {
            let scenario = scenario.build().map_err(anyhow::Error::msg)?;
            // Open the CSV before running so an unwritable path fails fast.
            let mut out = match &csv {
                Some(p) => {
                    Some(BufWriter::new(File::create(p).with_context(|| {
                        format!("cannot write CSV file {}", p.display())
                    })?))
                }
                None => None,
            };
            let d = design(&l1)?;
            let started = Instant::now();
            let records = run(&d, &scenario, &RunConfig::new(controller));
            let elapsed = started.elapsed();
            if let (Some(w), Some(p)) = (out.as_mut(), &csv) {
                write_csv(w, &records).with_context(|| format!("writing {}", p.display()))?;
            }
            let from = scenario.first_fault_tick().unwrap_or(0);
            let summary = summarise(&records, from, d.vehicle.u_max());
            let v = verdict(&records, &StabilityCriteria::default());
            if json {
                let j = json!({
                    "controller": controller.name(), "scenario": scenario.name,
                    "ticks": records.len(), "verdict": v, "summary_from_tick": from,
                    "summary": summary, "wall_seconds": elapsed.as_secs_f64(),
                });
                println!("{}", serde_json::to_string_pretty(&j)?);
            } else {
                println!(
                    "{} on {}: {} ticks ({:.1} s simulated) in {:.1} ms; verdict {:?}",
                    controller,
                    scenario.name,
                    records.len(),
                    records.len() as f64 / 1000.0,
                    elapsed.as_secs_f64() * 1e3,
                    v
                );
                let p = summary.peak_error;
                println!(
                    "peak |error| from t = {:.3} s: X {:.4} m, Y {:.4} m, Z {:.4} m, psi {:.4} rad; peak voltage {:.2?} V",
                    from as f64 / 1000.0,
                    p[0],
                    p[1],
                    p[2],
                    p[3],
                    summary.peak_voltage
                );
            }
        }
        Command::Threshold {
            controller,
            rotor,
            resolution,
            duration,
            delay_ticks,
            json,
            l1,
        } => {
            quad_wire::check_rotor(rotor).map_err(anyhow::Error::msg)?;
            if !(resolution > 0.0 && resolution < 0.5) {
                bail!("--resolution must be in (0, 0.5), got {resolution}");
            }
            let s = ThresholdSearch {
                rotor,
                resolution,
                duration,
                ..Default::default()
            };
            let d = design(&l1)?;
            let cfg = RunConfig {
                delay_ticks,
                ..RunConfig::new(controller)
            };
            let t = search(&d, &cfg, &s).map_err(anyhow::Error::msg)?;
            if json {
                let j = json!({
                    "controller": controller.name(), "rotor": rotor, "resolution": resolution,
                    "stable": t.stable, "unstable": t.unstable,
                    "physical_limit": d.vehicle.physical_delta_limit(),
                    "criteria": s.criteria, "trials": t.trials,
                });
                println!("{}", serde_json::to_string_pretty(&j)?);
            } else {
                match t.unstable {
                    Some(u) => println!(
                        "{controller}, rotor {rotor}: stable at delta = {:.4}, unstable at {:.4}",
                        t.stable, u
                    ),
                    None => println!(
                        "{controller}, rotor {rotor}: stable down to delta = {:.4}",
                        t.stable
                    ),
                }
            }
        }
        Command::Speed {
            controller,
            scenario,
            runs,
            l1,
        } => {
            if runs == 0 {
                bail!("--runs must be at least 1");
            }
            let scenario = scenario.build().map_err(anyhow::Error::msg)?;
            let d = design(&l1)?;
            let cfg = RunConfig::new(controller);
            let mut us = Vec::with_capacity(runs);
            let mut sink = 0.0;
            for _ in 0..runs {
                let t0 = Instant::now();
                bench::runner::run_with(&d, &scenario, &cfg, |r| sink += r.x[8]);
                us.push(t0.elapsed().as_secs_f64() * 1e3);
            }
            us.sort_by(f64::total_cmp);
            let pct = |p: f64| us[((us.len() - 1) as f64 * p).round() as usize];
            println!(
                "{} on {} ({} ticks), {} runs: wall time median {:.2} ms, p90 {:.2} ms, max {:.2} ms ({:.0}x real time at the median) [checksum {:.3e}]",
                controller,
                scenario.name,
                scenario.duration_ticks,
                runs,
                pct(0.5),
                pct(0.9),
                pct(1.0),
                scenario.duration_ticks as f64 / pct(0.5),
                sink
            );
        }
        Command::Compute { ticks, json, l1 } => {
            if ticks == 0 {
                bail!("--ticks must be at least 1");
            }
            let d = design(&l1)?;
            let timings = bench::compute::time_hot_path(&d, ticks).map_err(anyhow::Error::msg)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&timings)?);
            } else {
                println!(
                    "{:<52} {:>8} {:>8} {:>8} {:>8} {:>10}",
                    "ns per call", "p50", "p90", "p99", "p99.9", "max"
                );
                for t in &timings {
                    println!(
                        "{:<52} {:>8} {:>8} {:>8} {:>8} {:>10}",
                        t.what, t.p50_ns, t.p90_ns, t.p99_ns, t.p999_ns, t.max_ns
                    );
                }
            }
        }
        Command::Compare { sweep, json, l1 } => {
            let out = match &json {
                Some(p) => Some(
                    File::create(p)
                        .with_context(|| format!("cannot write JSON file {}", p.display()))?,
                ),
                None => None,
            };
            let d = design(&l1)?;
            let report = bench::report::compare(&d, sweep).map_err(anyhow::Error::msg)?;
            print!("{}", report.markdown());
            if let (Some(f), Some(p)) = (out, &json) {
                serde_json::to_writer_pretty(BufWriter::new(f), &report)
                    .with_context(|| format!("writing {}", p.display()))?;
            }
        }
    }
    Ok(())
}

fn write_csv(w: &mut impl Write, records: &[TickRecord]) -> std::io::Result<()> {
    writeln!(w, "{}", TickRecord::csv_header())?;
    for r in records {
        r.write_csv(w)?;
        writeln!(w)?;
    }
    w.flush()
}
