//! `bench-report`, run as `bench paper`, `bench compare` and `bench campaign`: parses the
//! command line and dispatches to `quad_report::cli`.

use anyhow::Result;
use clap::{Parser, Subcommand};
use quad_report::cli;

/// The paper's section 5 reproduced, and the Monte Carlo fault campaigns, with their figures.
#[derive(Parser)]
#[command(name = "bench", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Reproduce the paper's section-5 comparisons in-process: claim-by-claim tables for the
    /// step, hover-fault and intermittent cases on every rotor, and the fault thresholds.
    #[command(after_help = "Example:\n  bench compare --sweep --json compare.json")]
    Compare(cli::compare::CompareArgs),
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
}

fn main() {
    let cli = quad_cli::parse_or_exit::<Cli>("bench");
    if let Err(e) = dispatch(cli) {
        quad_cli::fail("bench", &format!("{e:#}"));
    }
}

fn dispatch(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Compare(a) => cli::compare::cmd_compare(a),
        Command::Paper(a) => cli::paper::cmd_paper(a),
        Command::Campaign(a) => cli::campaign::cmd_campaign(a),
    }
}
