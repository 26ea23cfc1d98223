//! The machine baselines run for real, briefly: the bare timer and the iceoryx2 ping-pong with
//! a real `ipc-echo` child, paced at deadlines, back to back, and as the timer with the echo
//! answering. Only sanity bounds (sample counts, positive values, a median round
//! trip under one period): this machine is shared and noisy, so no timing thresholds.

use bench::timing::baseline::{
    BaselineError, ECHO_READY, Pacing, PingPongConfig, PingPongResult, TimerConfig, allowed_cpus,
    bare_timer, bare_timer_run, ping_pong,
};
use bench::timing::latency::Latency;
use plant::realtime::WaitStrategy;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// One measurement at a time: two spinning loops would compete for this machine's two cores.
static SERIAL: Mutex<()> = Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

fn echo_exe() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_ipc-echo"))
}

/// Whether process `pid` still exists (a zombie, not yet reaped, would).
fn exists(pid: u32) -> bool {
    Path::new(&format!("/proc/{pid}")).exists()
}

#[test]
fn the_bare_timer_records_every_deadline_of_each_strategy() {
    let _one = serial();
    for wait in [
        WaitStrategy::Sleep,
        WaitStrategy::Hybrid,
        WaitStrategy::Spin,
    ] {
        let run = bare_timer_run(&TimerConfig::new(wait, 200)).unwrap();
        let l = Latency::of(&run.lateness);
        assert_eq!(l.samples, 200, "{wait}: {l:?}");
        assert!(l.min_ns >= 1 && l.max_ns >= l.p50_ns, "{wait}: {l:?}");
        assert!(run.placement.complete(), "{wait}: {}", run.placement);
        assert_eq!(run.loop_allocations, 0, "{wait}: the timer loop allocated");
    }
    // The plain form returns the same histogram.
    let h = bare_timer(&TimerConfig::new(WaitStrategy::Hybrid, 50)).unwrap();
    assert_eq!(h.len(), 50);
}

fn check_ping_pong(r: &PingPongResult, trips: u64, mode: &str) {
    for (name, h) in [
        ("round trip", &r.round_trip),
        ("state delivery", &r.state_delivery),
        ("command delivery", &r.command_delivery),
        ("publish lateness", &r.publish_lateness),
    ] {
        let l = Latency::of(h);
        assert_eq!(l.samples, trips, "{name}: {l:?}");
        assert!(l.min_ns >= 1, "{name}: {l:?}");
    }
    let rt = Latency::of(&r.round_trip);
    assert!(rt.p50_ns < 1_000_000, "median round trip {} ns", rt.p50_ns);
    // Each one-way time is part of its round trip, so no quantile of it can be larger.
    for one_way in [&r.state_delivery, &r.command_delivery] {
        let l = Latency::of(one_way);
        assert!(
            l.p50_ns <= rt.p50_ns && l.max_ns <= rt.max_ns,
            "{l:?} {rt:?}"
        );
    }
    assert!(
        r.echo_report.starts_with(ECHO_READY) && r.echo_report.contains(mode),
        "{}",
        r.echo_report
    );
    assert!(r.domain.starts_with("baseline-"), "{}", r.domain);
    assert!(
        !exists(r.echo_pid),
        "ipc-echo {} is still there",
        r.echo_pid
    );
    assert!(
        quad_wire::ipc::list_services(&r.domain).is_empty(),
        "services left behind: {:?}",
        quad_wire::ipc::list_services(&r.domain)
    );
}

#[test]
fn ping_pong_with_a_sleeping_pinger_and_a_blocking_echo() {
    let _one = serial();
    let mut cfg = PingPongConfig::new(WaitStrategy::Sleep, 200);
    cfg.echo_exe = Some(echo_exe());
    let r = ping_pong(&cfg).unwrap();
    check_ping_pong(&r, 200, "blocking");
    // iceoryx2 0.10 allocates one `Arc` per loaned sample (one send per round trip); the
    // pinger's own code adds nothing but, at most, a one-off in iceoryx2's first waits.
    assert!(
        r.loop_allocations <= 200 + 2,
        "the pinger's loop allocated {} times in 200 round trips",
        r.loop_allocations
    );
}

