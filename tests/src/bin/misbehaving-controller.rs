//! A controller that misbehaves on purpose, for the plant's tests (`tests/tests/sessions/
//! refusals.rs`): it answers every state with the hover squared voltage `v_h^2` (eq. 49) under
//! the outside law's code, except
//! - `--refuse-every N`: the answer to each tick k with `k % N == N - 1` is NaN, which the plant
//!   refuses (`quad_engine::plant::core::check_command`);
//! - `--behind`: it answers state k as if it were state k-1 (always one tick behind; state 0 is
//!   not answered);
//! - `--delay-us D`: it answers each state D microseconds after it took it (slower than a
//!   plant that decides as soon as its other controllers have answered);
//! - `--stop-at K`: from state K on it answers nothing (and stays).
//!
//! ```sh
//! misbehaving-controller --domain D --priority P [--refuse-every N] [--behind] [--delay-us D] [--stop-at K]
//! ```
//!
//! It leaves after the plant's final state (or on SIGINT / SIGTERM).

use quad_engine::Vehicle;
use quad_wire::Algorithm;
use quad_wire::ipc::{self, CommandV1, Domain, STATE_FINAL, monotonic_ns, shutdown_requested};
use std::time::Duration;

/// The command line.
struct Options {
    domain: String,
    priority: u8,
    refuse_every: Option<u64>,
    behind: bool,
    delay: Duration,
    stop_at: u64,
}

fn options() -> Result<Options, String> {
    let mut o = Options {
        domain: ipc::DEFAULT_DOMAIN.into(),
        priority: 1,
        refuse_every: None,
        behind: false,
        delay: Duration::ZERO,
        stop_at: u64::MAX,
    };
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let mut value = || args.next().ok_or(format!("{flag} needs a value"));
        match flag.as_str() {
            "--domain" => o.domain = value()?,
            "--priority" => {
                let v = value()?;
                o.priority = v
                    .parse()
                    .map_err(|_| format!("--priority {v}: not 0-255"))?;
            }
            "--refuse-every" => {
                let v = value()?;
                let n = v.parse().ok().filter(|n| *n > 0);
                o.refuse_every = Some(n.ok_or(format!("--refuse-every {v}: not a count >= 1"))?);
            }
            "--behind" => o.behind = true,
            "--delay-us" => {
                let v = value()?;
                let us = v
                    .parse()
                    .map_err(|_| format!("--delay-us {v}: not a count of us"))?;
                o.delay = Duration::from_micros(us);
            }
            "--stop-at" => {
                let v = value()?;
                o.stop_at = v
                    .parse()
                    .map_err(|_| format!("--stop-at {v}: not a tick"))?;
            }
            _ => {
                return Err(format!(
                    "unknown option {flag} (expected --domain, --priority, --refuse-every, --behind, --delay-us, --stop-at)"
                ));
            }
        }
    }
    Ok(o)
}

fn main() {
    if let Err(e) = options().and_then(|o| run(&o).map_err(|e| e.to_string())) {
        eprintln!("misbehaving-controller: {e}");
        std::process::exit(1);
    }
}

fn run(o: &Options) -> Result<(), Box<dyn std::error::Error>> {
    let d = Domain::join(&o.domain, "controller")?;
    let _claim = d
        .priority_service(o.priority)?
        .publisher_builder()
        .create()
        .map_err(|_| format!("priority {} is taken on domain {}", o.priority, o.domain))?;
    let state = ipc::subscriber(&d.state_service()?, "cannot create the state subscriber")?;
    let command = ipc::publisher(&d.command_service()?, "cannot create the command publisher")?;
    let state_ready = ipc::listener(&d.state_ready_service()?)?;
    let command_ready = ipc::notifier(&d.command_ready_service()?)?;
    let wake_ups = ipc::WakeUps::default();
    let hover = Vehicle::DRAGANFLY_X_PRO.hover_squared_voltage();
    println!(
        "misbehaving-controller: priority {} on domain {}, waiting for the plant",
        o.priority, o.domain
    );
    let mut refused = 0u64;
    while !shutdown_requested() {
        let Some(sample) = state.receive()? else {
            wake_ups.wait(&state_ready, Duration::from_millis(20));
            continue;
        };
        wake_ups.progress();
        let (s, receive_ns) = (*sample, monotonic_ns());
        drop(sample);
        if s.flags & STATE_FINAL != 0 {
            println!(
                "misbehaving-controller: the run ended at tick {}; {refused} answers NaN",
                s.tick
            );
            return Ok(());
        }
        if s.tick >= o.stop_at {
            continue;
        }
        if !o.delay.is_zero() {
            std::thread::sleep(o.delay.saturating_sub(Duration::from_nanos(
                monotonic_ns().saturating_sub(receive_ns),
            )));
        }
        let tick = match (o.behind, s.tick) {
            (true, 0) => continue,
            (true, k) => k - 1,
            (false, k) => k,
        };
        let nan = o.refuse_every.is_some_and(|n| tick % n == n - 1);
        refused += u64::from(nan);
        command.send_copy(CommandV1 {
            tick,
            u: [if nan { f64::NAN } else { hover }; 4],
            controller_id: u64::from(std::process::id()),
            state_publish_ns: s.publish_ns,
            receive_ns,
            publish_ns: monotonic_ns(),
            compute_ns: 0,
            algorithm: Algorithm::Own.code(),
            priority: o.priority,
            flags: 0,
            _pad: [0; 5],
        })?;
        let _ = command_ready.notify();
    }
    Ok(())
}
