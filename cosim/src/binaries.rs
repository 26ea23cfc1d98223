//! The executables and the processes started from them: where cargo put them ([`find_dir`],
//! [`Binaries`]), which is which ([`Role`]), and the one supervisor of child processes
//! ([`Children`]): each child dies with the process that started it (`PR_SET_PDEATHSIG`), and
//! is killed and reaped when its supervisor is dropped.

use crate::error::CosimError;
use std::fs::File;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// How long [`Children::stop`] waits after SIGTERM before it sends SIGKILL.
pub const STOP_GRACE: Duration = Duration::from_secs(3);

/// One of the three processes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Role {
    Plant,
    Controller,
    Injector,
}

impl Role {
    pub const ALL: [Role; 3] = [Role::Plant, Role::Controller, Role::Injector];
    /// The name of its executable (and of its process in a session).
    pub fn name(self) -> &'static str {
        match self {
            Role::Plant => "plant",
            Role::Controller => "controller",
            Role::Injector => "fault-injector",
        }
    }
}

/// The directories cargo's executables may be in, nearest first: that of the running
/// executable and each one above it below `target/` (tests live in `target/<profile>/deps`,
/// examples in `target/<profile>/examples`, the binaries in `target/<profile>`).
pub fn search_dirs() -> Result<Vec<PathBuf>, CosimError> {
    let exe = std::env::current_exe().map_err(CosimError::CurrentExe)?;
    let mut dirs = Vec::new();
    let mut dir = exe.parent();
    while let Some(d) = dir {
        dirs.push(d.to_path_buf());
        dir = d.parent().filter(|p| !p.ends_with("target"));
    }
    Ok(dirs)
}

/// The first of [`search_dirs`] that holds every executable in `names`.
pub fn find_dir(names: &[&str]) -> Result<PathBuf, CosimError> {
    let dirs = search_dirs()?;
    match dirs
        .iter()
        .find(|d| names.iter().all(|n| d.join(n).is_file()))
    {
        Some(d) => Ok(d.clone()),
        None => Err(CosimError::NoBinaries {
            names: names.join(", "),
            searched: dirs,
        }),
    }
}

/// Where the `plant`, `controller` and `fault-injector` executables are.
#[derive(Clone, Debug)]
pub struct Binaries {
    pub dir: PathBuf,
}

impl Binaries {
    /// The directory of [`search_dirs`] that holds all three.
    pub fn next_to_current_exe() -> Result<Self, CosimError> {
        find_dir(&Role::ALL.map(Role::name)).map(|dir| Self { dir })
    }

    pub fn path(&self, role: Role) -> PathBuf {
        self.dir.join(role.name())
    }
}

/// Where a child's standard output and error go.
#[derive(Clone, Debug)]
pub enum Output {
    /// Both into this file (created, or truncated).
    File(PathBuf),
    /// Pipes, taken by the caller from the [`Child`] ([`Children::get_mut`]).
    Piped,
}

/// The supervisor of child processes, each started under a name: every child gets SIGTERM
/// from the kernel if this process dies (`PR_SET_PDEATHSIG`), and those still running when it
/// is dropped are killed and reaped, so no error path or panic leaves one behind.
#[derive(Default)]
pub struct Children {
    list: Vec<(String, Child)>,
}

/// Sends `signal` to a child that has not been reaped.
fn signal(c: &Child, signal: i32) {
    // SAFETY: kill(2) takes plain integers and touches no memory of ours; the pid is that of a
    // child we have not reaped yet, so it cannot have been reused by another process.
    unsafe {
        libc::kill(c.id() as i32, signal);
    }
}

impl Children {
    /// Starts `program` with `args` under `name`, its output to `output`, stdin empty.
    pub fn start(
        &mut self,
        name: &str,
        program: &Path,
        args: &[String],
        output: Output,
    ) -> Result<&mut Child, CosimError> {
        let child = spawn(program, args, &output)?;
        self.list.push((name.to_string(), child));
        Ok(&mut self.list.last_mut().expect("just pushed").1)
    }

    /// The names, in start order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.list.iter().map(|(n, _)| n.as_str())
    }

    /// Every child with its name, in start order.
    pub fn iter_mut(&mut self) -> impl Iterator<Item = (&str, &mut Child)> {
        self.list.iter_mut().map(|(n, c)| (n.as_str(), c))
    }

    /// The first child started under `name`.
    pub fn get_mut(&mut self, name: &str) -> Option<&mut Child> {
        self.list
            .iter_mut()
            .find(|(n, _)| n == name)
            .map(|(_, c)| c)
    }

    /// The process id of the child started under `name`.
    pub fn pid(&self, name: &str) -> Option<u32> {
        self.list
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, c)| c.id())
    }

    /// Sends `sig` to the child started under `name` if it has not been reaped.
    pub fn signal(&mut self, name: &str, sig: i32) {
        if let Some(c) = self.get_mut(name)
            && let Ok(None) = c.try_wait()
        {
            signal(c, sig);
        }
    }

    /// Kills the child started under `name` with SIGKILL (it cannot clean up or say goodbye)
    /// and reaps it; what it left in iceoryx2 is for its peers to notice (a caller that wants
    /// it gone calls `quad_wire::ipc::cleanup_dead_nodes`). Returns whether it was running.
    pub fn kill(&mut self, name: &str) -> bool {
        self.get_mut(name).is_some_and(kill_and_reap)
    }

    /// Stops every child still running: SIGTERM (each stops as on Ctrl-C), then SIGKILL to any
    /// still running after `grace`; reaps them all and cleans up after any it had to kill.
    /// Returns their names.
    pub fn stop(&mut self, grace: Duration) -> Vec<String> {
        let mut names = Vec::new();
        for (n, c) in self.list.iter_mut() {
            if let Ok(None) = c.try_wait() {
                signal(c, libc::SIGTERM);
                names.push(n.clone());
            }
        }
        let t0 = Instant::now();
        while t0.elapsed() < grace
            && self
                .list
                .iter_mut()
                .any(|(_, c)| matches!(c.try_wait(), Ok(None)))
        {
            std::thread::sleep(Duration::from_millis(10));
        }
        drop(std::mem::take(self));
        names
    }
}

