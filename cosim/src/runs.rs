//! One directory per `bench cosim` run, so that what a run killed with SIGKILL left is found
//! and removed by the next.

use std::path::{Path, PathBuf};

/// The prefix of a per-run directory made by [`run_dir`].
const RUN_DIR_PREFIX: &str = "run-";

/// `base/run-<pid>`: the directory for this process's run (its plant log and process outputs),
/// so that what a killed run left is found by [`remove_stale_run_dirs`].
pub fn run_dir(base: &Path) -> PathBuf {
    base.join(format!("{RUN_DIR_PREFIX}{}", std::process::id()))
}

/// Whether a process `pid` exists now (a zombie counts as gone: it runs nothing).
pub fn process_alive(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        // The state follows the command name in parentheses, which may itself contain ')'.
        Ok(stat) => stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().next())
            .is_some_and(|state| state != "Z" && state != "X"),
        Err(_) => false,
    }
}

/// Removes the `run-<pid>` directories under `base` whose process no longer exists (left by a
/// run killed with SIGKILL); returns how many. A directory whose pid was reused by another
/// process stays until that process has gone too.
pub fn remove_stale_run_dirs(base: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(base) else {
        return 0;
    };
    let mut removed = 0;
    for entry in entries.flatten() {
        let name = entry.file_name();
        let pid = name
            .to_str()
            .and_then(|n| n.strip_prefix(RUN_DIR_PREFIX))
            .and_then(|p| p.parse::<u32>().ok());
        if let Some(pid) = pid
            && pid != std::process::id()
            && !process_alive(pid)
            && std::fs::remove_dir_all(entry.path()).is_ok()
        {
            removed += 1;
        }
    }
    removed
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::process::Command;

    #[test]
    fn stale_run_directories_are_removed_and_live_ones_kept() {
        let base = std::env::temp_dir().join(format!("cosim-rundirs-{}", std::process::id()));
        let mine = run_dir(&base);
        std::fs::create_dir_all(&mine).unwrap();
        // A child that has exited and been reaped: its pid names a dead run.
        let mut child = Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        let stale = base.join(format!("run-{dead}"));
        std::fs::create_dir_all(&stale).unwrap();
        std::fs::write(stale.join("x-plant.csv"), "t\n").unwrap();
        let other = base.join("not-a-run");
        std::fs::create_dir_all(&other).unwrap();
        assert!(process_alive(std::process::id()));
        assert!(!process_alive(dead));
        assert_eq!(remove_stale_run_dirs(&base), 1);
        assert!(!stale.exists() && mine.exists() && other.exists());
        std::fs::remove_dir_all(&base).unwrap();
    }
}
