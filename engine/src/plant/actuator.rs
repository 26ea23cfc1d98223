//! Actuator model: squared rotor voltages to thrust and body moments, with rotor faults
//! (paper section 2.2, eqs. 16-21).

use crate::{Input, Vehicle};
use nalgebra::{Matrix4, Vector4};

/// Thrust and body moments `Gamma = [T L M N]` (eq. 12), in N and N m.
pub type Wrench = Vector4<f64>;

/// The control allocation matrix `Lambda` of eq. 19: rotor `i` squared voltage to `[T L M N]`.
///
/// Read against `r x F` for a thrust along body `-z`, eq. 19 puts rotor 1 on the +x (nose) arm,
/// rotor 2 on +y (right), rotor 3 on -x and rotor 4 on -y; rotors 1 and 3 give positive yaw
/// torque, rotors 2 and 4 negative.
pub fn allocation(v: &Vehicle) -> Matrix4<f64> {
    let (kf, lk, kt) = (v.kf, v.arm * v.kf, v.ktau);
    Matrix4::new(
        kf, kf, kf, kf, //
        0.0, -lk, 0.0, lk, //
        lk, 0.0, -lk, 0.0, //
        kt, -kt, kt, -kt,
    )
}

/// Saturates commanded squared voltages to what the battery can give, `[0, v_max^2]`
/// (section 2.1). A NaN command is treated as 0 V: a rotor cannot be driven by a NaN.
#[inline(always)]
pub fn saturate(v: &Vehicle, u: &Input) -> Input {
    let u_max = v.u_max();
    u.map(|ui| {
        if ui.is_nan() {
            0.0
        } else {
            ui.clamp(0.0, u_max)
        }
    })
}

/// The full actuator model `Gamma = Lambda Delta sat(U)` (eq. 21).
///
/// `delta[i]` is the thrust/torque fraction left on rotor `i + 1` (eq. 20). The fault scales the
/// rotor's effect after saturation, so a rotor at `delta` can give at most `delta v_max^2`: the
/// "reduced maximum supply voltage" of section 5 (8.76 V at `delta = 0.35`).
#[inline(always)]
pub fn wrench(v: &Vehicle, u: &Input, delta: &[f64; 4]) -> Wrench {
    let us = saturate(v, u);
    let effective = Input::from_fn(|i, _| delta[i] * us[i]);
    allocation(v) * effective
}
