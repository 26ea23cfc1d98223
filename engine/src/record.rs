//! One logged tick and its CSV form, `bench run --csv`'s. The plant process's log
//! (`plant::log::LogLine`, its one serde row type) begins with the same columns under the same
//! names, so the two files can be compared column by column (a test in `plant::log` holds it
//! to that, value for value, bit for bit).

use crate::{Algorithm, INPUT_NAMES, Input, OUTPUT_NAMES, Reference, STATE_NAMES, State};
use std::io::{self, Write};

/// What happened at one tick: the state at the start of the tick, the command applied over it,
/// the rotor faults in force, the reference and the algorithm that computed the command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickRecord {
    /// Tick number k; the record describes `t = k * 1 ms`.
    pub tick: u64,
    /// State `x_k` at the start of the tick.
    pub x: State,
    /// Squared voltages applied over the tick (after saturation), V^2.
    pub u: Input,
    /// Rotor faults in force over the tick.
    pub delta: [f64; 4],
    /// Reference in force.
    pub reference: Reference,
    /// Algorithm that produced `u`.
    pub controller: Algorithm,
}

impl TickRecord {
    /// Simulated time of the tick, s.
    pub fn t(&self) -> f64 {
        crate::Tick(self.tick).seconds()
    }

    /// The CSV header: `t`, the 12 states, `U1..U4`, `delta1..delta4`, `controller`, and the
    /// reference `X_ref Y_ref Z_ref psi_ref`.
    pub fn csv_header() -> String {
        let mut h = vec!["t".to_string()];
        h.extend(STATE_NAMES.iter().map(|s| s.to_string()));
        h.extend(INPUT_NAMES.iter().map(|s| s.to_string()));
        h.extend((1..=4).map(|i| format!("delta{i}")));
        h.push("controller".into());
        h.extend(OUTPUT_NAMES.iter().map(|s| format!("{s}_ref")));
        h.join(",")
    }

    /// Writes the record as one CSV line (without newline). Floats are written in Rust's
    /// shortest round-trip form, so a CSV read back gives the same bits.
    pub fn write_csv(&self, w: &mut impl Write) -> io::Result<()> {
        write_csv_columns(
            w,
            self.tick,
            &self.x,
            &self.u,
            &self.delta,
            Some(self.controller),
            &self.reference,
        )
    }
}

/// Writes the columns of [`TickRecord::csv_header`] for one tick (without newline); a tick
/// with no controller yet writes `none`, as the plant's log does before its first command.
pub fn write_csv_columns(
    w: &mut impl Write,
    tick: u64,
    x: &State,
    u: &Input,
    delta: &[f64; 4],
    controller: Option<Algorithm>,
    reference: &Reference,
) -> io::Result<()> {
    write!(w, "{}", crate::Tick(tick).seconds())?;
    for v in x.iter().chain(u.iter()).chain(delta.iter()) {
        write!(w, ",{v}")?;
    }
    match controller {
        Some(a) => write!(w, ",{a}")?,
        None => write!(w, ",none")?,
    }
    for v in reference.iter() {
        write!(w, ",{v}")?;
    }
    Ok(())
}