/// Both sides busy-poll, each pinned to a CPU of its own: two spinners sharing one CPU wait
/// for each other's time slices (a 12 ms median round trip here), which is a placement error,
/// not a property of the transport.
#[test]
fn ping_pong_spinning_on_both_sides() {
    let cpus = allowed_cpus();
    let [echo_cpu, pinger_cpu, ..] = cpus[..] else {
        eprintln!("skipped: spinning on both sides needs two CPUs, this thread may use {cpus:?}");
        return;
    };
    let _one = serial();
    let mut cfg = PingPongConfig::new(WaitStrategy::Spin, 100);
    cfg.warmup = 20;
    cfg.echo_spin = true;
    cfg.pinger.cpu = Some(pinger_cpu);
    cfg.echo.cpu = Some(echo_cpu);
    cfg.echo_exe = Some(echo_exe());
    let r = ping_pong(&cfg).unwrap();
    check_ping_pong(&r, 100, "busy-polling");
    assert!(r.pinger_placement.complete(), "{}", r.pinger_placement);
    assert!(
        r.echo_report.contains(&format!("pinned to CPU {echo_cpu}")),
        "{}",
        r.echo_report
    );
}

#[test]
fn back_to_back_round_trips_have_no_deadlines_and_no_late_replies() {
    let _one = serial();
    let mut cfg = PingPongConfig::new(WaitStrategy::Sleep, 300);
    cfg.pacing = Pacing::BackToBack;
    // Paced, 300 round trips 100 ms apart would take 30 s; back to back the period is unused.
    cfg.period_ns = 100_000_000;
    cfg.echo_exe = Some(echo_exe());
    let t0 = std::time::Instant::now();
    let r = ping_pong(&cfg).unwrap();
    let took = t0.elapsed();
    check_ping_pong(&r, 300, "blocking");
    assert_eq!(
        (r.pacing, r.replies, r.late_replies),
        (Pacing::BackToBack, 300, 0)
    );
    assert!(took < std::time::Duration::from_secs(15), "{took:?}");
}

#[test]
fn the_timer_with_an_answering_echo_records_only_the_lateness() {
    let _one = serial();
    let mut cfg = PingPongConfig::new(WaitStrategy::Hybrid, 200);
    cfg.pacing = Pacing::TimerOnly;
    cfg.echo_exe = Some(echo_exe());
    let r = ping_pong(&cfg).unwrap();
    assert_eq!(r.publish_lateness.len(), 200);
    // Every state was answered (the echo ran as the controller's stand-in), and no round
    // trip was timed: the timer did not wait for a reply.
    assert_eq!(r.replies, 200);
    for h in [&r.round_trip, &r.state_delivery, &r.command_delivery] {
        assert!(h.is_empty(), "{} samples", h.len());
    }
    assert!(r.echo_report.contains("blocking"), "{}", r.echo_report);
    assert!(
        !exists(r.echo_pid),
        "ipc-echo {} is still there",
        r.echo_pid
    );
    assert!(quad_wire::ipc::list_services(&r.domain).is_empty());
}

#[test]
fn an_echo_that_fails_to_start_is_reported_with_its_stderr() {
    // `sleep` refuses the echo's arguments and exits at once, before any ready line.
    let mut cfg = PingPongConfig::new(WaitStrategy::Sleep, 10);
    cfg.echo_exe = Some(PathBuf::from("/bin/sleep"));
    match ping_pong(&cfg) {
        Err(BaselineError::EchoExited {
            when,
            status,
            stderr,
        }) => {
            assert_eq!(when, "before it was ready");
            assert!(!status.success() && !stderr.is_empty(), "{status} {stderr}");
        }
        other => panic!("expected EchoExited, got {other:?}"),
    }
}

/// The processes whose command line contains `needle`.
fn processes_with(needle: &str) -> Vec<u32> {
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    dir.filter_map(|e| e.ok()?.file_name().to_str()?.parse::<u32>().ok())
        .filter(|pid| {
            std::fs::read(format!("/proc/{pid}/cmdline"))
                .is_ok_and(|c| String::from_utf8_lossy(&c).contains(needle))
        })
        .collect()
}

#[test]
fn an_echo_that_is_not_ready_in_time_is_killed_and_reaped() {
    let domain = format!("baseline-{}-slow", std::process::id());
    let mut cfg = PingPongConfig::new(WaitStrategy::Sleep, 10);
    cfg.echo_exe = Some(echo_exe());
    cfg.domain = Some(domain.clone());
    cfg.start_timeout = std::time::Duration::from_micros(1);
    let e = ping_pong(&cfg).unwrap_err();
    assert!(matches!(e, BaselineError::EchoNotReady { .. }), "{e:?}");
    assert_eq!(processes_with(&domain), Vec::<u32>::new());
}

