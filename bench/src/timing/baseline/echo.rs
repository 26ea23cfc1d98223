//! The echo side of the ping-pong: its command line ([`EchoArgs`]), the messages of one round
//! trip, where its executable is ([`find_echo`]), and the running child ([`EchoChild`], under
//! `quad_cosim`'s supervisor).

use super::placement::Placement;
use super::{BaselineError, ECHO_EXE, ECHO_READY, PERIOD_NS};
use quad_cosim::{Children, CosimError, Output};
use quad_wire::ipc::{CLOCK_REALTIME, CommandV1, NONE, StateV1};
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStderr, ChildStdout, ExitStatus};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// `--idle-timeout`'s default, s.
pub const DEFAULT_IDLE_TIMEOUT: f64 = 10.0;

/// The `ipc-echo` command line, parsed by the echo and written by [`super::ping_pong`] (one
/// definition, so the two sides cannot disagree).
#[derive(Clone, Debug, PartialEq, clap::Parser)]
#[command(
    name = "ipc-echo",
    about = "The echo side of the bench's iceoryx2 ping-pong: answers every StateV1 on a domain with a CommandV1 at once."
)]
pub struct EchoArgs {
    /// Domain whose state/command services to serve (unique to the run).
    #[arg(long)]
    pub domain: String,
    /// Busy-poll for states instead of blocking on the state_ready event.
    #[arg(long)]
    pub spin: bool,
    /// SCHED_FIFO priority, where permitted.
    #[arg(long, allow_negative_numbers = true)]
    pub fifo: Option<i32>,
    /// Pin to this CPU.
    #[arg(long)]
    pub cpu: Option<usize>,
    /// Lock all memory (mlockall).
    #[arg(long)]
    pub mlockall: bool,
    /// Exit after this many seconds without a state.
    #[arg(long, default_value_t = DEFAULT_IDLE_TIMEOUT, allow_negative_numbers = true)]
    pub idle_timeout: f64,
}

impl EchoArgs {
    /// The echo's placement.
    pub fn placement(&self) -> Placement {
        Placement {
            fifo: self.fifo,
            cpu: self.cpu,
            mlockall: self.mlockall,
        }
    }

    /// The arguments that parse back into `self`: `--domain`, then every option not at its
    /// default.
    pub fn to_args(&self) -> Vec<String> {
        let mut a = vec![format!("--domain={}", self.domain)];
        a.extend(self.spin.then(|| "--spin".to_string()));
        a.extend(self.fifo.map(|p| format!("--fifo={p}")));
        a.extend(self.cpu.map(|c| format!("--cpu={c}")));
        a.extend(self.mlockall.then(|| "--mlockall".to_string()));
        if self.idle_timeout.to_bits() != DEFAULT_IDLE_TIMEOUT.to_bits() {
            a.push(format!("--idle-timeout={}", self.idle_timeout));
        }
        a
    }
}

/// The state the pinger `plant_id` publishes for round trip `tick`: the loop's payload, zero
/// dynamics.
pub fn ping_state(plant_id: u64, tick: u64, publish_ns: u64, flags: u8) -> StateV1 {
    StateV1 {
        tick,
        sim_time_ns: tick.saturating_mul(PERIOD_NS),
        publish_ns,
        plant_id,
        x: [0.0; 12],
        u_applied: [0.0; 4],
        delta: [1.0; 4],
        applied_command_tick: NONE,
        applied_controller_id: NONE,
        misses: 0,
        events_applied: 0,
        last_event_source: NONE,
        last_event_seq: NONE,
        reference_seq: 0,
        duration_ticks: 0,
        applied_algorithm: 0,
        clock: CLOCK_REALTIME,
        flags,
        _pad: [0; 5],
    }
}

/// The answer of the echo `echo_id` to `s`: its tick and publish stamp echoed, with the echo's
/// receive and publish stamps (as the controller stamps its commands), no computation.
pub fn echo_command(echo_id: u64, s: &StateV1, receive_ns: u64, publish_ns: u64) -> CommandV1 {
    CommandV1 {
        state_publish_ns: s.publish_ns,
        receive_ns,
        publish_ns,
        ..CommandV1::unstamped(s.tick, [0.0; 4], echo_id, 0, 0)
    }
}

