//! Latency distributions for the timing benches (`bench step`, `bench loop`, `bench lockstep`):
//! one HdrHistogram per measured quantity, in nanoseconds, its summary with the keys every
//! `--json` output uses (`p50_ns`, `p99_ns`, `p999_ns`, `max_ns`, `mean_ns`, ...), and the
//! `.hgrm` percentile file HdrHistogram's plotter reads (values in microseconds).
//!
//! ```
//! let mut h = bench::timing::latency::histogram();
//! for ns in [100, 200, 300, 400] {
//!     bench::timing::latency::record(&mut h, ns);
//! }
//! let s = bench::timing::latency::Latency::of(&h);
//! assert_eq!((s.samples, s.min_ns, s.max_ns), (4, 100, 400));
//! let mut file = Vec::new();
//! bench::timing::latency::write_hgrm(&mut file, &h).unwrap();
//! assert!(String::from_utf8(file).unwrap().contains("Percentile"));
//! ```

use hdrhistogram::Histogram;
use serde::Serialize;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// Largest value a histogram holds, ns (60 s: any stall a VM can produce).
const HIGHEST_NS: u64 = 60_000_000_000;

/// An empty histogram from 1 ns to 60 s at 3 significant digits (0.1 % resolution).
pub fn histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, HIGHEST_NS, 3).expect("valid histogram bounds")
}

/// Records `ns` (0 is recorded as 1 ns, the histogram's floor; larger than 60 s as 60 s).
#[inline]
pub fn record(h: &mut Histogram<u64>, ns: u64) {
    h.saturating_record(ns.clamp(1, HIGHEST_NS));
}

/// The summary of one distribution, ns. Percentiles are HdrHistogram's (the highest value
/// equivalent at 0.1 % resolution).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Latency {
    pub samples: u64,
    pub min_ns: u64,
    pub p50_ns: u64,
    pub p90_ns: u64,
    pub p99_ns: u64,
    pub p999_ns: u64,
    pub p9999_ns: u64,
    pub max_ns: u64,
    pub mean_ns: f64,
}

impl Latency {
    pub fn of(h: &Histogram<u64>) -> Self {
        let q = |p: f64| h.value_at_quantile(p);
        Self {
            samples: h.len(),
            min_ns: h.min(),
            p50_ns: q(0.5),
            p90_ns: q(0.9),
            p99_ns: q(0.99),
            p999_ns: q(0.999),
            p9999_ns: q(0.9999),
            max_ns: h.max(),
            mean_ns: h.mean(),
        }
    }
}

/// Writes `h` as an HdrHistogram percentile distribution (the `.hgrm` text format of
/// `outputPercentileDistribution`), values in microseconds, 5 ticks per half distance.
pub fn write_hgrm(w: &mut impl Write, h: &Histogram<u64>) -> io::Result<()> {
    writeln!(
        w,
        "{:>12} {:>14} {:>10} {:>14}\n",
        "Value", "Percentile", "TotalCount", "1/(1-Percentile)"
    )?;
    let mut total = 0u64;
    for v in h.iter_quantiles(5) {
        total += v.count_since_last_iteration();
        let q = v.quantile_iterated_to();
        let us = v.value_iterated_to() as f64 / 1e3;
        if q < 1.0 {
            writeln!(
                w,
                "{us:>12.3} {q:>14.12} {total:>10} {:>14.2}",
                1.0 / (1.0 - q)
            )?;
        } else {
            writeln!(w, "{us:>12.3} {q:>14.12} {total:>10}")?;
        }
    }
    writeln!(
        w,
        "#[Mean    = {:>12.3}, StdDeviation   = {:>12.3}]",
        h.mean() / 1e3,
        h.stdev() / 1e3
    )?;
    writeln!(
        w,
        "#[Max     = {:>12.3}, Total count    = {:>12}]",
        h.max() as f64 / 1e3,
        h.len()
    )?;
    writeln!(
        w,
        "#[Buckets = {:>12}, SubBuckets     = {:>12}]",
        h.buckets(),
        h.distinct_values()
    )
}

/// Writes `h` to `dir/name.hgrm` (the directory is created); returns the path.
pub fn save_hgrm(dir: &Path, name: &str, h: &Histogram<u64>) -> io::Result<PathBuf> {
    std::fs::create_dir_all(dir)?;
    let path = dir.join(format!("{name}.hgrm"));
    let mut f = io::BufWriter::new(std::fs::File::create(&path)?);
    write_hgrm(&mut f, h)?;
    f.flush()?;
    Ok(path)
}

/// One figure of a timing table, in microseconds: `p50 / p99 / p99.9 / max`.
pub fn us_row(l: &Latency) -> String {
    let us = |ns: u64| ns as f64 / 1e3;
    format!(
        "{:>9.1} {:>9.1} {:>9.1} {:>10.1}",
        us(l.p50_ns),
        us(l.p99_ns),
        us(l.p999_ns),
        us(l.max_ns)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_and_hgrm_follow_the_recorded_values() {
        let mut h = histogram();
        for ns in 1..=10_000u64 {
            record(&mut h, ns * 100);
        }
        let s = Latency::of(&h);
        assert_eq!(s.samples, 10_000);
        assert!((s.p50_ns as f64 - 500_000.0).abs() < 1_000.0, "{s:?}");
        assert!((s.p99_ns as f64 - 990_000.0).abs() < 1_000.0, "{s:?}");
        assert!((s.mean_ns - 500_050.0).abs() < 1_000.0, "{s:?}");
        let mut out = Vec::new();
        write_hgrm(&mut out, &h).unwrap();
        let text = String::from_utf8(out).unwrap();
        let last = text
            .lines()
            .rfind(|l| !l.starts_with('#') && !l.trim().is_empty())
            .unwrap();
        // The last line reaches percentile 1 with every sample counted, at the max (in us).
        let cols: Vec<&str> = last.split_whitespace().collect();
        assert_eq!(cols[1].parse::<f64>().unwrap(), 1.0, "{last}");
        assert_eq!(cols[2], "10000", "{last}");
        assert!(
            (cols[0].parse::<f64>().unwrap() - 1000.0).abs() < 1.0,
            "{last}"
        );
        assert!(text.contains("Total count    =        10000"), "{text}");
    }

    #[test]
    fn out_of_range_values_are_clamped_not_lost() {
        let mut h = histogram();
        record(&mut h, 0);
        record(&mut h, u64::MAX);
        assert_eq!(h.len(), 2);
        assert_eq!(Latency::of(&h).min_ns, 1);
    }
}
