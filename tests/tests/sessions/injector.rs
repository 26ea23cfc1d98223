//! The fault injector beside a running plant and controller (the real binaries, each test on
//! its own domain, every process reaped by the session's guard even when a test fails):
//!
//! * a second schedule sender is refused while `set` still works;
//! * after `kill -9` of all three processes at once, the next run cleans up what they left
//!   without any iceoryx2 warning: no "No config file was loaded" (iceoryx2's global-config
//!   lookup, reached when it removes a dead node whose details file is gone, as a concurrent
//!   cleanup leaves it) and no "[W]" line at all.
//!
//! Run `cargo build` first: the binaries are found next to the test executable.

use fault_injector::args::{InjectorArgs, InjectorCommand};
use integration_tests::Finished;
use quad_cli::preset::PresetCommand;
use quad_cosim::{Binaries, CosimConfig, Outcome, Role, Session, unique_domain};
use quad_engine::control::Algorithm;
use quad_engine::scenario::Scenario;
use quad_engine::scenario::preset::{Params, Preset};
use std::time::Duration;

/// A lockstep run at hover for `seconds`, paced at real time (`--rate 1`), so that it lasts
/// while the test works.
fn paced(domain: &str, seconds: f64) -> CosimConfig {
    let bins = Binaries::next_to_current_exe().expect("binaries built by cargo build");
    let hover = Scenario::hover(seconds).unwrap();
    let mut cfg = CosimConfig::new(bins, domain, Algorithm::Lqri, hover);
    cfg.plant.rate = 1.0;
    cfg.dir = std::env::temp_dir().join("quad-injector-tests");
    cfg
}

fn started(s: &Session) {
    assert!(
        s.wait_output(Role::Plant, Duration::from_secs(30), |o| o
            .contains("running")),
        "the plant did not start: {}",
        s.output(Role::Plant)
    );
}

#[test]
fn a_second_schedule_sender_is_refused_while_set_still_works() {
    let d = unique_domain("senders");
    let mut s = Session::start(paced(&d, 60.0)).unwrap();
    started(&s);
    // A user's second schedule, a preset on the command line.
    let step = PresetCommand {
        preset: Preset::Step,
        params: Params {
            duration: 60.0,
            ..Params::DEFAULT
        },
    };
    let (status, out) = s
        .tool(InjectorArgs::new(&d, InjectorCommand::Preset(step)))
        .unwrap();
    assert!(!status.success(), "a second schedule was accepted: {out}");
    assert!(
        out.contains(&format!("already sending a schedule on domain {d}")),
        "{out}"
    );
    let (status, out) = s
        .tool(InjectorArgs::new(&d, InjectorCommand::set(2, 0.5)))
        .unwrap();
    assert!(status.success(), "{out}");
    assert!(
        out.contains("rotor 2 delta 0.5 in force from tick"),
        "{out}"
    );
    let status_of = InjectorArgs::new(&d, InjectorCommand::status(2.0));
    let (status, out) = s.tool(status_of).unwrap();
    assert!(
        status.success() && out.contains("rotor 2 delta 0.5"),
        "{out}"
    );
    // Stopping the plant ends the run for all three; finishing removes the run's files.
    s.terminate(Role::Plant);
    s.finished(Duration::from_secs(30));
}

/// Removes the details file of the (dead) node `node_name`, as a cleanup that another process
/// has begun leaves it; returns whether one was found.
fn remove_node_details(node_name: &str) -> bool {
    let Ok(nodes) = std::fs::read_dir("/tmp/iceoryx2/nodes") else {
        return false;
    };
    let mut found = false;
    for node in nodes.flatten() {
        let details = node.path().join("iox2_node.details");
        let text = std::fs::read(&details).unwrap_or_default();
        if String::from_utf8_lossy(&text).contains(&format!("\"{node_name}\"")) {
            found |= std::fs::remove_file(&details).is_ok();
        }
    }
    found
}

fn assert_quiet(o: &Outcome) {
    for (name, status, out) in &o.processes {
        assert!(status.is_some_and(|s| s.success()), "{name}: {out}");
        assert!(!out.contains("No config file"), "{name} warned: {out}");
        assert!(!out.contains("[W]"), "{name} warned: {out}");
    }
}

#[test]
fn after_kill_9_of_all_three_the_next_run_cleans_up_without_warnings() {
    let d = unique_domain("kill9");
    let mut s = Session::start(paced(&d, 60.0)).unwrap();
    started(&s);
    // All three stopped first (SIGSTOP), then SIGKILL, reaped here: the session's guard then
    // has nothing to clean up, so what the three left stays for the next run. Stopped, none of
    // them sees another die. Killed one after the other, the survivors would begin to clean
    // up after the first (each process does when it finds a peer dead), and a cleanup killed
    // half-way leaves a node's tag for a service it has removed, which the next run's cleanup
    // rightly warns about ("Trying to remove node ... from non-existing service").
    for role in Role::ALL {
        let pid = s.pid(role.name()).expect("started") as libc::pid_t;
        // SAFETY: kill(2) on the pid of a child this test started and has not reaped.
        let stopped = unsafe { libc::kill(pid, libc::SIGSTOP) };
        assert_eq!(stopped, 0, "{}", role.name());
    }
    for role in Role::ALL {
        assert!(s.kill(role.name()), "{} was not running", role.name());
    }
    drop(s);
    assert!(
        remove_node_details(&format!("quad/{d}/fault-injector")),
        "no node details of the killed fault injector"
    );
    let o = Session::start(paced(&d, 0.3))
        .unwrap()
        .finished(Duration::from_secs(60));
    assert_quiet(&o);
    assert_eq!(o.rows.len(), 300);
}
