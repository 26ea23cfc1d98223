//! The `bench` command: in-process runs, fault-threshold searches and timing.

use anyhow::{Context, Result, bail};
use bench::cosim::{
    Binaries, CosimConfig, Role, Session, first_difference, in_process, log_events, periods,
    round_trips, unique_domain,
};
use bench::metrics::{StabilityCriteria, summarise, verdict};
use bench::runner::{RunConfig, run};
use bench::threshold::{ThresholdSearch, search};
use clap::{Parser, Subcommand, ValueEnum};
use controller::cli::L1Args;
use controller::design::Weights;
use controller::swap::{Swap, SwapSchedule};
use controller::{Algorithm, Design};
use fault_injector::Scenario;
use quad_wire::stats::Summary;
use quad_wire::{TickRecord, Vehicle};
use serde_json::json;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::time::{Duration, Instant};

mod cli;

/// Counts heap allocations per thread, so the timing benches can report allocations per call.
#[global_allocator]
static ALLOCATOR: quad_wire::alloc_counter::CountingAllocator =
    quad_wire::alloc_counter::CountingAllocator;

/// Experiments on the L1 fault-tolerant quadrotor.
#[derive(Parser)]
#[command(
    version,
    about,
    after_help = "Examples:\n  bench cosim --controller lqri --scenario hover-fault --rotor 1 --delta 0.4 --check\n  bench run --controller lqri --scenario hover-fault --rotor 1 --delta 0.4 --csv run.csv\n  bench threshold --controller lqri --rotor 1 --json"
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
    /// The same scenario as `fault-injector` arguments.
    fn injector_args(&self) -> Vec<String> {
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

    fn build(&self) -> Result<Scenario, fault_injector::scenario::ScenarioError> {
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

#[derive(clap::Args)]
struct RunArgs {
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
    /// Swap the controller at a tick boundary: SECONDS:ALGORITHM (repeatable).
    #[arg(long)]
    swap: Vec<Swap>,
    #[command(flatten)]
    l1: L1Args,
}

#[derive(clap::Args)]
struct ThresholdArgs {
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
}

#[derive(clap::Args)]
struct SpeedArgs {
    #[arg(long, default_value = "lqri")]
    controller: Algorithm,
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// Number of timed runs.
    #[arg(long, default_value_t = 30)]
    runs: usize,
    #[command(flatten)]
    l1: L1Args,
}

#[derive(Subcommand)]
enum Command {
    /// Run one scenario in-process and print a summary (optionally write every tick as CSV).
    #[command(
        after_help = "Example:\n  bench run --controller lqri --scenario hover-fault --rotor 1 --delta 0.4 --csv run.csv"
    )]
    Run(RunArgs),
    /// Bisect for the deepest stable fault of one rotor from hover (paper 5.1).
    #[command(after_help = "Example:\n  bench threshold --controller lqri --rotor 1 --json")]
    Threshold(ThresholdArgs),
    /// The main job: start plant, controller and fault-injector as separate processes, run a
    /// scenario over iceoryx2 at 1 kHz, optionally swap the controller mid-run, and summarise the
    /// plant's log.
    #[command(
        after_help = "Examples:\n  bench cosim --controller lqri --scenario hover-fault --rotor 1 --delta 0.4 --check\n  bench cosim --clock realtime --wait hybrid --scenario hover --duration 10\n  bench cosim --scenario intermittent --swap 5:lqr --swap 10:lqri"
    )]
    Cosim(CosimArgs),
    /// List the co-simulation's iceoryx2 services that exist now (what `iox2 service list`
    /// shows), of one domain or of all.
    #[command(after_help = "Example:\n  bench services --domain quad")]
    Services {
        #[arg(long)]
        domain: Option<String>,
    },
    /// Time in-process runs of a scenario (median and percentiles of wall time).
    #[command(after_help = "Example:\n  bench speed --controller lqri --runs 50")]
    Speed(SpeedArgs),
    /// Time the hot path per call on the engine's own code, in the section-5.1 hover fault:
    /// the L1 adaptation step, each algorithm's whole answer, the plant's part of the tick,
    /// beside the cost of reading the clock (HdrHistogram percentiles, ns; allocations per call).
    #[command(
        alias = "compute",
        after_help = "Examples:\n  bench step\n  bench step --calls 2000000 --cpu 1 --fifo 50 --json\n  bench step --hgrm hgrm/"
    )]
    Step(cli::timing::StepArgs),
    /// Real-time factor of the lockstep loop: three processes blocking, three processes
    /// busy-polling, and the in-process runner, on the same scenario; each three-process run
    /// checked bit for bit against the in-process one.
    #[command(
        after_help = "Example:\n  bench lockstep --controller l1 --scenario hover-fault --rotor 1 --delta 0.4\n  bench lockstep --json --hgrm hgrm/"
    )]
    Lockstep(cli::timing::LockstepArgs),
    /// Timing of the real 1 kHz loop (three processes, realtime clock, a rotor fault so that L1
    /// adapts): tick lateness, loop latency, compute, misses by stage, each beside the
    /// machine's limit measured in the same invocation with the same settings (bare timer, raw
    /// iceoryx2 ping-pong).
    #[command(
        after_help = "Examples:\n  bench loop --seconds 10\n  bench loop --seconds 60 --fifo 80 --plant-cpu 1 --controller-cpu 1 --json --hgrm hgrm/"
    )]
    Loop(cli::timing::LoopArgs),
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
    /// Reproduce the paper end to end: every section-5 experiment through the three processes
    /// in lockstep, the fault thresholds and the fault-tolerance map (parallel bisection), the
    /// figures (PNG, Figs. 6-13 and the map), the per-tick CSVs and report.md, claim by claim.
    #[command(after_help = "Example:\n  bench paper --out paper-out")]
    Paper(cli::paper::PaperArgs),
    /// A live terminal view of a running co-simulation (read only): tick, clock, controller,
    /// faults, position error, loop latency and misses. Leave with q or Ctrl-C.
    #[command(after_help = "Example:\n  bench watch --domain quad")]
    Watch(cli::paper::WatchArgs),
}

