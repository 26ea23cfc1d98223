//! Running many cases on this machine, in parallel on rayon's pool (every core, unless the
//! caller built a smaller pool or set `RAYON_NUM_THREADS`).

use crate::campaign::Campaign;
use crate::row::Row;
use crate::run::run_case;
use rayon::prelude::*;
use std::ops::Range;

/// Runs cases `0..cases` under `seed` on every core; calls `progress` with each row as its case
/// finishes (from any worker, in no particular order). The rows come back sorted by case.
pub fn run_local(
    campaign: &Campaign,
    cases: u64,
    seed: u64,
    progress: impl Fn(&Row) + Sync,
) -> Vec<Row> {
    run_range(campaign, 0..cases, seed, progress)
}

/// [`run_local`] for the cases `range` only: what one worker of a distributed campaign runs
/// (its rows are those cases' rows of the whole campaign, whichever worker runs them).
pub fn run_range(
    campaign: &Campaign,
    range: Range<u64>,
    seed: u64,
    progress: impl Fn(&Row) + Sync,
) -> Vec<Row> {
    // One case per task: a case is milliseconds, far more than a task costs, and the slow
    // ones (stable to the end) and the fast ones (stopped at a loss) then share out evenly.
    let len = usize::try_from(range.end.saturating_sub(range.start))
        .expect("a range of cases that fits in memory");
    let mut rows: Vec<Row> = (0..len)
        .into_par_iter()
        .with_max_len(1)
        .map(|i| {
            let index = range.start + i as u64;
            let row = run_case(&campaign.case(seed, index));
            progress(&row);
            row
        })
        .collect();
    // `collect` on an indexed parallel iterator keeps the order; sorting states the contract.
    rows.sort_by_key(|r| r.case);
    rows
}
