//! The deepest rotor fault a controller tolerates: bisection on `delta` for the section-5.1
//! case (rotor fault from hover), each candidate judged by [`metrics::verdict`].

use crate::error::ExperimentError;
use crate::metrics::{StabilityCriteria, Verdict, verdict};
use crate::runner::{RunConfig, run};
use controller::Design;
use fault_injector::Scenario;
use serde::Serialize;

/// The search problem.
#[derive(Clone, Debug)]
pub struct ThresholdSearch {
    /// Rotor (1-based).
    pub rotor: usize,
    /// Fault time, s.
    pub at: f64,
    /// Run length, s.
    pub duration: f64,
    /// Stop when the bracket is this narrow.
    pub resolution: f64,
    /// Bracket: `delta_hi` must be stable; `delta_lo` is tried first and, if stable, ends the
    /// search ("stable down to delta_lo").
    pub delta_lo: f64,
    pub delta_hi: f64,
    pub criteria: StabilityCriteria,
}

impl Default for ThresholdSearch {
    fn default() -> Self {
        Self {
            rotor: 1,
            at: 1.0,
            duration: 20.0,
            resolution: 0.001,
            delta_lo: 0.05,
            delta_hi: 1.0,
            criteria: StabilityCriteria::default(),
        }
    }
}

/// One evaluated candidate.
#[derive(Clone, Debug, Serialize)]
pub struct Trial {
    pub delta: f64,
    pub stable: bool,
    pub verdict: Verdict,
}

/// The bracket found.
#[derive(Clone, Debug, Serialize)]
pub struct Threshold {
    /// Smallest delta found stable.
    pub stable: f64,
    /// Largest delta found unstable (None if even `delta_lo` was stable).
    pub unstable: Option<f64>,
    /// Every candidate in the order tried.
    pub trials: Vec<Trial>,
}

/// Judges one delta.
pub fn trial(
    design: &Design,
    cfg: &RunConfig,
    s: &ThresholdSearch,
    delta: f64,
) -> Result<Trial, ExperimentError> {
    let scenario = Scenario::hover_fault(s.rotor, delta, s.at, s.duration)?;
    let v = verdict(&run(design, &scenario, cfg)?, &s.criteria);
    Ok(Trial {
        delta,
        stable: v.is_stable(),
        verdict: v,
    })
}

/// Bisects for the stability boundary, assuming stability is monotone in delta.
pub fn search(
    design: &Design,
    cfg: &RunConfig,
    s: &ThresholdSearch,
) -> Result<Threshold, ExperimentError> {
    if !(s.resolution > 0.0 && s.delta_lo < s.delta_hi) {
        return Err(ExperimentError::Bracket {
            resolution: s.resolution,
            lo: s.delta_lo,
            hi: s.delta_hi,
        });
    }
    let mut trials = Vec::new();
    let hi = trial(design, cfg, s, s.delta_hi)?;
    let hi_stable = hi.stable;
    trials.push(hi);
    if !hi_stable {
        return Err(ExperimentError::UnstableAtTop {
            delta: s.delta_hi,
            verdict: trials[0].verdict,
        });
    }
    let lo = trial(design, cfg, s, s.delta_lo)?;
    if lo.stable {
        trials.push(lo);
        return Ok(Threshold {
            stable: s.delta_lo,
            unstable: None,
            trials,
        });
    }
    trials.push(lo);
    let (mut lo, mut hi) = (s.delta_lo, s.delta_hi);
    while hi - lo > s.resolution {
        let mid = 0.5 * (lo + hi);
        let t = trial(design, cfg, s, mid)?;
        if t.stable {
            hi = mid;
        } else {
            lo = mid;
        }
        trials.push(t);
    }
    Ok(Threshold {
        stable: hi,
        unstable: Some(lo),
        trials,
    })
}