/// The three times of one round trip, ns: `(round trip, state delivery, command delivery)` =
/// `(reply received - state published, echo received - state published, reply received -
/// echo published)`. Stamps from two processes are one clock (`CLOCK_MONOTONIC`).
pub fn trip_times(state_publish_ns: u64, c: &CommandV1, received_ns: u64) -> (u64, u64, u64) {
    (
        received_ns.saturating_sub(state_publish_ns),
        c.receive_ns.saturating_sub(state_publish_ns),
        received_ns.saturating_sub(c.publish_ns),
    )
}

/// The `ipc-echo` executable: `explicit` if given, else where cargo put it beside the current
/// executable ([`quad_cosim::find_dir`], the one rule for every binary).
pub fn find_echo(explicit: Option<&Path>) -> Result<PathBuf, BaselineError> {
    let missing = |searched: &[PathBuf]| BaselineError::EchoMissing {
        searched: searched
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", "),
    };
    match explicit {
        Some(p) if p.is_file() => Ok(p.to_path_buf()),
        Some(p) => Err(missing(&[p.to_path_buf()])),
        None => match quad_cosim::find_dir(&[ECHO_EXE]) {
            Ok(dir) => Ok(dir.join(ECHO_EXE)),
            Err(CosimError::NoBinaries { searched, .. }) => {
                let files: Vec<PathBuf> = searched.iter().map(|d| d.join(ECHO_EXE)).collect();
                Err(missing(&files))
            }
            Err(e) => Err(e.into()),
        },
    }
}

/// The `ipc-echo` child, under the one supervisor ([`Children`]: it dies with this process,
/// and is killed and reaped when dropped, so no error path or panic of the caller leaves it
/// behind), with its output drained by two threads.
pub(super) struct EchoChild {
    children: Children,
    lines: Receiver<String>,
    stderr: Option<JoinHandle<String>>,
}

impl EchoChild {
    pub(super) fn start(program: &Path, args: &EchoArgs) -> Result<Self, BaselineError> {
        let mut children = Children::default();
        let child = children.start(ECHO_EXE, program, &args.to_args(), Output::Piped)?;
        let (out, err) = (child.stdout.take(), child.stderr.take());
        // The pipes are drained by two threads, so a chatty echo can never block on them.
        Ok(Self {
            children,
            lines: spawn_line_reader(out),
            stderr: err.map(spawn_collector),
        })
    }

    fn child(&mut self) -> &mut Child {
        self.children
            .get_mut(ECHO_EXE)
            .expect("started in EchoChild::start")
    }

    pub(super) fn id(&self) -> u32 {
        self.children
            .pid(ECHO_EXE)
            .expect("started in EchoChild::start")
    }

    /// Waits for the echo's [`ECHO_READY`] line and returns it.
    pub(super) fn wait_ready(&mut self, timeout: Duration) -> Result<String, BaselineError> {
        let give_up = Instant::now() + timeout;
        loop {
            let left = give_up.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(line) if line.starts_with(ECHO_READY) => return Ok(line),
                Ok(_) => {}
                Err(RecvTimeoutError::Timeout) => {
                    return Err(BaselineError::EchoNotReady {
                        seconds: timeout.as_secs_f64(),
                    });
                }
                Err(RecvTimeoutError::Disconnected) => {
                    let status = self.wait_exit(Duration::from_secs(2))?;
                    return Err(self.exited("before it was ready", status));
                }
            }
        }
    }

    /// Waits for the echo to exit after the final state; an unsuccessful exit is an error.
    pub(super) fn finish(&mut self, timeout: Duration) -> Result<(), BaselineError> {
        let status = self.wait_exit(timeout)?;
        if status.success() {
            Ok(())
        } else {
            Err(self.exited("after the run", status))
        }
    }

    /// The exit status, waiting up to `timeout` (then killing it and removing its iceoryx2
    /// resources).
    fn wait_exit(&mut self, timeout: Duration) -> Result<ExitStatus, BaselineError> {
        let give_up = Instant::now() + timeout;
        loop {
            match self.child().try_wait().map_err(BaselineError::EchoWait)? {
                Some(status) => return Ok(status),
                None if Instant::now() >= give_up => {
                    self.children.kill(ECHO_EXE);
                    // A killed process cannot release its iceoryx2 resources; remove them now.
                    quad_wire::ipc::cleanup_dead_nodes();
                    // Reaped by the kill: this returns the status it left.
                    return self.child().wait().map_err(BaselineError::EchoWait);
                }
                None => std::thread::sleep(Duration::from_millis(2)),
            }
        }
    }

    fn exited(&mut self, when: &'static str, status: ExitStatus) -> BaselineError {
        let stderr = self
            .stderr
            .take()
            .and_then(|t| t.join().ok())
            .unwrap_or_default();
        BaselineError::EchoExited {
            when,
            status,
            stderr: stderr.trim().to_string(),
        }
    }
}

