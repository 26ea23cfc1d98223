//! The machine baselines run for real, briefly: the bare timer and the iceoryx2 ping-pong with
//! a real `ipc-echo` child. Only sanity bounds (sample counts, positive values, a median round
//! trip under one period): this machine is shared and noisy, so no timing thresholds.

use bench::timing::baseline::{
    BaselineError, ECHO_READY, PingPongConfig, PingPongResult, TimerConfig, allowed_cpus,
    bare_timer, bare_timer_run, ping_pong,
};
use bench::timing::latency::Latency;
use plant::realtime::WaitStrategy;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

#[global_allocator]
static A: quad_wire::alloc_counter::CountingAllocator = quad_wire::alloc_counter::CountingAllocator;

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
