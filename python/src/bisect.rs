//! `quadl1.threshold`: the deepest tolerable rotor fault by bisection, the engine's
//! [`report`] as `bench threshold --json` prints it.

use crate::Failure;
use quad_engine::TickRecord;
use quad_engine::control::{Algorithm, Design};
use quad_engine::sim::runner::RunConfig;
use quad_engine::sim::threshold::{ThresholdSearch, report};
use serde_json::Value;

/// A threshold search, checked ([`ThresholdSearch::check`]) as `bench threshold` checks it.
pub struct ThresholdJob {
    pub design: Design,
    pub cfg: RunConfig,
    pub search: ThresholdSearch,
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
        let r = report(&self.design, &self.cfg, &self.search)
            .map_err(|e| Failure::Value(e.to_string()))?;
        serde_json::to_value(r).map_err(|e| Failure::Value(e.to_string()))
    }
}
