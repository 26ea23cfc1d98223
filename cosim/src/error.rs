//! Why a co-simulation could not be started or finished.

use std::path::{Path, PathBuf};

/// Why a co-simulation could not be started or finished.
#[derive(Debug, thiserror::Error)]
pub enum CosimError {
    #[error("cannot find this executable: {0}")]
    CurrentExe(std::io::Error),
    #[error(
        "cannot find the {names} executables in {}: build them first (cargo build --release --workspace)",
        searched.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(", ")
    )]
    NoBinaries {
        names: String,
        searched: Vec<PathBuf>,
    },
    #[error("cannot write {}: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The scenario cannot be handed to the fault injector as a file.
    #[error(transparent)]
    Scenario(#[from] quad_engine::scenario::file::WriteError),
    #[error("cannot start {}: {source}", program.display())]
    Start {
        program: PathBuf,
        source: std::io::Error,
    },
    #[error("the co-simulation did not finish within {seconds} s: {report}")]
    Timeout { seconds: f64, report: String },
    #[error("interrupted by {signal}: stopped {stopped} and removed the run's temporary files")]
    Interrupted {
        signal: &'static str,
        stopped: String,
    },
    #[error(transparent)]
    Log(#[from] plant::log::LogError),
    #[error(transparent)]
    Ipc(#[from] quad_wire::ipc::IpcError),
}

impl CosimError {
    pub(crate) fn write(path: &Path, source: std::io::Error) -> Self {
        Self::Write {
            path: path.to_path_buf(),
            source,
        }
    }
}
