//! Which processes have a live iceoryx2 node: iceoryx2's dead-node detection (a node is alive
//! while its process holds the node's monitor lock, which the kernel drops when the process
//! dies, even before its parent reaps it), read by process id.

use super::Ipc;
use super::open::config;
use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;

/// The process ids of every live iceoryx2 node on this machine (all domains). Reads iceoryx2's
/// node directory: allocates, takes ~0.1-1 ms; not for the 1 kHz realtime path.
pub fn alive_node_pids() -> Vec<u64> {
    let mut out = Vec::new();
    let _ = Node::<Ipc>::list(&config(), |state| {
        if let NodeState::Alive(view) = &state
            && let Ok(pid) = view.id().pid::<Ipc>()
        {
            out.push(pid.value() as u64);
        }
        CallbackProgression::Continue
    });
    out.sort_unstable();
    out.dedup();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_live_node_is_found_by_its_process_id() {
        let d = super::super::Domain::join(&format!("live-{}", std::process::id()), "t").unwrap();
        let me = std::process::id() as u64;
        assert!(alive_node_pids().contains(&me));
        // (Whether it is gone after `drop` cannot be asked here: the other tests of this
        // process have nodes too. tests/tests/sessions/failover.rs finds a killed controller dead.)
        drop(d);
    }
}
