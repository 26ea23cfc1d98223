//! The one layout of the timing benches' reports (`bench step`, `bench loop`, `bench
//! lockstep`): Markdown, its columns padded so that it reads as well in a terminal as pasted
//! into the README (`scripts/timing-tables.sh` runs all three). Each report comes with the
//! command that produced it, the CPU model (`/proc/cpuinfo` "model name"), the number of CPUs,
//! the date (UTC) and the load average when it was taken, so a table says where and when it
//! was measured.
//!
//! ```
//! use bench::timing::markdown::{civil_from_days, table};
//! assert_eq!(civil_from_days(0), (1970, 1, 1));
//! let t = table(&["entry", "p50"], &[vec!["clock".into(), "30".into()]]);
//! assert_eq!(t, "| entry | p50 |\n|-------|-----|\n| clock | 30  |\n");
//! ```

use std::time::{SystemTime, UNIX_EPOCH};

/// The first "model name" of a `/proc/cpuinfo` text.
pub fn cpu_model_in(cpuinfo: &str) -> Option<String> {
    cpuinfo.lines().find_map(|l| {
        let (key, value) = l.split_once(':')?;
        (key.trim() == "model name").then(|| value.trim().to_string())
    })
}

/// This machine's CPU model (`/proc/cpuinfo` "model name"), or `unknown CPU`.
pub fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| cpu_model_in(&t))
        .unwrap_or_else(|| "unknown CPU".to_string())
}

/// The proleptic Gregorian date `(year, month, day)` of `days` since 1970-01-01 (Howard
/// Hinnant's `civil_from_days`).
pub fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let month = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let year = yoe + era * 400 + i64::from(month <= 2);
    (year, month, day)
}

/// Today's date, UTC, as `YYYY-MM-DD`.
pub fn today() -> String {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (y, m, d) = civil_from_days((secs / 86_400) as i64);
    format!("{y:04}-{m:02}-{d:02}")
}

/// The command line of this process as typed, `bench` first (arguments with spaces quoted).
pub fn command_line() -> String {
    let args = std::env::args().skip(1).map(|a| {
        if a.is_empty() || a.contains(char::is_whitespace) {
            format!("'{a}'")
        } else {
            a
        }
    });
    std::iter::once("bench".to_string())
        .chain(args)
        .collect::<Vec<_>>()
        .join(" ")
}

/// The CPUs online on this machine (not this thread's affinity mask, which `--cpu` narrows).
pub fn online_cpus() -> usize {
    // SAFETY: `sysconf` takes a constant by value and only returns a number.
    let n = unsafe { libc::sysconf(libc::_SC_NPROCESSORS_ONLN) };
    usize::try_from(n).unwrap_or(0).max(1)
}

/// The line above a table: the command, CPU model, CPUs, date and the 1-minute load average.
pub fn header() -> String {
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|t| t.split_whitespace().next().map(str::to_string))
        .unwrap_or_else(|| "?".to_string());
    format!(
        "`{}` on {} ({} CPUs), {}, load average {load} at the end:",
        command_line(),
        cpu_model(),
        online_cpus(),
        today()
    )
}

/// A Markdown table: a header row, the separator, one line per row (cells as given), each
/// column padded to its widest cell.
pub fn table(headers: &[&str], rows: &[Vec<String>]) -> String {
    let head: Vec<String> = headers.iter().map(|h| h.to_string()).collect();
    let width = |c: usize| {
        std::iter::once(&head)
            .chain(rows)
            .filter_map(|r| r.get(c))
            .map(|cell| cell.chars().count())
            .max()
            .unwrap_or(0)
    };
    let widths: Vec<usize> = (0..headers.len()).map(width).collect();
    let line = |cells: &[String]| {
        let padded: Vec<String> = cells
            .iter()
            .enumerate()
            .map(|(c, cell)| format!("{cell:<w$}", w = widths.get(c).copied().unwrap_or(0)))
            .collect();
        format!("| {} |\n", padded.join(" | "))
    };
    let mut out = line(&head);
    for w in &widths {
        out += &format!("|{}", "-".repeat(w + 2));
    }
    out += "|\n";
    for r in rows {
        out += &line(r);
    }
    out
}

/// The cells of a [`table`] line, trimmed (`None` for a line that is not a row).
pub fn cells(line: &str) -> Option<Vec<&str>> {
    let inner = line.trim().strip_prefix('|')?.strip_suffix('|')?;
    Some(inner.split('|').map(str::trim).collect())
}

/// Microseconds with one decimal, from nanoseconds.
pub fn us(ns: u64) -> String {
    format!("{:.1}", ns as f64 / 1e3)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_model_name_is_read_from_cpuinfo() {
        let text = "processor\t: 0\nvendor_id\t: GenuineIntel\nmodel name\t: Intel(R) Xeon(R) Processor\nflags\t\t: fpu\n\nprocessor\t: 1\nmodel name\t: other\n";
        assert_eq!(
            cpu_model_in(text).as_deref(),
            Some("Intel(R) Xeon(R) Processor")
        );
        assert_eq!(cpu_model_in("processor : 0\n"), None);
    }

    #[test]
    fn days_become_calendar_dates() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(59), (1970, 3, 1));
        // 2000-02-29 (a leap day of a century divisible by 400) and 2026-12-16.
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
        assert_eq!(civil_from_days(20_803), (2026, 12, 16));
        assert_eq!(civil_from_days(-1), (1969, 12, 31));
        let t = today();
        assert_eq!((t.len(), &t[4..5], &t[7..8]), (10, "-", "-"), "{t}");
    }

    #[test]
    fn a_table_has_one_separator_cell_per_column() {
        let t = table(
            &["a", "b", "c"],
            &[vec!["1".into(), "2".into(), "3".into()]],
        );
        assert_eq!(t, "| a | b | c |\n|---|---|---|\n| 1 | 2 | 3 |\n");
        let t = table(&["figure", "p50"], &[vec!["tick".into(), "12.5".into()]]);
        assert_eq!(
            t,
            "| figure | p50  |\n|--------|------|\n| tick   | 12.5 |\n"
        );
        assert_eq!(cells(t.lines().nth(2).unwrap()), Some(vec!["tick", "12.5"]));
        assert_eq!(cells("not a row"), None);
        assert_eq!(us(1_260), "1.3");
        assert!(command_line().starts_with("bench"));
        // At least the CPUs this thread may use.
        assert!(online_cpus() >= quad_wire::ipc::rt::allowed_cpus().len());
    }
}
