//! The design reproduces the paper's printed numbers (eq. 50, eq. 49) and its solvers are exact.

use faer::Mat;
use quad_engine::Vehicle;
use quad_engine::control::design::{Design, DesignError, lyapunov, matrix::from_fixed};

/// Eq. 50 as printed, with rows 3-4 column 5 corrected (see docs/paper-notes.md).
const K1_PAPER: [[f64; 12]; 4] = [
    [
        -11.46, 0.0, -8.86, 0.0, 14.9, 6.27, -7.07, 0.0, -5.0, 0.0, 56.5, 5.0,
    ],
    [
        0.0, -11.46, -8.86, -14.9, 0.0, -6.27, 0.0, -7.07, -5.0, -56.5, 0.0, -5.0,
    ],
    [
        11.46, 0.0, -8.86, 0.0, -14.9, 6.27, 7.07, 0.0, -5.0, 0.0, -56.5, 5.0,
    ],
    [
        0.0, 11.46, -8.86, 14.9, 0.0, -6.27, 0.0, 7.07, -5.0, 56.5, 0.0, -5.0,
    ],
];

/// Number of decimals the paper prints for a value.
fn printed_decimals(v: f64) -> i32 {
    let s = format!("{v}");
    s.split('.').nth(1).map_or(0, |d| d.len() as i32)
}

#[test]
fn k1_matches_eq_50_to_its_printed_digits() {
    let d = Design::new(&Vehicle::DRAGANFLY_X_PRO).unwrap();
    for (i, row) in K1_PAPER.iter().enumerate() {
        for (j, &p) in row.iter().enumerate() {
            let tol = 0.5 * 10f64.powi(-printed_decimals(p).max(1)) + 1e-12;
            let got = d.k1[(i, j)];
            assert!(
                (got - p).abs() <= tol,
                "K1[{i}][{j}] = {got}, paper prints {p}"
            );
        }
    }
}

#[test]
fn eq_50_rows_3_4_column_5_are_misprints() {
    // As printed, row 3 has 0 and row 4 has 14.9 in the Q column; the design (and the symmetry
    // of rotors 1/3) gives -14.9 and 0.
    let d = Design::new(&Vehicle::DRAGANFLY_X_PRO).unwrap();
    assert!((d.k1[(2, 4)] + 14.9).abs() < 0.05);
    assert!(d.k1[(3, 4)].abs() < 1e-9);
    assert!((d.k1[(2, 4)] + d.k1[(0, 4)]).abs() < 1e-9);
}

#[test]
fn closed_loops_are_hurwitz_and_residuals_small() {
    let d = Design::new(&Vehicle::DRAGANFLY_X_PRO).unwrap();
    assert!(
        d.inner_loop_abscissa < 0.0,
        "A - B K1 abscissa {}",
        d.inner_loop_abscissa
    );
    assert!(d.lqri_abscissa < 0.0, "LQR+I abscissa {}", d.lqri_abscissa);
    assert!(
        d.k1_riccati_residual < 1e-9,
        "K1 residual {}",
        d.k1_riccati_residual
    );
    assert!(
        d.lqri_riccati_residual < 1e-9,
        "LQR+I residual {}",
        d.lqri_riccati_residual
    );
}

#[test]
fn lyapunov_of_the_inner_loop_is_exact_and_positive() {
    let d = Design::new(&Vehicle::DRAGANFLY_X_PRO).unwrap();
    let am = from_fixed(&d.a_m);
    let sol = lyapunov::solve(&am, &Mat::identity(12, 12)).unwrap();
    assert!(
        sol.relative_residual < 1e-9,
        "residual {}",
        sol.relative_residual
    );
    let ev = sol.p.self_adjoint_eigenvalues(faer::Side::Lower).unwrap();
    assert!(
        ev.iter().all(|&e| e > 0.0),
        "P is not positive definite: {ev:?}"
    );
}

#[test]
fn hover_voltage_and_fault_range() {
    let v = Vehicle::DRAGANFLY_X_PRO;
    // Eq. 49 with the printed constants; the paper prints 7.28 V (see docs/paper-notes.md).
    assert!((v.hover_voltage() - 7.2476).abs() < 1e-4);
    assert!((v.physical_delta_limit() - 0.2398).abs() < 1e-4);
    // Section 5: at delta = 0.35 the reduced maximum voltage is 8.76 V.
    assert!(((0.35f64).sqrt() * v.v_max - 8.76).abs() < 0.005);
}

