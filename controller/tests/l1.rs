//! Unit checks of the L1 controller: the predictor is exact when the plant is its own model,
//! the estimates respect their bounds, and the design is consistent (eqs. 27-41, 52-55).

use controller::ControlLaw;
use controller::design::{Design, DesignError, Discretisation, Eta2m, L1Params, Weights};
use controller::l1::L1;
use quad_wire::{Reference, State, Vehicle};

fn design(params: L1Params) -> Design {
    Design::with_params(&Vehicle::DRAGANFLY_X_PRO, Weights::default(), params).unwrap()
}

#[test]
fn with_no_uncertainty_the_prediction_error_stays_zero() {
    for discretisation in [Discretisation::Zoh, Discretisation::Euler] {
        let d = design(L1Params {
            discretisation,
            ..Default::default()
        });
        let l = &d.l1;
        let mut law = L1::new(&d);
        // The "plant" is the predictor's own linear model with Delta = I, f = 0 (eq. 25):
        // x[k+1] = Phi x[k] + Gamma_m u2[k].
        let mut x = State::zeros();
        let r = Reference::new(1.0, -0.5, 0.3, 0.2);
        for _ in 0..10_000 {
            let u = law.command(&x, &r);
            let u2 = u.add_scalar(-d.u_hover) + d.k1 * x;
            let err = (law.predictor_state() - x).amax();
            assert!(err < 1e-9, "{discretisation:?}: prediction error {err}");
            x = l.phi * x + l.gamma_m * u2;
        }
        let e = law.estimates();
        assert!(
            (e.delta.add_scalar(-1.0)).amax() < 1e-9,
            "delta_hat moved: {}",
            e.delta
        );
        assert!(e.theta1.amax() < 1e-9 && e.sigma1.amax() < 1e-9 && e.theta2.amax() < 1e-9);
        // ... and it tracks the reference like the LQR inner loop with Kg.
        assert!(
            (x[6] - 1.0).abs() < 1e-2 && (x[7] + 0.5).abs() < 1e-2,
            "{discretisation:?} {}",
            x.transpose()
        );
    }
}

#[test]
fn estimates_stay_inside_their_bounds_under_a_violent_mismatch() {
    let d = design(L1Params::default());
    let p = d.l1.params;
    let mut law = L1::new(&d);
    let mut x = State::zeros();
    for k in 0..20_000u32 {
        // A measurement that has nothing to do with the model.
        let t = k as f64 * 1e-3;
        x[0] = 3.0 * (7.0 * t).sin();
        x[8] = -2.0 * (3.0 * t).cos();
        x[11] = 0.5 * (11.0 * t).sin();
        let u = law.command(&x, &Reference::new(5.0, -5.0, 2.0, 1.0));
        assert!(
            u.iter()
                .all(|v| v.is_finite() && *v >= 0.0 && *v <= d.vehicle.u_max())
        );
        let e = law.estimates();
        assert!(
            e.delta
                .iter()
                .all(|&v| v >= p.delta_min - 1e-12 && v <= 1.0 + 1e-12),
            "{}",
            e.delta
        );
        assert!(e.theta1.amax() <= p.theta1_max && e.sigma1.amax() <= p.sigma1_max);
        assert!(e.theta2.amax() <= p.theta2_max && e.sigma2.amax() <= p.sigma2_max);
    }
}

#[test]
fn a_nan_measurement_freezes_the_adaptation() {
    let d = design(L1Params::default());
    let mut law = L1::new(&d);
    let r = Reference::zeros();
    let mut x = State::zeros();
    x[6] = 0.2;
    law.command(&x, &r);
    let before = *law.estimates();
    let mut bad = x;
    bad[3] = f64::NAN;
    let u = law.command(&bad, &r);
    assert!(u.iter().all(|v| v.is_finite()));
    assert_eq!(*law.estimates(), before);
}

#[test]
fn unmatched_split_satisfies_the_conditions_under_eq_52() {
    let d = design(L1Params::default());
    assert!((d.l1.b.transpose() * d.l1.b_um).amax() < 1e-15);
    let mut full = nalgebra::SMatrix::<f64, 12, 12>::zeros();
    full.fixed_columns_mut::<4>(0).copy_from(&d.l1.b);
    full.fixed_columns_mut::<8>(4).copy_from(&d.l1.b_um);
    assert_eq!(full.rank(1e-9), 12);
    assert!(d.l1.lyapunov_residual < 1e-9);
    // The DC-gain realisation of eq. 40 is Kg H_um(0).
    let off = design(L1Params {
        eta2m: Eta2m::Off,
        ..Default::default()
    });
    assert_eq!(off.l1.eta2m_gain.amax(), 0.0);
    assert!(d.l1.eta2m_gain.amax() > 1.0);
}

#[test]
fn bad_parameters_are_refused_by_name() {
    for (params, name) in [
        (
            L1Params {
                k: -1.0,
                ..Default::default()
            },
            "k",
        ),
        (
            L1Params {
                gamma: f64::NAN,
                ..Default::default()
            },
            "gamma",
        ),
        (
            L1Params {
                delta_min: 1.5,
                ..Default::default()
            },
            "delta_min",
        ),
        (
            L1Params {
                k: 1e4,
                ..Default::default()
            },
            "k",
        ),
    ] {
        let e = Design::with_params(&Vehicle::DRAGANFLY_X_PRO, Weights::default(), params)
            .unwrap_err()
            .to_string();
        assert!(e.contains(name), "{e}");
    }
}

#[test]
fn bad_parameters_are_typed_with_their_name_and_value() {
    let refuse = |params| {
        Design::with_params(&Vehicle::DRAGANFLY_X_PRO, Weights::default(), params).unwrap_err()
    };
    let e = refuse(L1Params {
        sigma2_max: 0.0,
        ..Default::default()
    });
    assert_eq!(
        e,
        DesignError::L1Parameter {
            name: "sigma2_max",
            value: 0.0,
            requirement: "a positive number"
        }
    );
    assert!(
        e.to_string()
            .contains("L1 parameter sigma2_max must be a positive number, got 0"),
        "{e}"
    );
    let e = refuse(L1Params {
        delta_min: 0.0,
        ..Default::default()
    });
    assert!(
        matches!(e, DesignError::L1Parameter { name: "delta_min", value, .. } if value == 0.0),
        "{e:?}"
    );
    let e = refuse(L1Params {
        gamma: 2e6,
        ..Default::default()
    });
    assert_eq!(
        e,
        DesignError::L1GainTooHigh {
            name: "gamma",
            value: 2e6,
            max: 1e6
        }
    );
    let e = refuse(L1Params {
        k: 1e4,
        ..Default::default()
    });
    assert!(
        matches!(e, DesignError::L1GainTooHigh { name: "k", value, max } if value == 1e4 && max == 500.0),
        "{e:?}"
    );
    assert!(e.to_string().contains("k = 10000"), "{e}");
    // The limits themselves are accepted.
    for params in [
        L1Params {
            k: 500.0,
            ..Default::default()
        },
        L1Params {
            gamma: 1e6,
            ..Default::default()
        },
    ] {
        assert!(params.validate().is_ok(), "{params:?}");
    }
}
