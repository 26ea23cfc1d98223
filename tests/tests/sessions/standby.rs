//! Warm standby in-process: two controller cores answer every state, the plant applies the
//! active one's command, then the standby's from a failover tick on. The standby saw every
//! state and tracked every applied command, so with the same law the run is bit for bit the run
//! of one controller, and with another law it continues from what was applied.

use quad_engine::control::core::{ControllerCore, Stamps};
use quad_engine::control::swap::SwapSchedule;
use quad_engine::control::{Algorithm, Design};
use quad_engine::plant::core::{Notice, PlantCore, PlantPort, Reply, run_tick};
use quad_engine::scenario::Scenario;
use quad_engine::sim::runner::{RunConfig, plant_for, run};
use quad_engine::{TickRecord, Vehicle};
use quad_wire::ipc::{ReferenceV1, StateV1};

/// Both cores answer each state; the command of `active` is applied before `failover`, the
/// standby's from then on.
struct TwoControllers {
    cores: [ControllerCore; 2],
    state: Option<StateV1>,
    failover: u64,
}

impl PlantPort for TwoControllers {
    type Error = ();
    fn receive_events(&mut self, _: &mut PlantCore) -> Result<(), ()> {
        Ok(())
    }
    fn publish_reference(&mut self, r: &ReferenceV1) -> Result<(), ()> {
        for c in &mut self.cores {
            c.add_reference(r);
        }
        Ok(())
    }
    fn now_ns(&self) -> u64 {
        0
    }
    fn publish_state(&mut self, s: &StateV1) -> Result<(), ()> {
        self.state = Some(*s);
        Ok(())
    }
    fn command(&mut self, tick: u64) -> Result<Reply, ()> {
        let s = self.state.unwrap();
        let answers = self.cores.each_mut().map(|c| {
            let stamps = Stamps {
                controller_id: c.id,
                ..Default::default()
            };
            c.answer(&s, |_| {}).unwrap().message(&stamps)
        });
        let applied = usize::from(tick >= self.failover);
        Ok(Reply::Command(answers[applied], 0))
    }
    fn notice(&mut self, _: Notice) {}
}

fn run_two(active: Algorithm, standby: Algorithm, failover: u64) -> Vec<TickRecord> {
    let design = Design::new(&Vehicle::DRAGANFLY_X_PRO).unwrap();
    let scenario = Scenario::hover_fault(1, 0.6, 0.5, 4.0).unwrap();
    let mut plant = plant_for(&design, &scenario, Default::default()).unwrap();
    let mut cores = [
        ControllerCore::new(&design, active, SwapSchedule::none()),
        ControllerCore::new(&design, standby, SwapSchedule::none()),
    ];
    cores[0].id = 1;
    cores[1].id = 2;
    let mut port = TwoControllers {
        cores,
        state: None,
        failover,
    };
    let mut out = Vec::new();
    while !plant.done() {
        let row = run_tick(&mut plant, &mut port, 0).unwrap().unwrap();
        out.push(row.record(active));
    }
    out
}

#[test]
fn a_standby_with_the_same_law_continues_bit_for_bit() {
    let design = Design::new(&Vehicle::DRAGANFLY_X_PRO).unwrap();
    let scenario = Scenario::hover_fault(1, 0.6, 0.5, 4.0).unwrap();
    let cfg = RunConfig {
        algorithm: Algorithm::L1,
        swaps: SwapSchedule::none(),
        step: Default::default(),
        delay_ticks: 0,
    };
    let one = run(&design, &scenario, &cfg).unwrap();
    let two = run_two(Algorithm::L1, Algorithm::L1, 1700);
    let first = one
        .iter()
        .zip(&two)
        .position(|(a, b)| a.u != b.u || a.x != b.x);
    assert_eq!(first, None, "the failover run differs");
}
