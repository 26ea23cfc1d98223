//! The three executables and the processes started from them: where the binaries are
//! ([`Binaries`]), which is which ([`Role`]), and starting them so that none outlives its
//! session ([`Children`], `PR_SET_PDEATHSIG`).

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
    pub fn name(self) -> &'static str {
        match self {
            Role::Plant => "plant",
            Role::Controller => "controller",
            Role::Injector => "fault-injector",
        }
    }
}

/// Where the `plant`, `controller` and `fault-injector` executables are.
#[derive(Clone, Debug)]
pub struct Binaries {
    pub dir: PathBuf,
}

impl Binaries {
    /// The directory of the running executable, or its parent (test executables live in
    /// `target/<profile>/deps`, the binaries in `target/<profile>`).
    pub fn next_to_current_exe() -> Result<Self, CosimError> {
        let exe = std::env::current_exe().map_err(CosimError::CurrentExe)?;
        let mut dir = exe.parent().map(Path::to_path_buf);
        while let Some(d) = dir {
            if Role::ALL.iter().all(|r| d.join(r.name()).is_file()) {
                return Ok(Self { dir: d });
            }
            dir = d.parent().map(Path::to_path_buf);
            if dir.as_ref().is_some_and(|p| p.ends_with("target")) {
                break;
            }
        }
        Err(CosimError::NoBinaries(exe))
    }

    pub fn path(&self, role: Role) -> PathBuf {
        self.dir.join(role.name())
    }
}

/// Kills and reaps its children when dropped.
#[derive(Default)]
pub struct Children {
    pub list: Vec<(String, Child)>,
}

/// Sends `signal` to a child that has not been reaped.
pub(crate) fn signal(c: &Child, signal: i32) {
    // SAFETY: kill(2) takes plain integers and touches no memory of ours; the pid is that of a
    // child we have not reaped yet, so it cannot have been reused by another process.
    unsafe {
        libc::kill(c.id() as i32, signal);
    }
}

impl Children {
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

impl Drop for Children {
    fn drop(&mut self) {
        let mut killed = false;
        for (_, c) in self.list.iter_mut() {
            if let Ok(None) = c.try_wait() {
                let _ = c.kill();
                killed = true;
            }
            let _ = c.wait();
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

/// Starts `program` with `args`, its stdout and stderr into the file `out`, to die with this
/// process.
pub(crate) fn spawn(program: &Path, args: &[String], out: &Path) -> Result<Child, CosimError> {
    let f = File::create(out).map_err(|e| CosimError::write(out, e))?;
    let g = f.try_clone().map_err(|e| CosimError::write(out, e))?;
    let parent = std::process::id() as libc::pid_t;
    let mut cmd = Command::new(program);
    cmd.args(args).stdin(Stdio::null()).stdout(f).stderr(g);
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
