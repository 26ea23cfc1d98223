//! The nonlinear rigid-body model `x_dot = f(x, Gamma)` (paper section 2), written from the
//! clean eqs. 5, 6, 8 and 10. The printed eq. 13 has misprints (its left-hand side repeats
//! `R` and `Z`, and its moment rows divide by the wrong inertias); see `docs/paper-notes.md`.

use crate::plant::actuator::Wrench;
use crate::plant::effects::Air;
use crate::plant::trig::sin_cos3;
use crate::{State, Vehicle};

/// The state derivative for thrust and moments `gamma = [T L M N]`.
///
/// NED frame: `Z` is down, thrust `T` acts along body `-z`. Always inlined, so that it is
/// compiled into each code path of [`crate::plant::integrator::step`].
#[inline(always)]
pub fn derivative(v: &Vehicle, x: &State, gamma: &Wrench) -> State {
    derivative_in(v, x, gamma, None)
}

/// [`derivative`] in moving air (`crate::plant::effects::wind`): with `Some(air)` the body
/// acceleration gains the linear drag `-D (v_b - S_b w)` on the velocity relative to the wind
/// `w`; with `None` it is [`derivative`], the same operations.
#[inline(always)]
pub fn derivative_in(v: &Vehicle, x: &State, gamma: &Wrench, air: Option<&Air>) -> State {
    let (u, vv, w) = (x[0], x[1], x[2]);
    let (p, q, r) = (x[3], x[4], x[5]);
    let (phi, theta, psi) = (x[9], x[10], x[11]);
    let (t, l, m, n) = (gamma[0], gamma[1], gamma[2], gamma[3]);
    let [(sf, cf), (st, ct), (sp, cp)] = sin_cos3([phi, theta, psi]);
    let sec_t = 1.0 / ct;
    let tt = st * sec_t;
    let g = v.g;
    // Eq. 8's rotation S_b^T (body to NED), named once for the position rates and the wind.
    let (r11, r12, r13) = (cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf);
    let (r21, r22, r23) = (sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf);
    let (r31, r32, r33) = (st, ct * sf, ct * cf);

    // Eq. 5: translational dynamics in the body frame.
    let mut u_dot = -g * st - (q * w - r * vv);
    let mut v_dot = g * ct * sf - (r * u - p * w);
    let mut w_dot = -t / v.mass + g * ct * cf - (p * vv - q * u);
    if let Some(air) = air {
        // The wind in the body frame, S_b w (the transpose of eq. 8's rotation), and the drag
        // on the velocity relative to it.
        let [wn, we, wd] = air.wind;
        let wx = r11 * wn + r21 * we - r31 * wd;
        let wy = r12 * wn + r22 * we + r32 * wd;
        let wz = r13 * wn + r23 * we + r33 * wd;
        u_dot -= air.drag[0] * (u - wx);
        v_dot -= air.drag[1] * (vv - wy);
        w_dot -= air.drag[2] * (w - wz);
    }

    // Eq. 6: rotational dynamics (Euler's equations, diagonal inertia).
    let p_dot = l / v.ix - (v.iz - v.iy) / v.ix * q * r;
    let q_dot = m / v.iy - (v.ix - v.iz) / v.iy * r * p;
    let r_dot = n / v.iz - (v.iy - v.ix) / v.iz * p * q;

    // Eq. 8: NED position rates, S_b^T [U V W].
    let x_dot = r11 * u + r12 * vv + r13 * w;
    let y_dot = r21 * u + r22 * vv + r23 * w;
    let z_dot = -r31 * u + r32 * vv + r33 * w;

    // Eq. 10: Euler angle rates.
    let phi_dot = p + tt * sf * q + tt * cf * r;
    let theta_dot = cf * q - sf * r;
    let psi_dot = (sf * sec_t) * q + (cf * sec_t) * r;

    State::from_column_slice(&[
        u_dot, v_dot, w_dot, p_dot, q_dot, r_dot, x_dot, y_dot, z_dot, phi_dot, theta_dot, psi_dot,
    ])
}
