//! Why a campaign could not be loaded, or its rows not written or read. `Display` is always a
//! complete one-line message; a fault in the campaign file names the file, the line and the
//! field (`` rotor-faults.toml: line 7, field `depth`: min 0.6 is above max 0.2 ``), as the
//! scenario files of `quad_engine::scenario::file` do.

use std::path::PathBuf;

/// Why a campaign file was refused, or a results file could not be written or read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CampaignError {
    /// The campaign file could not be read.
    #[error("cannot read campaign file {}: {error}", .path.display())]
    Read {
        path: PathBuf,
        error: std::io::Error,
    },
    /// The text is not valid TOML, or does not have a campaign's shape (an unknown field, a
    /// missing `duration`, a value of the wrong type).
    #[error("{origin}: {}{message}", line_prefix(*.line))]
    Syntax {
        origin: String,
        line: Option<usize>,
        message: String,
    },
    /// A field has a value the campaign cannot use.
    #[error("{origin}: line {line}, field `{field}`: {problem}")]
    Field {
        origin: String,
        line: usize,
        field: String,
        problem: String,
    },
    /// A results file could not be written or read (I/O, Parquet or Arrow).
    #[error("{}: {message}", .path.display())]
    Results { path: PathBuf, message: String },
    /// A results file does not have the campaign schema (`docs/campaigns.md`).
    #[error("{}: not a campaign results file: {problem}", .path.display())]
    Schema { path: PathBuf, problem: String },
}

impl CampaignError {
    /// The 1-based line of the campaign file the error points at, when it points at one.
    pub fn line(&self) -> Option<usize> {
        match self {
            Self::Syntax { line, .. } => *line,
            Self::Field { line, .. } => Some(*line),
            Self::Read { .. } | Self::Results { .. } | Self::Schema { .. } => None,
        }
    }

    /// The field the error names, when it names one.
    pub fn field(&self) -> Option<&str> {
        match self {
            Self::Field { field, .. } => Some(field),
            _ => None,
        }
    }
}

fn line_prefix(line: Option<usize>) -> String {
    line.map(|l| format!("line {l}: ")).unwrap_or_default()
}
