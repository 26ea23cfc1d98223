//! `quadl1.threshold`: the deepest tolerable rotor fault by bisection (`bench threshold`).

use crate::Failure;
use quad_engine::TickRecord;
use quad_engine::control::{Algorithm, Design};
use quad_engine::sim::runner::RunConfig;
use quad_engine::sim::threshold::{ThresholdSearch, search};
use serde_json::{Value, json};

/// A threshold search, checked as `bench threshold` checks it.
pub struct ThresholdJob {
    pub design: Design,
    pub cfg: RunConfig,
    pub search: ThresholdSearch,
}

/// What `bench threshold` refuses before it searches: a bad rotor or resolution.
pub fn check(rotor: usize, resolution: f64) -> Result<(), String> {
    quad_engine::check_rotor(rotor).map_err(|e| e.to_string())?;
    if !(resolution > 0.0 && resolution < 0.5) {
        return Err(format!(
            "--resolution must be in (0, 0.5), got {resolution}"
        ));
    }
    Ok(())
}

/// The search of `bench threshold --rotor R --resolution E --duration D`.
pub fn search_for(rotor: usize, resolution: f64, duration: f64) -> ThresholdSearch {
    ThresholdSearch {
        rotor,
        resolution,
        duration,
        ..Default::default()
    }
}

/// Ticks of one trial, if `duration` is a valid run length.
fn trial_ticks(duration: f64) -> Option<u64> {
    quad_engine::scenario::tick_of(duration).ok()
}

/// The configuration of every trial.
pub fn config(algorithm: Algorithm, delay: usize) -> RunConfig {
    crate::columns::config(algorithm, Default::default(), delay)
}

impl ThresholdJob {
    /// Searches (no Python objects touched: callable with the GIL released); the result as
    /// `bench threshold --json` prints it.
    pub fn json(&self) -> Result<Value, Failure> {
        if let Some(ticks) = trial_ticks(self.search.duration) {
            // Each trial keeps its whole log: refuse a trial that cannot, rather than abort.
            let mut probe: Vec<TickRecord> = Vec::new();
            probe
                .try_reserve_exact(usize::try_from(ticks).unwrap_or(usize::MAX))
                .map_err(|e| {
                    Failure::Memory(format!(
                        "a trial of {ticks} ticks does not fit in memory ({e})"
                    ))
                })?;
        }
        let t = search(&self.design, &self.cfg, &self.search)
            .map_err(|e| Failure::Value(e.to_string()))?;
        let s = &self.search;
        Ok(json!({
            "controller": self.cfg.algorithm.name(), "rotor": s.rotor,
            "resolution": s.resolution, "stable": t.stable, "unstable": t.unstable,
            "physical_limit": self.design.vehicle.physical_delta_limit(),
            "criteria": s.criteria, "trials": t.trials,
        }))
    }
}
