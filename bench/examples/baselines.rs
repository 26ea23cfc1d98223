//! Measures this machine's timing limits with [`bench::timing::baseline`]: the bare timer with each wait
//! strategy, then the raw iceoryx2 ping-pong blocking (the plant's `sleep` and `hybrid` waits
//! against a blocking echo, one round trip per 1 ms deadline, then back to back as the lockstep
//! loop runs) and spinning (both sides busy-poll, per deadline and back to back). Prints p50 /
//! p99 / p99.9 / max in microseconds.
//!
//! ```sh
//! cargo build --release -p bench        # builds target/release/ipc-echo
//! cargo run --release -p bench --example baselines -- --seconds 10 --fifo 80 --cpu 1 --echo-cpu 0
//! ```

use anyhow::Result;
use bench::timing::baseline::{
    Pacing, PingPongConfig, PingPongResult, Placement, TimerConfig, bare_timer_run, ping_pong,
    ticks_in,
};
use bench::timing::latency::{Latency, save_hgrm, us_row};
use clap::Parser;
use hdrhistogram::Histogram;
use plant::realtime::WaitStrategy;
use std::path::PathBuf;
use std::time::Duration;

#[global_allocator]
static A: counting_alloc::CountingAllocator = counting_alloc::CountingAllocator;

/// The machine baselines.
#[derive(Parser)]
struct Args {
    /// Length of each measurement, s.
    #[arg(long, default_value_t = 10.0)]
    seconds: f64,
    /// SCHED_FIFO priority of the timer and pinger threads (the echo gets one less).
    #[arg(long)]
    fifo: Option<i32>,
    /// Pin the timer and pinger threads to this CPU.
    #[arg(long)]
    cpu: Option<usize>,
    /// Pin the echo to this CPU.
    #[arg(long)]
    echo_cpu: Option<usize>,
    /// mlockall on both sides.
    #[arg(long)]
    mlockall: bool,
    /// The ipc-echo executable (default: next to this one or one directory up).
    #[arg(long)]
    echo: Option<PathBuf>,
    /// Also write every histogram as DIR/<name>.hgrm.
    #[arg(long)]
    hgrm: Option<PathBuf>,
}

/// Prints one table row; with `--hgrm`, saves the histogram as `<key>.hgrm`.
fn row(label: &str, key: &str, h: &Histogram<u64>, a: &Args) -> Result<()> {
    println!("{label:<34} {}", us_row(&Latency::of(h)));
    if let Some(dir) = &a.hgrm {
        let file: String = key
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
            .collect();
        save_hgrm(dir, &file, h)?;
    }
    Ok(())
}

fn main() -> Result<()> {
    let a = Args::parse();
    let ticks = ticks_in(
        Duration::from_secs_f64(a.seconds),
        bench::timing::baseline::PERIOD_NS,
    );
    let here = Placement {
        fifo: a.fifo,
        cpu: a.cpu,
        mlockall: a.mlockall,
    };
    let echo = Placement {
        fifo: a.fifo.map(|p| (p - 1).max(1)),
        cpu: a.echo_cpu,
        mlockall: a.mlockall,
    };
    println!("{ticks} ticks of 1 ms each; p50 / p99 / p99.9 / max, us");
    println!(
        "{:<34} {:>9} {:>9} {:>9} {:>10}",
        "", "p50", "p99", "p99.9", "max"
    );
    for wait in [
        WaitStrategy::Hybrid,
        WaitStrategy::Sleep,
        WaitStrategy::Spin,
    ] {
        let mut cfg = TimerConfig::new(wait, ticks);
        cfg.placement = here;
        let r = bare_timer_run(&cfg)?;
        let label = format!("timer {wait} lateness");
        row(&label, &label, &r.lateness, &a)?;
        println!(
            "    ({}; {} early wakes, {} allocations in the loop)",
            r.placement, r.early_wakes, r.loop_allocations
        );
    }
    let runs = [
        (
            "blocking, pinger sleep",
            WaitStrategy::Sleep,
            false,
            Pacing::Deadlines,
        ),
        (
            "blocking, pinger hybrid",
            WaitStrategy::Hybrid,
            false,
            Pacing::Deadlines,
        ),
        (
            "blocking, back to back",
            WaitStrategy::Sleep,
            false,
            Pacing::BackToBack,
        ),
        ("spinning", WaitStrategy::Spin, true, Pacing::Deadlines),
        (
            "spinning, back to back",
            WaitStrategy::Spin,
            true,
            Pacing::BackToBack,
        ),
    ];
    for (name, wait, spin, pacing) in runs {
        let mut cfg = PingPongConfig::new(wait, ticks);
        cfg.pacing = pacing;
        cfg.echo_spin = spin;
        cfg.pinger = here;
        cfg.echo = echo;
        cfg.echo_exe = a.echo.clone();
        report(name, &ping_pong(&cfg)?, &a)?;
    }
    Ok(())
}

fn report(name: &str, r: &PingPongResult, a: &Args) -> Result<()> {
    println!("ping-pong {name}:");
    let last = if r.pacing == Pacing::BackToBack {
        "reply -> next state"
    } else {
        "publish lateness"
    };
    for (label, h) in [
        ("round trip", &r.round_trip),
        ("state -> echo", &r.state_delivery),
        ("echo -> reply", &r.command_delivery),
        (last, &r.publish_lateness),
    ] {
        row(
            &format!("  {label}"),
            &format!("pingpong {name} {label}"),
            h,
            a,
        )?;
    }
    println!(
        "    ({} late replies; pinger: {}; {}; {} allocations in the loop)",
        r.late_replies, r.pinger_placement, r.echo_report, r.loop_allocations
    );
    Ok(())
}
