//! `integration-tests` owns the checks that cross crate boundaries: the plant model against the
//! controller's linearisation, and (with the co-simulation) the real binaries started as
//! separate processes. The library holds [`Rng`], the tests' random-case generator, and
//! [`own`], what the tests of controllers that are not this project's share: the process
//! harness lives in `bench::cosim`, the counting allocator in `quad_wire::alloc_counter`.
//!
//! `tests/cosim.rs` runs the `plant`, `controller` and `fault-injector` executables found next to
//! the test executable. `cargo test --workspace` builds them first; `cargo test -p
//! integration-tests` alone does not rebuild them, so run `cargo build` before it.

/// A small deterministic generator for the tests' random cases (xorshift64*): a fixed seed
/// replays a failing case.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in `0..n`.
    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n
    }
    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A process started beside a session, killed and reaped when dropped (also when a test fails).
pub struct Reaped(pub std::process::Child);

impl Drop for Reaped {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The harness of the tests of controllers that are not this project's
/// (`examples/rust-lqr-controller`, `examples/python-lqr-controller`).
pub mod own {
    use bench::cosim::{Binaries, CosimConfig, Outcome, Role, unique_domain};
    use bench::runner::{RunConfig, run};
    use controller::{Algorithm, Design};
    use fault_injector::Scenario;
    use quad_wire::Vehicle;
    use std::path::PathBuf;
    use std::time::Duration;

    /// The lockstep case: the rotor-1 fault of section 5.1 at delta 0.6 from 0.5 s, 4 s.
    pub const FAULT: [&str; 9] = [
        "hover-fault",
        "--rotor",
        "1",
        "--delta",
        "0.6",
        "--at",
        "0.5",
        "--duration",
        "4",
    ];

    /// The plant's recommended realtime settings (README, "Timing"): FIFO 80 on CPU 1.
    pub const REALTIME_PLANT: [&str; 5] = ["--fifo", "80", "--cpu", "1", "--mlockall"];

    /// A session of `algorithm` on its own domain under `dir` of the temporary directory.
    pub fn config(
        label: &str,
        dir: &str,
        clock: &str,
        algorithm: Algorithm,
        injector: &[&str],
    ) -> CosimConfig {
        let bins = Binaries::next_to_current_exe().expect("binaries built by cargo test");
        let injector = injector.iter().map(|s| s.to_string()).collect();
        let mut cfg = CosimConfig::new(bins, &unique_domain(label), algorithm, injector);
        cfg.clock = clock.into();
        cfg.stagger = Duration::from_millis(100);
        cfg.dir = std::env::temp_dir().join(dir);
        cfg
    }

    /// `controller design --json` written to a file of the run's directory named after the
    /// domain, as a user would.
    pub fn design_file(cfg: &CosimConfig) -> PathBuf {
        std::fs::create_dir_all(&cfg.dir).unwrap();
        let out = std::process::Command::new(cfg.bins.path(Role::Controller))
            .args(["design", "--json"])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let path = cfg.dir.join(format!("{}-design.json", cfg.domain));
        std::fs::write(&path, out.stdout).unwrap();
        path
    }

    /// The lockstep run of [`FAULT`] flew what `bench run --controller lqr` flies: every tick
    /// within 1e-9 in state and command, every command LQR's.
    pub fn assert_flew_the_in_process_lqr_run(o: &Outcome) {
        if let Some(f) = o.failure() {
            panic!("{f}");
        }
        let got = o.records();
        let d = Design::new(&Vehicle::DRAGANFLY_X_PRO).unwrap();
        let s = Scenario::hover_fault(1, 0.6, 0.5, 4.0).unwrap();
        let want = run(&d, &s, &RunConfig::new(Algorithm::Lqr)).unwrap();
        assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(&want) {
            assert_eq!(g.tick, w.tick);
            let dx = (g.x - w.x).amax();
            let du = (g.u - w.u).amax();
            assert!(
                dx <= 1e-9 && du <= 1e-9,
                "tick {}: |dx| {dx:e}, |du| {du:e}",
                g.tick
            );
            assert_eq!(g.controller, Algorithm::Lqr, "tick {}", g.tick);
        }
    }
}
