//! `ipc-echo`: the echo side of the bench's raw iceoryx2 ping-pong
//! ([`bench::timing::baseline::ping_pong`] starts it as a child process; the pinger is the other side).
//!
//! It serves one domain's `state` and `command` services (the co-simulation's names, payload
//! types and QoS) the way the controller does, minus the control law: it waits for each
//! [`StateV1`] by blocking on the `state_ready` event (or busy-polls with `--spin`), answers it
//! at once with a [`CommandV1`] that echoes the state's tick and publish stamp and carries its
//! own receive and publish stamps, and notifies `command_ready`. `--fifo` and `--cpu` place it
//! as `controller run` would be placed. It prints one `ipc-echo: ready ...` line when its ports
//! exist, and exits on the pinger's final state, on SIGINT/SIGTERM, when its parent dies, or
//! after `--idle-timeout` seconds without a state.
//!
//! ```sh
//! ipc-echo --domain baseline-test --spin --fifo 79 --cpu 1
//! ```

use bench::timing::baseline::{BaselineError, ECHO_READY, EchoArgs, echo_command};
use clap::Parser;
use quad_wire::ipc::{
    self, Domain, STATE_FINAL, StateV1, failed, monotonic_ns, shutdown_requested,
};
use std::io::Write;
use std::process::ExitCode;
use std::time::Duration;

fn main() -> ExitCode {
    let args = EchoArgs::parse();
    match echo(&args) {
        Ok(answered) => {
            println!("ipc-echo: answered {answered} states");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("ipc-echo: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Asks the kernel for SIGTERM (a clean shutdown request, see `Domain::join`) when the parent
/// goes away, so a killed pinger never leaves an echo behind.
fn end_with_parent() {
    // SAFETY: PR_SET_PDEATHSIG takes a signal number by value and no pointers; it only changes
    // which signal this process gets when its parent thread exits.
    unsafe {
        libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
    }
}

/// Answers states until the final one; returns how many were answered.
fn echo(args: &EchoArgs) -> Result<u64, BaselineError> {
    end_with_parent();
    let d = Domain::join(&args.domain, "echo")?;
    let state = d
        .state_service()?
        .subscriber_builder()
        .create()
        .map_err(failed("cannot create the state subscriber"))?;
    let command = d
        .command_service()?
        .publisher_builder()
        .create()
        .map_err(failed("cannot create the command publisher"))?;
    let state_ready = ipc::listener(&d.state_ready_service()?)?;
    let command_ready = ipc::notifier(&d.command_ready_service()?)?;
    let placement = args.placement().apply();
    let mode = if args.spin {
        "busy-polling"
    } else {
        "blocking"
    };
    println!(
        "{ECHO_READY} on domain {}, {mode}, {placement}",
        args.domain
    );
    let _ = std::io::stdout().flush();

    let id = u64::from(std::process::id());
    let idle_ns = (args.idle_timeout.max(0.0) * 1e9) as u64;
    let mut answered = 0;
    let mut last = monotonic_ns();
    while !shutdown_requested() {
        let Some(sample) = state.receive().map_err(failed("receiving the state"))? else {
            if monotonic_ns().saturating_sub(last) > idle_ns {
                println!("ipc-echo: no state for {} s; exiting", args.idle_timeout);
                break;
            }
            if args.spin {
                std::hint::spin_loop();
            } else {
                ipc::wait_for(&state_ready, Duration::from_millis(20));
            }
            continue;
        };
        let receive_ns = monotonic_ns();
        let s: StateV1 = *sample;
        drop(sample);
        if s.flags & STATE_FINAL != 0 {
            break;
        }
        command
            .send_copy(echo_command(id, &s, receive_ns, monotonic_ns()))
            .map_err(failed("publishing the command"))?;
        let _ = command_ready.notify();
        answered += 1;
        last = receive_ns;
    }
    Ok(answered)
}
