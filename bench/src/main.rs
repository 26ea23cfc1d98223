//! The `bench` command: parses the command line and dispatches to `bench::cli`, where each
//! subcommand lives.

use anyhow::Result;
use bench::cli;
use clap::{Parser, Subcommand};

/// Counts heap allocations per thread, so the timing benches can report allocations per call.
#[global_allocator]
static ALLOCATOR: counting_alloc::CountingAllocator = counting_alloc::CountingAllocator;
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

#[derive(Subcommand)]
enum Command {
    /// Run one scenario in-process and print a summary (optionally write every tick as CSV).
    #[command(
        after_help = "Example:\n  bench run --controller lqri --scenario hover-fault --rotor 1 --delta 0.4 --csv run.csv"
    )]
    Run(cli::run::RunArgs),
    /// Bisect for the deepest stable fault of one rotor from hover (paper 5.1).
    #[command(after_help = "Example:\n  bench threshold --controller lqri --rotor 1 --json")]
    Threshold(cli::run::ThresholdArgs),
    /// The main job: start plant, controller and fault-injector as separate processes, run a
    /// scenario over iceoryx2 at 1 kHz, optionally swap the controller mid-run, and summarise the
    /// plant's log.
    #[command(
        after_help = "Examples:\n  bench cosim --controller lqri --scenario hover-fault --rotor 1 --delta 0.4 --check\n  bench cosim --clock realtime --wait hybrid --scenario hover --duration 10\n  bench cosim --scenario intermittent --swap 5:lqr --swap 10:lqri"
    )]
    Cosim(cli::cosim::CosimArgs),
    /// List the co-simulation's iceoryx2 services that exist now (what `iox2 service list`
    /// shows), of one domain or of all.
    #[command(after_help = "Example:\n  bench services --domain quad")]
    Services {
        #[arg(long)]
        domain: Option<String>,
    },
    /// Time in-process runs of a scenario (median and percentiles of wall time).
    #[command(after_help = "Example:\n  bench speed --controller lqri --runs 50")]
    Speed(cli::run::SpeedArgs),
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
    Compare(cli::run::CompareArgs),
    /// Reproduce the paper end to end: every section-5 experiment through the three processes
    /// in lockstep, the fault thresholds and the fault-tolerance map (parallel bisection), the
    /// figures (PNG, Figs. 6-13 and the map), the per-tick CSVs and report.md, claim by claim.
    #[command(after_help = "Example:\n  bench paper --out paper-out")]
    Paper(cli::paper::PaperArgs),
    /// A Monte Carlo fault campaign on every core (random rotor faults, model uncertainty,
    /// delays, controllers, from a campaign file), its rows in a Parquet file; or, with
    /// --report, the probability of loss of control against fault depth, with Wilson 95 %
    /// intervals, as figures and tables.
    #[command(
        after_help = "Examples:\n  bench campaign campaign/examples/rotor-faults.toml --cases 20000 --seed 1 --out results.parquet\n  bench campaign --report results.parquet --out report/"
    )]
    Campaign(cli::campaign::CampaignArgs),
    /// A live terminal view of a running co-simulation (read only): tick, clock, controller,
    /// faults, position error, loop latency and misses. Leave with q or Ctrl-C.
    #[command(after_help = "Example:\n  bench watch --domain quad")]
    Watch(cli::paper::WatchArgs),
}

fn main() {
    let cli = quad_cli::parse_or_exit::<Cli>("bench");
    if let Err(e) = dispatch(cli) {
        quad_cli::fail("bench", &format!("{e:#}"));
    }
}

fn dispatch(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run(a) => cli::run::cmd_run(a),
        Command::Threshold(a) => cli::run::cmd_threshold(a),
        Command::Cosim(a) => cli::cosim::cmd_cosim(a),
        Command::Services { domain } => cli::run::cmd_services(domain),
        Command::Speed(a) => cli::run::cmd_speed(a),
        Command::Step(a) => cli::timing::cmd_step(a),
        Command::Compare(a) => cli::run::cmd_compare(a),
        Command::Lockstep(a) => cli::timing::cmd_lockstep(a),
        Command::Loop(a) => cli::timing::cmd_loop(a),
        Command::Paper(a) => cli::paper::cmd_paper(a),
        Command::Campaign(a) => cli::campaign::cmd_campaign(a),
        Command::Watch(a) => cli::paper::cmd_watch(a),
    }
}