fn parse_order(s: &str) -> Result<[Role; 3], String> {
    let roles: Vec<Role> = s
        .split(',')
        .map(|n| {
            Role::ALL
                .into_iter()
                .find(|r| r.name() == n.trim())
                .ok_or_else(|| {
                    format!("unknown process '{n}' (expected plant, controller, fault-injector)")
                })
        })
        .collect::<Result<_, _>>()?;
    match roles[..] {
        [a, b, c] if a != b && b != c && a != c => Ok([a, b, c]),
        _ => Err(format!(
            "order must name plant, controller and fault-injector once each, got '{s}'"
        )),
    }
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
        Command::Run(a) => cmd_run(a),
        Command::Threshold(a) => cmd_threshold(a),
        Command::Cosim(a) => cmd_cosim(a),
        Command::Services { domain } => cmd_services(domain),
        Command::Speed(a) => cmd_speed(a),
        Command::Step(a) => cli::timing::cmd_step(a),
        Command::Compare { sweep, json, l1 } => cmd_compare(sweep, json, &l1),
        Command::Lockstep(a) => cli::timing::cmd_lockstep(a),
        Command::Loop(a) => cli::timing::cmd_loop(a),
        Command::Paper(a) => cli::paper::cmd_paper(a),
        Command::Watch(a) => cli::paper::cmd_watch(a),
    }
}

/// Opens `path` for writing (before any long work, so an unwritable path fails fast).
fn create(path: &Option<PathBuf>, what: &str) -> Result<Option<BufWriter<File>>> {
    path.as_ref()
        .map(|p| {
            File::create(p)
                .map(BufWriter::new)
                .with_context(|| format!("cannot write {what} file {}", p.display()))
        })
        .transpose()
}

fn swap_schedule(swaps: &[Swap]) -> Result<SwapSchedule> {
    Ok(SwapSchedule::new(swaps.to_vec())?)
}

