//! The bank that holds every algorithm, runs the active one and keeps the others tracking the
//! applied command (bumpless transfer). The interface it drives is [`crate::law::ControlLaw`].

use crate::design::Design;
use crate::l1::L1;
pub use crate::law::Algorithm;
use crate::law::ControlLaw;
use crate::lqr::Lqr;
use crate::lqri::LqrI;
use quad_wire::{Input, Reference, State};

/// Every algorithm, designed once; one is active, the others track the applied command.
#[derive(Clone, Debug)]
pub struct ControllerBank {
    active: Algorithm,
    lqr: Lqr,
    lqri: LqrI,
    l1: L1,
}

impl ControllerBank {
    /// Builds every algorithm from one design.
    pub fn new(design: &Design, active: Algorithm) -> Self {
        Self {
            active,
            lqr: Lqr::new(design),
            lqri: LqrI::new(design),
            l1: L1::new(design),
        }
    }

    /// The algorithm whose command is applied.
    pub fn active(&self) -> Algorithm {
        self.active
    }

    /// Makes `algorithm` the active one from the next [`command`](Self::command) on.
    pub fn select(&mut self, algorithm: Algorithm) {
        self.active = algorithm;
    }

    fn law(&mut self, a: Algorithm) -> &mut dyn ControlLaw {
        match a {
            Algorithm::Lqr => &mut self.lqr,
            Algorithm::Lqri => &mut self.lqri,
            Algorithm::L1 => &mut self.l1,
        }
    }

    /// One tick: the active law computes the command, every other law tracks it.
    pub fn command(&mut self, x: &State, r: &Reference) -> Input {
        let active = self.active;
        let u = self.law(active).command(x, r);
        for a in Algorithm::ALL {
            if a != active {
                self.law(a).track(x, r, &u);
            }
        }
        u
    }

    /// Advances every law by one tick as if `applied` had been its output: what a warm-standby
    /// process does for a tick whose command came from another controller (or the plant's
    /// failsafe), so that its own command, when it is applied, continues from what the vehicle
    /// received.
    pub fn track(&mut self, x: &State, r: &Reference, applied: &Input) {
        for a in Algorithm::ALL {
            self.law(a).track(x, r, applied);
        }
    }

    /// Resets every law.
    pub fn reset(&mut self) {
        for a in Algorithm::ALL {
            self.law(a).reset();
        }
    }
}
