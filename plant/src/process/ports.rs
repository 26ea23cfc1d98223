//! The plant's iceoryx2 ports on one domain ([`Ports`]), opened once before the run.

use super::{EVENTS_PER_TICK, PlantError};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use quad_engine::plant::core::{Notice, PlantCore};
use quad_wire::ipc::{
    self, CommandV1, Domain, EventV1, Ipc, PortFactory, PubSub, ReferenceV1, StateV1, failed,
};

/// The plant's iceoryx2 ports on one domain.
pub(super) struct Ports {
    pub(super) domain: Domain,
    pub(super) command_service: PubSub<CommandV1>,
    pub(super) state: Publisher<Ipc, StateV1, ()>,
    pub(super) reference: Publisher<Ipc, ReferenceV1, ()>,
    pub(super) command: Subscriber<Ipc, CommandV1, ()>,
    pub(super) events: Subscriber<Ipc, EventV1, ()>,
    pub(super) state_ready: Notifier<Ipc>,
    pub(super) command_ready: Listener<Ipc>,
}

impl Ports {
    pub(super) fn open(domain: &str) -> Result<Self, PlantError> {
        let d = Domain::join(domain, "plant")?;
        // What a plant killed with -9 left (its publisher, still registered) must not make this
        // one look like a second plant: iceoryx2's dead-node cleanup removes it first.
        let _ = d.node.try_cleanup_dead_nodes();
        let state_service = d.state_service()?;
        let command_service = d.command_service()?;
        let ports = Self {
            state: ipc::publisher(&state_service, "cannot create the state publisher")?,
            reference: ipc::publisher(
                &d.reference_service()?,
                "cannot create the reference publisher",
            )?,
            command: ipc::subscriber(&command_service, "cannot create the command subscriber")?,
            events: ipc::subscriber(&d.events_service()?, "cannot create the events subscriber")?,
            state_ready: ipc::notifier(&d.state_ready_service()?)?,
            command_ready: ipc::listener(&d.command_ready_service()?)?,
            command_service,
            domain: d,
        };
        if state_service.dynamic_config().number_of_publishers() > 1 {
            return Err(PlantError::AnotherPlant(ports.name().to_string()));
        }
        Ok(ports)
    }

    pub(super) fn name(&self) -> &str {
        &self.domain.names.domain
    }

    pub(super) fn controller_present(&self) -> bool {
        self.command_service.dynamic_config().number_of_publishers() > 0
    }

    /// Queues the event messages that have arrived, at most [`EVENTS_PER_TICK`] (the rest
    /// wait in the service for the next call); refusals go to `notice`.
    pub(super) fn receive_events(
        &self,
        core: &mut PlantCore,
        mut notice: impl FnMut(Notice),
    ) -> Result<(), PlantError> {
        for _ in 0..EVENTS_PER_TICK {
            let Some(s) = self
                .events
                .receive()
                .map_err(failed("receiving fault events"))?
            else {
                break;
            };
            if let Err(n) = core.receive_event(&s) {
                notice(n);
            }
        }
        Ok(())
    }
}