fn cmd_run(a: RunArgs) -> Result<()> {
    let scenario = a.scenario.build()?;
    let mut out = create(&a.csv, "CSV")?;
    let d = design(&a.l1)?;
    let mut cfg = RunConfig::new(a.controller);
    cfg.swaps = swap_schedule(&a.swap)?;
    let started = Instant::now();
    let records = run(&d, &scenario, &cfg)?;
    let elapsed = started.elapsed();
    if let (Some(w), Some(p)) = (out.as_mut(), &a.csv) {
        write_csv(w, &records).with_context(|| format!("writing {}", p.display()))?;
    }
    let from = scenario.first_fault_tick().unwrap_or(0);
    let summary = summarise(&records, from, d.vehicle.u_max());
    let v = verdict(&records, &StabilityCriteria::default());
    if a.json {
        let j = json!({
            "controller": a.controller.name(), "scenario": scenario.name,
            "ticks": records.len(), "verdict": v, "summary_from_tick": from,
            "summary": summary, "wall_seconds": elapsed.as_secs_f64(),
        });
        println!("{}", serde_json::to_string_pretty(&j)?);
        return Ok(());
    }
    println!(
        "{} on {}: {} ticks ({:.1} s simulated) in {:.1} ms; verdict: {v}",
        a.controller,
        scenario.name,
        records.len(),
        records.len() as f64 / 1000.0,
        elapsed.as_secs_f64() * 1e3,
    );
    println!("{}", summary.peak_line(from));
    for e in log_events(&records) {
        println!("  {e}");
    }
    Ok(())
}

fn cmd_threshold(a: ThresholdArgs) -> Result<()> {
    quad_wire::check_rotor(a.rotor)?;
    if !(a.resolution > 0.0 && a.resolution < 0.5) {
        bail!("--resolution must be in (0, 0.5), got {}", a.resolution);
    }
    let s = ThresholdSearch {
        rotor: a.rotor,
        resolution: a.resolution,
        duration: a.duration,
        ..Default::default()
    };
    let d = design(&a.l1)?;
    let cfg = RunConfig {
        delay_ticks: a.delay_ticks,
        ..RunConfig::new(a.controller)
    };
    let t = search(&d, &cfg, &s)?;
    let (c, rotor) = (a.controller, a.rotor);
    if a.json {
        let j = json!({
            "controller": c.name(), "rotor": rotor, "resolution": a.resolution,
            "stable": t.stable, "unstable": t.unstable,
            "physical_limit": d.vehicle.physical_delta_limit(),
            "criteria": s.criteria, "trials": t.trials,
        });
        println!("{}", serde_json::to_string_pretty(&j)?);
        return Ok(());
    }
    match t.unstable {
        Some(u) => println!(
            "{c}, rotor {rotor}: stable at delta = {:.4}, unstable at {u:.4}",
            t.stable
        ),
        None => println!("{c}, rotor {rotor}: stable down to delta = {:.4}", t.stable),
    }
    Ok(())
}

