//! The soak test (ignored by default; `.ci/run` runs it short): a realtime run of
//! `SOAK_SECONDS` (default 60) with an active (priority 200) and a standby (priority 100) L1
//! controller, killed with -9 and restarted at random, one at a time, and fault injectors
//! started and killed with -9 at random (live rotor faults down to delta 0.8). Afterwards every
//! tick is logged once, and the period's p99 has held and the vehicle stayed within 0.3 m of
//! the reference (in one of two attempts with the same moves).

use controller::args::RunArgs;
use fault_injector::args::{InjectorArgs, InjectorCommand};
use integration_tests::{Finished, Rng};
use plant::args::ClockKind;
use quad_cosim::{Binaries, CosimConfig, Role, Session, unique_domain};
use quad_engine::control::Algorithm;
use quad_engine::state::ix;
use std::time::{Duration, Instant};

struct Soak {
    s: Session,
    domain: String,
    /// Current process names of the two controllers (priority 200, 100).
    names: [String; 2],
    started: usize,
}

/// `controller run --algorithm l1 --priority P` on `domain`.
fn l1_at(domain: &str, priority: u8) -> RunArgs {
    RunArgs {
        priority,
        ..RunArgs::new(domain, Algorithm::L1)
    }
}

impl Soak {
    fn controller(&mut self, which: usize) {
        self.started += 1;
        let name = format!("controller-{which}-{}", self.started);
        let priority = [200, 100][which];
        self.s.add(&name, l1_at(&self.domain, priority)).unwrap();
        self.names[which] = name;
    }

    /// kill -9 one controller, and restart it after a moment.
    fn restart(&mut self, which: usize, rng: &mut Rng) {
        let name = self.names[which].clone();
        self.s.kill(&name);
        std::thread::sleep(Duration::from_millis(100 + rng.below(400)));
        self.controller(which);
    }

    /// A live fault (or its repair), its injector killed with -9 at a random moment.
    fn injector(&mut self, rng: &mut Rng) {
        self.started += 1;
        let name = format!("injector-{}", self.started);
        let rotor = 1 + rng.below(4) as usize;
        let delta = [0.8, 0.9, 1.0][rng.below(3) as usize];
        let set = InjectorCommand::Set {
            rotor,
            delta,
            at_tick: None,
            timeout: 5.0,
        };
        self.s
            .add(&name, InjectorArgs::new(&self.domain, set))
            .unwrap();
        std::thread::sleep(Duration::from_millis(rng.below(300)));
        self.s.kill(&name);
    }
}

/// What one soak run is judged on once every tick is found logged once: the plant's period
/// p99 (ns) and the vehicle's largest distance from the reference (m).
struct Held {
    p99: u64,
    distance: f64,
}

impl Held {
    fn held(&self) -> bool {
        self.p99 < 3_000_000 && self.distance < 0.3
    }
}

/// The soak of `seconds`, its kills and restarts drawn from one fixed seed (so every attempt
/// makes the same moves); asserts that every tick was logged once and in order.
fn soak_once(seconds: u64) -> Held {
    let domain = unique_domain("soak");
    let bins = Binaries::next_to_current_exe().expect("binaries built by cargo test");
    // No schedule (`--no-injector`): the injector only waits for the plant and prints its
    // status; the live faults come from `set` injectors started below.
    let mut cfg = CosimConfig::new(bins, &domain, Algorithm::L1, InjectorCommand::status(30.0));
    cfg.plant.clock = ClockKind::Realtime;
    cfg.plant.no_injector = true;
    cfg.plant.duration = Some((seconds + 2) as f64);
    cfg.controller = l1_at(&domain, 200);
    cfg.order = [Role::Controller, Role::Plant, Role::Injector];
    cfg.stagger = Duration::from_millis(300);
    cfg.dir = std::env::temp_dir().join("quad-soak-tests");
    let s = Session::start(cfg).unwrap();
    let mut soak = Soak {
        s,
        domain,
        names: ["controller".into(), String::new()],
        started: 0,
    };
    soak.controller(1);
    let mut rng = Rng(0x5eed_1234_abcd_0001);
    let t0 = Instant::now();
    let mut actions = [0u32; 3];
    while t0.elapsed() < Duration::from_secs(seconds) {
        std::thread::sleep(Duration::from_millis(500 + rng.below(700)));
        let a = rng.below(3) as usize;
        actions[a] += 1;
        match a {
            0 | 1 => soak.restart(a, &mut rng),
            _ => soak.injector(&mut rng),
        }
    }
    let o = soak.s.finished(Duration::from_secs(seconds + 120));
    let rows = &o.rows;
    assert_eq!(rows.len() as u64, (seconds + 2) * 1000, "rows");
    assert!(
        rows.iter().enumerate().all(|(i, r)| r.tick == i as u64),
        "a tick missing or twice"
    );
    let mut periods: Vec<u64> = rows
        .windows(2)
        .map(|w| w[1].tick_start_ns - w[0].tick_start_ns)
        .collect();
    periods.sort_unstable();
    let p99 = periods[periods.len() * 99 / 100];
    let distance = rows
        .iter()
        .map(|r| (r.x[ix::X].powi(2) + r.x[ix::Y].powi(2) + r.x[ix::Z].powi(2)).sqrt())
        .fold(0.0, f64::max);
    let failsafe = rows.iter().filter(|r| r.failsafe).count();
    println!(
        "soak {seconds} s: {} active restarts, {} standby restarts, {} injectors; {} misses, {failsafe} failsafe ticks; period p99 {:.0} us; max distance {distance:.4} m",
        actions[0],
        actions[1],
        actions[2],
        o.misses(),
        p99 as f64 / 1e3
    );
    Held { p99, distance }
}

/// Every tick logged once in every attempt; the period's p99 under 3 ms and the vehicle within
/// 0.3 m of the reference in one of two attempts. A bad period of this VM (README, "Timing")
/// can spoil one run with thousands of misses and failsafe ticks; a defect in the restarts
/// fails both attempts, which make the same moves.
#[test]
#[ignore = "soak: run by .ci/run with SOAK_SECONDS, or by hand"]
fn a_realtime_run_survives_random_kills_and_restarts() {
    let _turn = crate::one_at_a_time();
    let seconds: u64 = std::env::var("SOAK_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60);
    let first = soak_once(seconds);
    if first.held() {
        return;
    }
    let second = soak_once(seconds);
    assert!(
        second.held(),
        "twice out of bounds (period p99 under 3 ms, distance under 0.3 m): p99 {} then {} ns, \
         distance {} then {} m",
        first.p99,
        second.p99,
        first.distance,
        second.distance
    );
}
