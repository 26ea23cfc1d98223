//! The plant's nonlinear model agrees with the controller's hover linearisation (eqs. 45-47),
//! and the integrator converges at fourth order.

use quad_engine::control::design::linear::HoverModel;
use quad_engine::plant::actuator::wrench;
use quad_engine::plant::integrator::{StepConfig, step};
use quad_engine::plant::model::derivative;
use quad_engine::{Input, State, Vehicle};

#[test]
fn numerical_jacobian_at_hover_equals_a_and_b() {
    let v = Vehicle::DRAGANFLY_X_PRO;
    let lin = HoverModel::new(&v);
    let u0 = Input::repeat(v.hover_squared_voltage());
    let f = |x: &State, u: &Input| derivative(&v, x, &wrench(&v, u, &[1.0; 4]));
    let h = 1e-6;
    for j in 0..12 {
        let mut xp = State::zeros();
        let mut xm = State::zeros();
        xp[j] = h;
        xm[j] = -h;
        let col = (f(&xp, &u0) - f(&xm, &u0)) / (2.0 * h);
        for i in 0..12 {
            assert!(
                (col[i] - lin.a[(i, j)]).abs() < 1e-6,
                "A[{i}][{j}]: {} vs {}",
                col[i],
                lin.a[(i, j)]
            );
        }
    }
    for j in 0..4 {
        let mut up = u0;
        let mut um = u0;
        up[j] += h;
        um[j] -= h;
        let col = (f(&State::zeros(), &up) - f(&State::zeros(), &um)) / (2.0 * h);
        for i in 0..12 {
            assert!(
                (col[i] - lin.b[(i, j)]).abs() < 1e-6,
                "B[{i}][{j}]: {} vs {}",
                col[i],
                lin.b[(i, j)]
            );
        }
    }
}

#[test]
fn rk4_converges_at_fourth_order() {
    let v = Vehicle::DRAGANFLY_X_PRO;
    let mut x0 = State::zeros();
    x0[3] = 0.5; // roll rate
    x0[5] = 0.8; // yaw rate
    x0[0] = 1.0;
    let u = Input::new(60.0, 50.0, 45.0, 55.0);
    let run = |substeps: u32| {
        let cfg = StepConfig { dt: 1e-2, substeps };
        let mut x = x0;
        for _ in 0..100 {
            x = step(&v, &x, &u, &[0.7, 1.0, 1.0, 1.0], &cfg);
        }
        x
    };
    let reference = run(64);
    let e1 = (run(1) - reference).norm();
    let e2 = (run(2) - reference).norm();
    let ratio = e1 / e2;
    assert!(
        (12.0..20.0).contains(&ratio),
        "error ratio {ratio} (e1 {e1}, e2 {e2}), expected ~16"
    );
}

#[test]
fn saturation_and_faults_shape_the_wrench() {
    let v = Vehicle::DRAGANFLY_X_PRO;
    let over = Input::new(1e6, -5.0, f64::NAN, 0.0);
    let g = wrench(&v, &over, &[0.5, 1.0, 1.0, 1.0]);
    // Rotor 1 saturates at v_max^2 and keeps half; the negative and NaN commands give 0.
    assert!((g[0] - v.kf * 0.5 * v.u_max()).abs() < 1e-9);
    assert!(g.iter().all(|c| c.is_finite()));
}
