//! [`ExperimentError`]: why an in-process experiment (a run, a threshold search, the section-5
//! comparison) could not be carried out.

use crate::sim::metrics::Verdict;

/// Why an experiment could not be carried out.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    #[error(transparent)]
    Design(#[from] crate::control::design::DesignError),
    #[error(transparent)]
    Run(#[from] crate::sim::runner::DirectError),
    #[error("resolution must be in (0, {max}), got {resolution}")]
    Resolution { resolution: f64, max: f64 },
    #[error("need resolution > 0 and delta_lo < delta_hi, got {resolution} and [{lo}, {hi}]")]
    Bracket { resolution: f64, lo: f64, hi: f64 },
    #[error("the run is not stable even at delta = {delta} ({verdict})")]
    UnstableAtTop { delta: f64, verdict: Verdict },
}