/// `bench <args> --json`, parsed (the bench binary next to this test's `ipc-echo`).
fn bench_json(args: &[&str]) -> serde_json::Value {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_bench"))
        .args(args)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "bench {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The keys of a JSON object, sorted.
fn keys(v: &serde_json::Value) -> Vec<String> {
    let mut k: Vec<String> = v
        .as_object()
        .unwrap_or_else(|| panic!("not an object: {v}"))
        .keys()
        .cloned()
        .collect();
    k.sort();
    k
}

#[test]
fn lockstep_json_puts_each_modes_round_trip_beside_its_ticks() {
    let _one = serial();
    let j = bench_json(&[
        "lockstep",
        "--duration",
        "0.5",
        "--at",
        "0.2",
        "--runs",
        "1",
    ]);
    let latency_keys = keys(&j["blocking"]["tick"]);
    assert!(
        latency_keys.contains(&"p50_ns".to_string()),
        "{latency_keys:?}"
    );
    for (baseline, mode) in [("blocking_baseline", "blocking"), ("spin_baseline", "spin")] {
        assert_eq!(
            keys(&j[baseline]),
            latency_keys,
            "{baseline}: {}",
            j[baseline]
        );
        // As many round trips as the run had ticks, and the ratio printed from them.
        assert_eq!(
            j[baseline]["samples"],
            j[mode]["tick"]["samples"].as_u64().unwrap() + 1
        );
        let (tick, rt) = (&j[mode]["tick"]["p50_ns"], &j[baseline]["p50_ns"]);
        let ratio = tick.as_f64().unwrap() / rt.as_f64().unwrap();
        let printed = j[mode]["tick_over_round_trip"].as_f64().unwrap();
        assert!((ratio - printed).abs() < 1e-9, "{ratio} vs {printed}");
        assert_eq!(j[mode]["round_trip"], j[baseline]);
        assert!(
            j[mode]["baseline"]
                .as_str()
                .unwrap()
                .contains("back to back")
        );
        assert_eq!(keys(&j[mode]["stages"]["controller"]), latency_keys);
    }
}

#[test]
fn loop_json_says_what_loop_latency_excludes_and_how_the_timer_ran() {
    let _one = serial();
    let j = bench_json(&["loop", "--seconds", "0.5", "--at", "0.2", "--poll-idle"]);
    // Idle polling, asked for, is named with the settings every figure was taken in.
    assert_eq!(j["config"]["settings"]["poll_idle"], true);
    let described = j["config"]["described"].as_str().unwrap();
    assert!(described.contains("; idle CPUs poll; "), "{described}");
    let x = &j["loop_latency_excluded"];
    let excluded = x["missed_ticks"].as_u64().unwrap() + x["unanswered_ticks"].as_u64().unwrap();
    // Every tick is either in loop latency or counted as excluded.
    assert_eq!(
        j["loop_latency"]["samples"].as_u64().unwrap() + excluded,
        j["ticks"].as_u64().unwrap()
    );
    assert!(x["missed_ticks"].as_u64().unwrap() >= j["deadline_misses"].as_u64().unwrap());
    // The timer baseline: both halves (as many wake-ups as the loop's ticks), with the echo
    // standing in for the controller, the canaries running.
    assert_eq!(j["timer_baseline"]["samples"], j["ticks"]);
    let c = &j["config"];
    assert!(
        c["timer_conditions"]
            .as_str()
            .unwrap()
            .contains("interleaved")
    );
    assert!(c["timer_echo"].as_str().unwrap().starts_with(ECHO_READY));
    let stalls = j["machine_stalls"].as_array().unwrap();
    assert_eq!(stalls.len(), allowed_cpus().len().min(8));
    assert!(stalls.iter().all(|s| s["timer_stalls"].is_u64()));
    // A stall is the host's or this kernel's; a miss is the machine's only near one of the
    // host's, on some CPU: no more than the misses, and at least each canary's count.
    let count = |s: &serde_json::Value, k: &str| s[k].as_u64().unwrap();
    assert!(
        stalls
            .iter()
            .all(|s| count(s, "queued_stalls") <= count(s, "stalls"))
    );
    let machine = j["machine_misses"].as_u64().unwrap();
    assert!(machine <= j["deadline_misses"].as_u64().unwrap());
    assert!(
        stalls
            .iter()
            .all(|s| count(s, "misses_during_stalls") <= machine)
    );
}
