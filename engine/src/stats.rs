//! One summary of a sample, used by every timing report (the plant's period and lateness, the
//! bench's round trips and run times): order statistics by the nearest-rank rule on the sorted
//! sample (the p-th percentile of n values is the value of rank `ceil(p n)`, as HdrHistogram's
//! `value_at_quantile` gives for the timing histograms), and the mean.
//!
//! ```
//! let s = quad_engine::stats::Summary::of(&[3.0, 1.0, 2.0]).unwrap();
//! assert_eq!((s.min, s.median, s.max, s.mean), (1.0, 2.0, 3.0, 2.0));
//! assert!(quad_engine::stats::Summary::of(&[]).is_none());
//! ```

use serde::Serialize;

/// Order statistics and mean of a sample, in the sample's unit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Summary {
    pub count: usize,
    pub min: f64,
    pub median: f64,
    pub p90: f64,
    pub p99: f64,
    pub p999: f64,
    pub max: f64,
    pub mean: f64,
}

impl Summary {
    /// The summary of `sample` (NaNs sort last), `None` if it is empty.
    pub fn of(sample: &[f64]) -> Option<Self> {
        if sample.is_empty() {
            return None;
        }
        let mut v = sample.to_vec();
        v.sort_by(f64::total_cmp);
        // Nearest rank: the smallest value with at least a fraction p of the sample at or
        // below it.
        let at = |p: f64| v[((v.len() as f64 * p).ceil() as usize).clamp(1, v.len()) - 1];
        Some(Self {
            count: v.len(),
            min: v[0],
            median: at(0.5),
            p90: at(0.9),
            p99: at(0.99),
            p999: at(0.999),
            max: v[v.len() - 1],
            mean: v.iter().sum::<f64>() / v.len() as f64,
        })
    }

    /// Every statistic divided by `d` (e.g. ns to us).
    pub fn scaled(&self, d: f64) -> Self {
        Self {
            count: self.count,
            min: self.min / d,
            median: self.median / d,
            p90: self.p90 / d,
            p99: self.p99 / d,
            p999: self.p999 / d,
            max: self.max / d,
            mean: self.mean / d,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentiles() {
        let v: Vec<f64> = (1..=1000).rev().map(f64::from).collect();
        let s = Summary::of(&v).unwrap();
        assert_eq!(s.count, 1000);
        assert_eq!((s.min, s.max), (1.0, 1000.0));
        assert_eq!(s.median, 500.0);
        assert_eq!(s.p90, 900.0);
        assert_eq!(s.p99, 990.0);
        assert_eq!(s.p999, 999.0);
        assert_eq!(s.mean, 500.5);
        // An odd count: the middle value; one value: itself at every rank.
        assert_eq!(Summary::of(&[5.0, 1.0, 3.0]).unwrap().median, 3.0);
        assert_eq!(Summary::of(&[7.0]).unwrap().p999, 7.0);
        assert_eq!(Summary::of(&[1.0, 2.0]).unwrap().median, 1.0);
        assert_eq!(s.scaled(10.0).max, 100.0);
    }
}
