//! The plant effects through the three processes (docs/plant-effects.md): lockstep with every
//! effect on is the in-process runner to the bit, the plant says which effects it applies and
//! keeps them beside its log, and the fault-injector says where a scenario's effects go.

use super::cosim::{FINISH, config, design, hover_fault};
use integration_tests::Finished;
use quad_cosim::{Session, first_difference, in_process};
use quad_engine::control::Algorithm;
use quad_engine::control::swap::SwapSchedule;
use quad_engine::plant::effects::Effects;

#[test]
fn lockstep_is_bit_identical_to_the_in_process_runner_with_every_plant_effect_on() {
    // Sensor noise (with the gyro bias walk), rotor lag and wind all on, a fault (rotor 1 at
    // delta 0.4 from 1 s) and a swap at 2 s, for every controller.
    let mut scenario = hover_fault(3.0);
    scenario.effects = Effects::published();
    scenario.effects.seed = 2026;
    let quiet = hover_fault(3.0);
    for a in Algorithm::LAWS {
        let other = if a == Algorithm::L1 {
            Algorithm::Lqri
        } else {
            Algorithm::L1
        };
        let swaps = SwapSchedule::from_ticks(&[(2000, other)]).unwrap();
        let mut cfg = config(&format!("effects-{a}"), a, scenario.clone());
        cfg.controller.swap = swaps.swaps().to_vec();
        let o = Session::start(cfg).unwrap().finished(FINISH);
        let reference = in_process(&design(), &scenario, a, &swaps).unwrap();
        assert_eq!(o.rows.len(), 3000);
        assert_eq!(
            first_difference(&o.records(), &reference),
            None,
            "{a}: three-process lockstep with the plant effects on differs from the runner"
        );
        // The effects changed the run from its first command on (a plant that ignored them
        // would fly `off`, and differ from the runner above).
        let off = in_process(&design(), &quiet, a, &swaps).unwrap();
        assert_eq!(first_difference(&reference, &off), Some(0), "{a}");
        assert!(reference[2000..].iter().any(|r| r.controller == other));
        // The plant said so, kept them beside its log, and the injector said where they go.
        let pairs = scenario.effects.to_pairs();
        assert_eq!(o.effects, scenario.effects);
        let plant = o.output("plant");
        assert!(
            plant.contains(&format!("plant effects {}", pairs.join(", "))),
            "{plant}"
        );
        let injector = o.output("fault-injector");
        let args = quad_cli::effects::EffectArgs::of(&scenario.effects).to_args();
        let told = format!("start the plant with {}\n", args.join(" "));
        assert_eq!(injector.matches(&told).count(), 1, "{injector}");
    }
}