#[test]
fn tracking_gain_inverts_the_dc_gain() {
    // Kg = -(C (A - B K1)^-1 B)^-1, so C (A - B K1)^-1 B Kg = -I.
    let d = Design::new(&Vehicle::DRAGANFLY_X_PRO).unwrap();
    let c = nalgebra::SMatrix::<f64, 4, 12>::from_fn(|i, j| d.model.c[(i, j)]);
    let dc = c * d.a_m.try_inverse().unwrap() * d.b * d.kg;
    assert!((dc + nalgebra::Matrix4::identity()).norm() < 1e-9, "{dc}");
}

#[test]
fn riccati_rejects_an_unstabilisable_pair() {
    // x_dot = x, no input: nothing can stabilise it.
    let a = Mat::<f64>::identity(1, 1);
    let b = Mat::<f64>::zeros(1, 1);
    let r = quad_engine::control::design::riccati::solve(
        &a,
        &b,
        &Mat::identity(1, 1),
        &Mat::identity(1, 1),
    );
    assert!(r.is_err());
}

#[test]
fn solver_errors_are_typed_and_name_the_solver() {
    // The unstabilisable pair above: whichever stage of the solver notices first, the result
    // is a design error with the usual prefix.
    let a = Mat::<f64>::identity(1, 1);
    let e = quad_engine::control::design::riccati::solve(
        &a,
        &Mat::zeros(1, 1),
        &Mat::identity(1, 1),
        &Mat::identity(1, 1),
    )
    .unwrap_err();
    assert!(
        e.to_string().starts_with("controller design failed: "),
        "{e}"
    );

    let e = quad_engine::control::design::riccati::solve(
        &Mat::identity(2, 2),
        &Mat::zeros(3, 1),
        &Mat::identity(2, 2),
        &Mat::identity(1, 1),
    )
    .unwrap_err();
    assert!(
        matches!(e, DesignError::RiccatiShape { b: (3, 1), .. }),
        "{e:?}"
    );
    assert!(e.to_string().contains("Riccati"), "{e}");

    let e = lyapunov::solve(&Mat::identity(2, 3), &Mat::identity(2, 2)).unwrap_err();
    assert_eq!(
        e,
        DesignError::LyapunovShape {
            a: (2, 3),
            q: (2, 2)
        }
    );
    assert!(
        e.to_string().contains("Lyapunov: A is 2x3, Q is 2x2"),
        "{e}"
    );

    // A = 0: every pair of eigenvalues sums to zero.
    let e = lyapunov::solve(&Mat::zeros(2, 2), &Mat::identity(2, 2)).unwrap_err();
    assert_eq!(e, DesignError::LyapunovSingular);
    assert!(e.to_string().contains("singular"), "{e}");
}

#[test]
fn the_design_inverts_ki_for_bumpless_tracking() {
    let d = Design::new(&Vehicle::DRAGANFLY_X_PRO).unwrap();
    assert!((d.ki * d.ki_inv - nalgebra::Matrix4::identity()).amax() < 1e-12);
}

#[test]
fn riccati_reports_an_unconverged_solution() {
    // Controllable in theory, but through an input 1e9 times too weak: the solver cannot reach
    // a solution to the accepted residual and says so rather than returning a bad gain.
    let a = Mat::from_fn(2, 2, |i, j| if i == j { (i + 1) as f64 } else { 0.0 });
    let b = Mat::from_fn(2, 1, |_, _| 1e-9);
    let e = quad_engine::control::design::riccati::solve(
        &a,
        &b,
        &Mat::identity(2, 2),
        &Mat::identity(1, 1),
    )
    .unwrap_err();
    assert!(
        matches!(e, DesignError::RiccatiNotConverged { residual, max, .. } if residual > max),
        "{e:?}"
    );
    assert!(e.to_string().contains("Riccati: did not converge"), "{e}");
    // An undamped oscillator with no input: Hamiltonian eigenvalues on the imaginary axis.
    let osc = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [-1.0, 0.0]][i][j]);
    let e = quad_engine::control::design::riccati::solve(
        &osc,
        &Mat::zeros(2, 1),
        &Mat::identity(2, 2),
        &Mat::identity(1, 1),
    )
    .unwrap_err();
    assert_eq!(e, DesignError::RiccatiImaginaryAxis);
    assert!(e.to_string().contains("imaginary axis"), "{e}");
}
