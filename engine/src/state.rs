//! The state, input and output vectors and their element names (eqs. 11, 12, 56).

use nalgebra::SVector;

/// `x = [U V W P Q R X Y Z phi theta psi]` (eq. 11): body velocities (m/s), body rates (rad/s),
/// NED position (m), Euler angles (rad).
pub type State = SVector<f64, 12>;

/// Commanded squared rotor voltages `U = [v1^2 v2^2 v3^2 v4^2]` in V^2 (section 2.2).
pub type Input = SVector<f64, 4>;

/// Regulated output `y = C x = [X Y Z psi]` (eq. 56).
pub type Output = SVector<f64, 4>;

/// Reference `r` for the output `y = [X Y Z psi]`.
pub type Reference = SVector<f64, 4>;

/// Names of the state elements, in order, as used in CSV headers.
pub const STATE_NAMES: [&str; 12] = [
    "U", "V", "W", "P", "Q", "R", "X", "Y", "Z", "phi", "theta", "psi",
];

/// Names of the input elements.
pub const INPUT_NAMES: [&str; 4] = ["U1", "U2", "U3", "U4"];

/// Names of the output elements.
pub const OUTPUT_NAMES: [&str; 4] = ["X", "Y", "Z", "psi"];

/// Indices into the state vector.
pub mod ix {
    pub const U: usize = 0;
    pub const V: usize = 1;
    pub const W: usize = 2;
    pub const P: usize = 3;
    pub const Q: usize = 4;
    pub const R: usize = 5;
    pub const X: usize = 6;
    pub const Y: usize = 7;
    pub const Z: usize = 8;
    pub const PHI: usize = 9;
    pub const THETA: usize = 10;
    pub const PSI: usize = 11;
    /// The state indices that make up the output `y = [X Y Z psi]` (eq. 56).
    pub const OUTPUT: [usize; 4] = [X, Y, Z, PSI];
}

/// The output `y = C x` (eq. 56).
pub fn output(x: &State) -> Output {
    Output::new(x[ix::X], x[ix::Y], x[ix::Z], x[ix::PSI])
}
