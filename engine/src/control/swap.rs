//! Scheduled controller swaps: one meaning for `--swap SECONDS:ALGORITHM` everywhere (`bench run`,
//! `bench cosim`, `controller run`), validated and ordered in one place.
//!
//! A swap at tick k makes its algorithm the active one from the command for `x_k` on, so the
//! command of tick k already comes from it. The list may be given in any order; it is ordered by
//! tick. Two swaps at the same tick are refused: their order would be the only thing deciding
//! which one wins, which a user who wrote both did not mean to leave to chance.
//!
//! ```
//! use quad_engine::control::swap::{Swap, SwapSchedule};
//! let s = SwapSchedule::new(vec!["10:lqri".parse().unwrap(), "5:lqr".parse().unwrap()]).unwrap();
//! assert_eq!(s.swaps()[0].tick, 5000);
//! assert!(SwapSchedule::new(vec!["5:lqr".parse().unwrap(), "5:l1".parse().unwrap()]).is_err());
//! ```

use crate::{Algorithm, Tick};
use quad_wire::MAX_SECONDS;
use std::str::FromStr;

/// From `tick` on, `algorithm` computes the command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Swap {
    pub tick: u64,
    pub algorithm: Algorithm,
}

/// A swap list that cannot be used.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SwapError {
    #[error("swap must be SECONDS:ALGORITHM (e.g. 5:lqr), got '{0}'")]
    Syntax(String),
    #[error("swap time must be a finite number of seconds in [0, {MAX_SECONDS:e}], got '{0}'")]
    Time(String),
    #[error("swap algorithm: {0}")]
    Algorithm(String),
    #[error(
        "two swaps at tick {tick} (t = {seconds} s): {first} and {second}; give at most one swap per tick",
        seconds = Tick(*tick).seconds()
    )]
    SameTick {
        tick: u64,
        first: Algorithm,
        second: Algorithm,
    },
}

impl FromStr for Swap {
    type Err = SwapError;
    /// `SECONDS:ALGORITHM`; the time is rounded to the nearest 1 ms tick.
    fn from_str(s: &str) -> Result<Self, SwapError> {
        let (t, a) = s
            .split_once(':')
            .ok_or_else(|| SwapError::Syntax(s.to_string()))?;
        let time = || SwapError::Time(t.to_string());
        let seconds: f64 = t.trim().parse().map_err(|_| time())?;
        Ok(Self {
            tick: Tick::from_seconds(seconds).map_err(|_| time())?.0,
            algorithm: a.trim().parse().map_err(SwapError::Algorithm)?,
        })
    }
}

impl std::fmt::Display for Swap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", Tick(self.tick).seconds(), self.algorithm)
    }
}

/// Swaps ordered by tick, at most one per tick.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SwapSchedule {
    swaps: Vec<Swap>,
}

impl SwapSchedule {
    /// No swap.
    pub fn none() -> Self {
        Self::default()
    }

    /// Orders `swaps` by tick; refuses two at the same tick.
    pub fn new(mut swaps: Vec<Swap>) -> Result<Self, SwapError> {
        swaps.sort_by_key(|s| s.tick);
        if let Some(w) = swaps.windows(2).find(|w| w[0].tick == w[1].tick) {
            return Err(SwapError::SameTick {
                tick: w[0].tick,
                first: w[0].algorithm,
                second: w[1].algorithm,
            });
        }
        Ok(Self { swaps })
    }

    /// [`Self::new`] from `(tick, algorithm)` pairs.
    pub fn from_ticks(swaps: &[(u64, Algorithm)]) -> Result<Self, SwapError> {
        Self::new(
            swaps
                .iter()
                .map(|&(tick, algorithm)| Swap { tick, algorithm })
                .collect(),
        )
    }

    /// The swaps, by tick.
    pub fn swaps(&self) -> &[Swap] {
        &self.swaps
    }

    /// The swap due at `tick` for a reader that has consumed `*next` swaps (advances `*next`).
    /// A swap whose tick has passed (a late joiner) is due at the first tick seen after it; of
    /// several passed ones, the last wins, as if each had been applied in turn.
    #[inline]
    pub fn due(&self, next: &mut usize, tick: u64) -> Option<Algorithm> {
        let mut due = None;
        while let Some(s) = self.swaps.get(*next).filter(|s| s.tick <= tick) {
            due = Some(s.algorithm);
            *next += 1;
        }
        due
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn swap(tick: u64, algorithm: Algorithm) -> Swap {
        Swap { tick, algorithm }
    }

    #[test]
    fn parses_seconds_to_the_nearest_tick() {
        let s: Swap = "2.5:l1".parse().unwrap();
        assert_eq!(s, swap(2500, Algorithm::L1));
        assert_eq!(s.to_string(), "2.5:l1");
        assert!(matches!("5".parse::<Swap>(), Err(SwapError::Syntax(_))));
        assert!(matches!("-1:lqr".parse::<Swap>(), Err(SwapError::Time(_))));
        assert!(matches!("nan:lqr".parse::<Swap>(), Err(SwapError::Time(_))));
        assert!(matches!(
            "1:pid".parse::<Swap>(),
            Err(SwapError::Algorithm(_))
        ));
    }

    #[test]
    fn an_unsorted_list_is_ordered_and_a_tie_refused() {
        let s = SwapSchedule::new(vec![
            swap(10_000, Algorithm::Lqri),
            swap(5000, Algorithm::Lqr),
        ])
        .unwrap();
        assert_eq!(
            s.swaps(),
            &[swap(5000, Algorithm::Lqr), swap(10_000, Algorithm::Lqri)]
        );
        let e = SwapSchedule::new(vec![
            swap(5000, Algorithm::Lqr),
            swap(1, Algorithm::L1),
            swap(5000, Algorithm::L1),
        ])
        .unwrap_err();
        assert_eq!(
            e,
            SwapError::SameTick {
                tick: 5000,
                first: Algorithm::Lqr,
                second: Algorithm::L1
            }
        );
        assert!(e.to_string().contains("tick 5000"), "{e}");
    }

    #[test]
    fn due_consumes_each_swap_once_and_a_late_reader_gets_the_last() {
        let s = SwapSchedule::new(vec![swap(3, Algorithm::Lqr), swap(5, Algorithm::L1)]).unwrap();
        let mut next = 0;
        assert_eq!(s.due(&mut next, 2), None);
        assert_eq!(s.due(&mut next, 3), Some(Algorithm::Lqr));
        assert_eq!(s.due(&mut next, 4), None);
        assert_eq!(s.due(&mut next, 5), Some(Algorithm::L1));
        assert_eq!(s.due(&mut next, 6), None);
        let mut late = 0;
        assert_eq!(s.due(&mut late, 100), Some(Algorithm::L1));
    }
}