/// Kills `c` if it is still running, and reaps it; returns whether it was running.
fn kill_and_reap(c: &mut Child) -> bool {
    let running = matches!(c.try_wait(), Ok(None));
    if running {
        let _ = c.kill();
    }
    let _ = c.wait();
    running
}

impl Drop for Children {
    fn drop(&mut self) {
        let mut killed = false;
        for (_, c) in self.list.iter_mut() {
            killed |= kill_and_reap(c);
        }
        if killed {
            // A killed process cannot release its iceoryx2 resources; remove them now.
            quad_wire::ipc::cleanup_dead_nodes();
        }
    }
}

/// In the child, before exec: SIGTERM when the spawning thread's process dies; refuses to start
/// if it already has (the child was re-parented before the request took effect).
fn die_with_parent(parent: libc::pid_t) -> std::io::Result<()> {
    // SAFETY: prctl(PR_SET_PDEATHSIG) and getppid are async-signal-safe system calls that take
    // and return plain integers; nothing here allocates or touches shared memory, as required
    // between fork and exec.
    unsafe {
        if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM as libc::c_ulong) != 0 {
            return Err(std::io::Error::last_os_error());
        }
        if libc::getppid() != parent {
            return Err(std::io::Error::from_raw_os_error(libc::ESRCH));
        }
    }
    Ok(())
}

/// Starts `program` with `args`, its stdout and stderr to `output`, to die with this process.
fn spawn(program: &Path, args: &[String], output: &Output) -> Result<Child, CosimError> {
    let (out, err) = match output {
        Output::File(path) => {
            let f = File::create(path).map_err(|e| CosimError::write(path, e))?;
            let g = f.try_clone().map_err(|e| CosimError::write(path, e))?;
            (Stdio::from(f), Stdio::from(g))
        }
        Output::Piped => (Stdio::piped(), Stdio::piped()),
    };
    let parent = std::process::id() as libc::pid_t;
    let mut cmd = Command::new(program);
    cmd.args(args).stdin(Stdio::null()).stdout(out).stderr(err);
    // SAFETY: the hook runs in the forked child before exec and only makes async-signal-safe
    // system calls (see `die_with_parent`).
    unsafe {
        cmd.pre_exec(move || die_with_parent(parent));
    }
    cmd.spawn().map_err(|source| CosimError::Start {
        program: program.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn children_are_killed_and_reaped_when_dropped() {
        let mut c = Children::default();
        c.start("sleeper", Path::new("sleep"), &["30".into()], Output::Piped)
            .unwrap();
        let pid = c.pid("sleeper").unwrap();
        assert!(crate::process_alive(pid));
        drop(c);
        assert!(!crate::process_alive(pid));
    }

    #[test]
    fn a_child_can_be_killed_by_name_and_the_rest_stopped() {
        let dir = std::env::temp_dir().join(format!("cosim-children-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join("echo.out");
        let mut c = Children::default();
        let args = ["-c".to_string(), "echo hi; exec sleep 30".into()];
        c.start("a", Path::new("sh"), &args, Output::File(out.clone()))
            .unwrap();
        c.start("b", Path::new("sleep"), &["30".into()], Output::Piped)
            .unwrap();
        assert_eq!(c.names().collect::<Vec<_>>(), ["a", "b"]);
        assert!(c.kill("b"));
        assert!(!c.kill("b"), "already reaped");
        assert!(!c.kill("nobody"));
        let t0 = Instant::now();
        while std::fs::read_to_string(&out).unwrap_or_default() != "hi\n" {
            assert!(t0.elapsed() < Duration::from_secs(10), "no output");
            std::thread::sleep(Duration::from_millis(10));
        }
        assert_eq!(c.stop(Duration::from_secs(5)), ["a"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_missing_executable_names_where_it_was_looked_for() {
        let e = find_dir(&["no-such-executable"]).unwrap_err().to_string();
        let here = std::env::current_exe().unwrap();
        assert!(e.contains("no-such-executable"), "{e}");
        assert!(
            e.contains(&here.parent().unwrap().display().to_string()),
            "{e}"
        );
        let dirs = search_dirs().unwrap();
        assert!(dirs.iter().all(|d| !d.ends_with("target")), "{dirs:?}");
    }
}