fn cmd_services(domain: Option<String>) -> Result<()> {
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

fn cmd_speed(a: SpeedArgs) -> Result<()> {
    if a.runs == 0 {
        bail!("--runs must be at least 1");
    }
    let scenario = a.scenario.build()?;
    let d = design(&a.l1)?;
    let cfg = RunConfig::new(a.controller);
    let mut ms = Vec::with_capacity(a.runs);
    let mut sink = 0.0;
    for _ in 0..a.runs {
        let t0 = Instant::now();
        bench::runner::run_with(&d, &scenario, &cfg, |r| sink += r.x[8])?;
        ms.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    let s = Summary::of(&ms).expect("at least one run");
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
    Ok(())
}

fn cmd_compare(sweep: bool, json: Option<PathBuf>, l1: &L1Args) -> Result<()> {
    let out = create(&json, "JSON")?;
    let d = design(l1)?;
    let report = bench::report::compare(&d, sweep)?;
    print!("{}", report.markdown());
    if let (Some(f), Some(p)) = (out, &json) {
        serde_json::to_writer_pretty(f, &report)
            .with_context(|| format!("writing {}", p.display()))?;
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

/// How the plant and the controller wait and where they run (bench::settings::LoopSettings).
#[derive(clap::Args, Clone)]
struct RtArgs {
    /// How the plant waits. Realtime: for each deadline and command. Lockstep: spin
    /// busy-polls for each command, sleep and hybrid block on the controller's event.
    #[arg(long, default_value = "hybrid", value_parser = ["sleep", "hybrid", "spin"])]
    wait: String,
    /// Realtime, hybrid wait: spin this many microseconds before each deadline.
    #[arg(long, default_value_t = 300)]
    spin_margin_us: u64,
    /// The controller busy-polls for states instead of blocking.
    #[arg(long)]
    spin_controller: bool,
    /// Realtime: SCHED_FIFO priority of the plant (1-99); the controller gets one less unless
    /// --controller-fifo says otherwise.
    #[arg(long)]
    fifo: Option<i32>,
    /// SCHED_FIFO priority of the controller (1-99).
    #[arg(long)]
    controller_fifo: Option<i32>,
    /// Pin the plant's tick loop to this CPU (realtime).
    #[arg(long)]
    plant_cpu: Option<usize>,
    /// Pin the controller's answer loop to this CPU.
    #[arg(long)]
    controller_cpu: Option<usize>,
    /// Realtime: lock the plant's memory (mlockall).
    #[arg(long)]
    mlockall: bool,
}

impl RtArgs {
    fn settings(&self) -> Result<bench::settings::LoopSettings> {
        Ok(bench::settings::LoopSettings {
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
fn checked(settings: &bench::settings::LoopSettings, realtime: bool) -> Result<()> {
    for w in settings.check(realtime)? {
        eprintln!("bench: warning: {w}");
    }
    Ok(())
}

#[derive(clap::Args)]
struct CosimArgs {
    /// Control algorithm active at t = 0.
    #[arg(long, default_value = "lqri")]
    controller: Algorithm,
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// A scenario file (TOML) instead of a preset.
    #[arg(long)]
    scenario_file: Option<PathBuf>,
    /// The plant's clock.
    #[arg(long, default_value = "lockstep", value_parser = ["lockstep", "realtime"])]
    clock: String,
    #[command(flatten)]
    rt: RtArgs,
    /// Lockstep: pace at this real-time factor (0 = as fast as possible).
    #[arg(long, default_value_t = 0.0)]
    rate: f64,
    /// Swap the controller at a tick boundary: SECONDS:ALGORITHM (repeatable, any order, at
    /// most one per tick).
    #[arg(long)]
    swap: Vec<Swap>,
    /// Start order, e.g. fault-injector,controller,plant.
    #[arg(long, default_value = "plant,controller,fault-injector", value_parser = parse_order)]
    order: [Role; 3],
    /// Domain (default: cosim-<pid>, unique to this run).
    #[arg(long)]
    domain: Option<String>,
    /// Copy the plant's per-tick CSV log here.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Also run the in-process runner and compare every tick bit for bit.
    #[arg(long)]
    check: bool,
    /// Give up after this many seconds.
    #[arg(long, default_value_t = 300.0)]
    timeout: f64,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    l1: L1Args,
}

/// The scenario of a `bench cosim`, and the same as `fault-injector` arguments.
fn cosim_scenario(a: &CosimArgs) -> Result<(Scenario, Vec<String>)> {
    Ok(match &a.scenario_file {
        Some(f) => (
            fault_injector::file::load(f)?,
            vec!["scenario".to_string(), f.display().to_string()],
        ),
        None => {
            let s = a.scenario.build()?;
            // The fault-injector would refuse it; say so before starting anything.
            s.check_within_run()?;
            (s, a.scenario.injector_args())
        }
    })
}

/// Where `bench cosim` keeps its runs' files: one `run-<pid>` directory per run under it,
/// removed at the end of the run (also when interrupted), or by the next run if this one was
/// killed.
fn cosim_base_dir() -> PathBuf {
    std::env::temp_dir().join("quad-cosim")
}

/// Checks the options and builds the session's configuration (every check before any start).
fn cosim_config(a: &CosimArgs, injector_args: Vec<String>) -> Result<CosimConfig> {
    if !(a.timeout.is_finite() && a.timeout > 0.0) {
        bail!(
            "--timeout must be a positive number of seconds, got {}",
            a.timeout
        );
    }
    if !(a.rate.is_finite() && a.rate >= 0.0) {
        bail!("--rate must be >= 0, got {}", a.rate);
    }
    // An unwritable --csv fails now, not after the run.
    drop(create(&a.csv, "CSV")?);
    let realtime = a.clock == "realtime";
    let settings = a.rt.settings()?;
    checked(&settings, realtime)?;
    let mut plant_args = settings.plant_args(realtime);
    let mut controller_args = a.l1.to_args();
    controller_args.extend(settings.controller_args());
    if !realtime && a.rate > 0.0 {
        plant_args.extend(["--rate".to_string(), a.rate.to_string()]);
    }
    Ok(CosimConfig {
        bins: Binaries::next_to_current_exe()?,
        domain: a.domain.clone().unwrap_or_else(|| unique_domain("cosim")),
        clock: a.clock.clone(),
        plant_args,
        algorithm: a.controller,
        swaps: swap_schedule(&a.swap)?,
        controller_args,
        injector_args,
        order: a.order,
        stagger: Duration::from_millis(50),
        dir: bench::cosim::run_dir(&cosim_base_dir()),
        keep_log: a.csv.clone(),
        own_controller: None,
    })
}

/// What `bench cosim` learned from the plant's log (facts, not the processes' prose).
#[derive(serde::Serialize)]
struct CosimReport {
    controller: String,
    scenario: String,
    clock: String,
    domain: String,
    ticks: usize,
    misses: usize,
    verdict: bench::metrics::Verdict,
    summary_from_tick: u64,
    summary: bench::metrics::OutputSummary,
    period_ns: Option<Summary>,
    round_trip_ns: Option<Summary>,
    events: Vec<String>,
    identical_to_in_process: Option<bool>,
    first_difference_tick: Option<u64>,
    wall_seconds: f64,
}

impl CosimReport {
    /// Why `--check` fails the command: the run differs from the in-process runner although no
    /// deadline was missed (lockstep never misses; a realtime run without misses applied every
    /// command on time, so it must be the same run too). With misses the plant held commands,
    /// so a difference is expected: said, not failed.
    fn check_failure(&self) -> Option<String> {
        match (self.identical_to_in_process, self.first_difference_tick) {
            (Some(false), Some(k)) if self.misses == 0 => Some(format!(
                "--check: the {} run differs from the in-process runner from tick {k}, with no deadline missed",
                self.clock
            )),
            _ => None,
        }
    }
}

/// `bench cosim`: on SIGINT or SIGTERM it stops its three processes (SIGTERM, then SIGKILL
/// after `bench::cosim::STOP_GRACE`), removes its files and exits non-zero; if it is killed,
/// each process gets SIGTERM from the kernel (`PR_SET_PDEATHSIG`) and the next run removes the
/// files.
fn cmd_cosim(a: CosimArgs) -> Result<()> {
    let (scenario, injector_args) = cosim_scenario(&a)?;
    let cfg = cosim_config(&a, injector_args)?;
    quad_wire::ipc::install_signal_handlers();
    bench::cosim::remove_stale_run_dirs(&cosim_base_dir());
    let dir = cfg.dir.clone();
    let result = run_cosim(&a, &scenario, cfg);
    let _ = std::fs::remove_dir_all(&dir);
    result
}

fn run_cosim(a: &CosimArgs, scenario: &Scenario, cfg: CosimConfig) -> Result<()> {
    let d = design(&a.l1)?;
    let swaps = cfg.swaps.clone();
    if !a.json {
        println!(
            "bench cosim: {} on {} ({} ticks), {} clock, domain {}; starting {}",
            a.controller,
            scenario.name,
            scenario.duration_ticks,
            a.clock,
            cfg.domain,
            a.order.map(Role::name).join(", ")
        );
    }
    let domain = cfg.domain.clone();
    let started = Instant::now();
    let session = Session::start(cfg)?;
    let outcome = session.finish_unless(Duration::from_secs_f64(a.timeout.min(1e6)), || {
        quad_wire::ipc::shutdown_requested().then(quad_wire::ipc::shutdown_signal)
    })?;
    let wall = started.elapsed().as_secs_f64();
    if let Some(what) = outcome.failure() {
        bail!("{what}");
    }
    let records = outcome.records();
    let identical = if a.check {
        let reference = in_process(&d, scenario, a.controller, &swaps)?;
        Some(first_difference(&records, &reference))
    } else {
        None
    };
    if quad_wire::ipc::shutdown_requested() {
        bail!(
            "interrupted by {} after the run (its processes had exited)",
            quad_wire::ipc::shutdown_signal()
        );
    }
    let from = scenario.first_fault_tick().unwrap_or(0);
    let report = CosimReport {
        controller: a.controller.name().to_string(),
        scenario: scenario.name.clone(),
        clock: a.clock.clone(),
        domain,
        ticks: outcome.rows.len(),
        misses: outcome.misses(),
        verdict: verdict(&records, &StabilityCriteria::default()),
        summary_from_tick: from,
        summary: summarise(&records, from, d.vehicle.u_max()),
        period_ns: Summary::of(&periods(&outcome.rows)),
        round_trip_ns: Summary::of(&round_trips(&outcome.rows)),
        events: log_events(&records).iter().map(|e| e.to_string()).collect(),
        identical_to_in_process: identical.map(|d| d.is_none()),
        first_difference_tick: identical.flatten(),
        wall_seconds: wall,
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_cosim(&report);
    }
    match report.check_failure() {
        Some(why) => bail!("{why}"),
        None => Ok(()),
    }
}

fn print_cosim(r: &CosimReport) {
    println!(
        "{} ticks ({:.1} s simulated) in {:.2} s wall, {} deadline misses; verdict: {}",
        r.ticks,
        r.ticks as f64 / 1000.0,
        r.wall_seconds,
        r.misses,
        r.verdict
    );
    println!("{}", r.summary.peak_line(r.summary_from_tick));
    for e in &r.events {
        println!("  {e}");
    }
    if let Some(p) = r.period_ns.map(|p| p.scaled(1e3)) {
        let rtt = match r.round_trip_ns.map(|p| p.scaled(1e3)) {
            Some(t) => format!(
                ": median {:.1} us, p99 {:.1} us, max {:.1} us",
                t.median, t.p99, t.max
            ),
            None => " n/a".into(),
        };
        println!(
            "tick period: median {:.1} us, p99 {:.1} us, max {:.1} us; state -> command round trip{rtt}",
            p.median, p.p99, p.max
        );
    }
    match (r.identical_to_in_process, r.first_difference_tick) {
        (Some(true), _) => println!(
            "in-process runner: bit-identical over all {} ticks",
            r.ticks
        ),
        (Some(false), Some(k)) => println!(
            "in-process runner: differs from tick {k}{}",
            if r.misses > 0 {
                " (expected: the plant held a command at each of its deadline misses)"
            } else {
                ""
            }
        ),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report(clock: &str, misses: usize, first_difference_tick: Option<u64>) -> CosimReport {
        CosimReport {
            controller: "l1".into(),
            scenario: "hover".into(),
            clock: clock.into(),
            domain: "d".into(),
            ticks: 100,
            misses,
            verdict: bench::metrics::Verdict::Stable,
            summary_from_tick: 0,
            summary: Default::default(),
            period_ns: None,
            round_trip_ns: None,
            events: Vec::new(),
            identical_to_in_process: Some(first_difference_tick.is_none()),
            first_difference_tick,
            wall_seconds: 0.1,
        }
    }

    #[test]
    fn check_fails_on_a_difference_without_misses_only() {
        let why = report("lockstep", 0, Some(42)).check_failure().unwrap();
        assert!(
            why.contains("lockstep run differs") && why.contains("tick 42"),
            "{why}"
        );
        assert!(report("realtime", 0, Some(7)).check_failure().is_some());
        assert!(report("realtime", 3, Some(7)).check_failure().is_none());
        assert!(report("lockstep", 0, None).check_failure().is_none());
        let mut unchecked = report("lockstep", 0, None);
        unchecked.identical_to_in_process = None;
        assert!(unchecked.check_failure().is_none());
    }
}