/// Sends each line of `out` on the returned channel until end of file.
fn spawn_line_reader(out: Option<ChildStdout>) -> Receiver<String> {
    let (tx, rx) = mpsc::channel();
    if let Some(out) = out {
        std::thread::spawn(move || {
            for line in BufReader::new(out).lines() {
                let Ok(line) = line else { break };
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
    }
    rx
}

/// Collects all of `err` (returned when the pipe closes).
fn spawn_collector(mut err: ChildStderr) -> JoinHandle<String> {
    std::thread::spawn(move || {
        let mut s = String::new();
        let _ = err.read_to_string(&mut s);
        s
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[test]
    fn echo_arguments_round_trip_at_defaults_and_with_every_option() {
        let parse = |args: &EchoArgs| {
            let argv = [vec!["ipc-echo".to_string()], args.to_args()].concat();
            EchoArgs::try_parse_from(argv).unwrap()
        };
        let bare = EchoArgs::try_parse_from(["ipc-echo", "--domain", "d"]).unwrap();
        assert_eq!((bare.spin, bare.placement()), (false, Placement::default()));
        assert_eq!(bare.to_args(), ["--domain=d"]);
        assert_eq!(parse(&bare), bare);
        let all = EchoArgs {
            domain: "baseline-1-2".into(),
            spin: true,
            fifo: Some(80),
            cpu: Some(1),
            mlockall: true,
            idle_timeout: 2.5,
        };
        assert_eq!(parse(&all), all);
        let each = [
            EchoArgs {
                spin: true,
                ..bare.clone()
            },
            EchoArgs {
                fifo: Some(-1),
                ..bare.clone()
            },
            EchoArgs {
                cpu: Some(0),
                ..bare.clone()
            },
            EchoArgs {
                mlockall: true,
                ..bare.clone()
            },
            EchoArgs {
                idle_timeout: 0.5,
                ..bare.clone()
            },
        ];
        for a in each {
            assert_ne!(a, bare);
            assert_eq!(parse(&a), a);
        }
        assert_eq!(
            all.placement(),
            Placement {
                fifo: Some(80),
                cpu: Some(1),
                mlockall: true
            }
        );
    }

    #[test]
    fn an_echo_that_exits_at_once_is_reaped_with_its_status() {
        // `false` exits 1 before saying it is ready.
        let args = EchoArgs::try_parse_from(["ipc-echo", "--domain", "d"]).unwrap();
        let mut echo = EchoChild::start(Path::new("/bin/false"), &args).unwrap();
        let e = echo
            .wait_ready(Duration::from_secs(10))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("ipc-echo exited before it was ready (exit status: 1)"),
            "{e}"
        );
    }

    #[test]
    fn a_reply_echoes_its_state_and_gives_the_three_times() {
        let s = ping_state(11, 7, 1_000, 0);
        assert_eq!(
            (s.plant_id, s.tick, s.publish_ns, s.flags),
            (11, 7, 1_000, 0)
        );
        let c = echo_command(12, &s, 1_400, 1_500);
        assert_eq!(
            (c.controller_id, c.tick, c.state_publish_ns),
            (12, 7, 1_000)
        );
        assert_eq!(trip_times(s.publish_ns, &c, 2_100), (1_100, 400, 600));
        // Stamps out of order (never on one clock, but never a wrap-around either).
        assert_eq!(trip_times(3_000, &c, 2_100), (0, 0, 600));
    }
}
