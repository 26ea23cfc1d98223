//! The projection operator of Appendix A (eqs. 65-66), which keeps every adaptive estimate
//! inside its bound while passing the adaptation gradient unchanged in the interior.

use nalgebra::SVector;

/// Projection onto `{p : |p| <= p_max}` with tolerance `epsilon` (eq. 66):
/// `f(p) = ((epsilon + 1) p^T p - p_max^2) / (epsilon p_max^2)`, which is 0 on the ball of radius
/// `p_max / sqrt(1 + epsilon)` and 1 on the ball of radius `p_max`.
///
/// The constants of `f` are computed once, in [`Projection::new`], so that the 1 kHz law does
/// no division: `f(p) = ((epsilon + 1) p^T p - p_max^2) * (1 / (epsilon p_max^2))`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projection {
    /// Norm bound `p_max`.
    max: f64,
    /// Tolerance `epsilon_p > 0`.
    epsilon: f64,
    /// `epsilon + 1`.
    one_plus_epsilon: f64,
    /// `p_max^2`.
    max_sq: f64,
    /// `1 / (epsilon p_max^2)`.
    inv_epsilon_max_sq: f64,
}

impl Projection {
    /// A projection for bound `max` and tolerance `epsilon`.
    pub const fn new(max: f64, epsilon: f64) -> Self {
        let max_sq = max * max;
        Self {
            max,
            epsilon,
            one_plus_epsilon: epsilon + 1.0,
            max_sq,
            inv_epsilon_max_sq: 1.0 / (epsilon * max_sq),
        }
    }

    /// Norm bound `p_max`.
    pub const fn max(&self) -> f64 {
        self.max
    }

    /// Tolerance `epsilon_p`.
    pub const fn epsilon(&self) -> f64 {
        self.epsilon
    }

    /// The convex function `f` of eq. 66.
    pub fn f<const N: usize>(&self, p: &SVector<f64, N>) -> f64 {
        (self.one_plus_epsilon * p.norm_squared() - self.max_sq) * self.inv_epsilon_max_sq
    }

    /// `proj(p, z)` of eq. 65 for a vector estimate `p` and gradient `z`.
    ///
    /// ```
    /// use quad_engine::control::l1::projection::Projection;
    /// use nalgebra::Vector2;
    /// let proj = Projection::new(1.0, 0.1);
    /// let z = Vector2::new(0.3, -0.2);
    /// // Inside the bound the gradient passes unchanged...
    /// assert_eq!(proj.apply(&Vector2::new(0.1, 0.1), &z), z);
    /// // ...on the boundary its outward part is removed.
    /// let p = Vector2::new(1.0, 0.0);
    /// assert!(proj.apply(&p, &Vector2::new(1.0, 0.5))[0].abs() < 1e-12);
    /// ```
    pub fn apply<const N: usize>(
        &self,
        p: &SVector<f64, N>,
        z: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        let f = self.f(p);
        // grad f = 2 (epsilon + 1) p / (epsilon p_max^2).
        let grad = p * (2.0 * self.one_plus_epsilon * self.inv_epsilon_max_sq);
        let outward = grad.dot(z);
        if f < 0.0 || outward <= 0.0 {
            return *z;
        }
        z - grad * (outward / grad.norm_squared() * f)
    }

    /// `f(p)` of eq. 66 for a scalar estimate.
    #[inline(always)]
    fn f_scalar(&self, p: f64) -> f64 {
        (self.one_plus_epsilon * p * p - self.max_sq) * self.inv_epsilon_max_sq
    }

    /// The factor eq. 65 applies to an outward gradient at `p`: `min(1 - f(p), 1)`, which is
    /// `1 - f(p)` where `f(p) >= 0` and exactly 1 where `f(p) < 0` (there `1 - f(p) > 1`), so
    /// that `z (1 - f)` "if `f >= 0`, else `z`" is the single product `z * factor`.
    #[inline(always)]
    fn outward_factor(&self, p: f64) -> f64 {
        let w = 1.0 - self.f_scalar(p);
        if w < 1.0 { w } else { 1.0 }
    }

    /// The scalar case (each estimate element has its own bound, eqs. 53-55):
    /// `proj(p, z) = z (1 - f(p))` when `f(p) >= 0` and `p z > 0`, else `z`.
    #[inline]
    pub fn apply_scalar(&self, p: f64, z: f64) -> f64 {
        apply_with_factor(p, self.outward_factor(p), z)
    }

    /// One forward-Euler step `p + h proj(p, z)`, finished with a clamp to `[-max, max]` so
    /// that the discrete update can never leave the bound the continuous law respects.
    #[inline]
    pub fn step_scalar(&self, p: f64, z: f64, h: f64) -> f64 {
        self.step_with_factor(p, self.outward_factor(p), z, h)
    }

    #[inline(always)]
    fn step_with_factor(&self, p: f64, factor: f64, z: f64, h: f64) -> f64 {
        let v = p + h * apply_with_factor(p, factor, z);
        // `v.clamp(-max, max)` without its `min <= max` check (max > 0 by construction): the
        // same result, NaN included, as two selects that compile to `maxpd` / `minpd`.
        let v = if -self.max > v { -self.max } else { v };
        if self.max < v { self.max } else { v }
    }

    /// The estimate's side of eq. 65 for each element of a vector of estimates that share
    /// this bound: the factor `min(1 - f(p_i), 1)` (eq. 66), which does not depend on the
    /// adaptation gradient, so that it can be evaluated before the gradient is known.
    #[inline(always)]
    pub fn prepare<const N: usize>(&self, p: &SVector<f64, N>) -> Prepared<N> {
        Prepared {
            p: *p,
            factor: p.map(|p| self.outward_factor(p)),
        }
    }

    /// [`Projection::step_scalar`] for each element of a prepared vector of estimates
    /// (eqs. 31-35 with the per-element bounds of eqs. 53-55): `p_i + h proj(p_i, z_i)`.
    #[inline(always)]
    pub fn step_each<const N: usize>(
        &self,
        p: &Prepared<N>,
        z: &SVector<f64, N>,
        h: f64,
    ) -> SVector<f64, N> {
        let mut next = p.p;
        for i in 0..N {
            next[i] = self.step_with_factor(p.p[i], p.factor[i], z[i], h);
        }
        next
    }
}

/// A vector of estimates with the estimate's side of eq. 65 evaluated ([`Projection::prepare`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prepared<const N: usize> {
    p: SVector<f64, N>,
    factor: SVector<f64, N>,
}

/// Eq. 65 in the scalar case, given `factor = min(1 - f(p), 1)`: `z` when `p z <= 0` (the
/// gradient points inward), else `z * factor`. Branch-free (both sides are computed and one
/// is selected), so that a vector of these compiles to packed SIMD.
#[inline(always)]
fn apply_with_factor(p: f64, factor: f64, z: f64) -> f64 {
    if p * z <= 0.0 { z } else { z * factor }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn gradient_passes_unchanged_inside_the_bound() {
        let proj = Projection::new(2.0, 0.1);
        for &p in &[-1.8, -0.5, 0.0, 0.7, 1.9] {
            for &z in &[-3.0, -0.1, 0.0, 0.2, 5.0] {
                // |p| <= 2 / sqrt(1.1) = 1.907: f < 0.
                assert_eq!(proj.apply_scalar(p, z), z, "p {p} z {z}");
            }
        }
        let v = Vector3::new(0.5, -0.5, 1.0);
        let z = Vector3::new(10.0, 3.0, -2.0);
        assert_eq!(proj.apply(&v, &z), z);
    }

    #[test]
    fn scalar_projection_is_eq_65_as_printed() {
        // Eq. 65 in the scalar case with f of eq. 66 as printed (with its division).
        let printed = |proj: &Projection, p: f64, z: f64| {
            let (m, e) = (proj.max(), proj.epsilon());
            let f = ((e + 1.0) * p * p - m * m) / (e * m * m);
            if f < 0.0 || p * z <= 0.0 {
                z
            } else {
                z * (1.0 - f)
            }
        };
        for proj in [
            Projection::new(2.0, 0.1),
            Projection::new(40.0, 0.1),
            Projection::new(0.45, 0.3),
        ] {
            for i in -400..=400 {
                let p = proj.max() * f64::from(i) / 400.0;
                for z in [-3.0, -1e-3, 0.0, 2e-4, 7.0] {
                    let (got, want) = (proj.apply_scalar(p, z), printed(&proj, p, z));
                    // The reciprocal of `epsilon p_max^2` instead of the division: last bits.
                    assert!(
                        (got - want).abs() <= 1e-14 * z.abs(),
                        "p {p} z {z}: {got} vs {want}"
                    );
                }
            }
        }
    }

    #[test]
    fn prepared_vector_steps_are_the_scalar_steps() {
        let proj = Projection::new(2.0, 0.1);
        let p = SVector::<f64, 8>::from_fn(|i, _| -2.0 + 0.55 * i as f64);
        let z = SVector::<f64, 8>::from_fn(|i, _| if i % 3 == 0 { -5.0 } else { 3.0 + i as f64 });
        let next = proj.step_each(&proj.prepare(&p), &z, 1e-2);
        for i in 0..8 {
            assert_eq!(
                next[i].to_bits(),
                proj.step_scalar(p[i], z[i], 1e-2).to_bits()
            );
        }
    }

    #[test]
    fn inward_gradient_is_never_changed() {
        let proj = Projection::new(1.0, 0.1);
        assert_eq!(proj.apply_scalar(1.0, -4.0), -4.0);
        assert_eq!(proj.apply_scalar(-1.0, 4.0), 4.0);
    }

    #[test]
    fn estimate_never_leaves_its_bound() {
        let proj = Projection::new(40.0, 0.1);
        let mut p = 0.0;
        // Push outward hard with a huge gain, as Gamma = 1000 does.
        for k in 0..100_000 {
            let z = if k % 7 == 0 { -50.0 } else { 1e6 };
            p = proj.step_scalar(p, z, 1e-3);
            assert!(p.abs() <= 40.0, "p = {p} at step {k}");
        }
        // The vector law: f(p) <= 1 means |p| <= p_max; check along a continuous trajectory.
        let proj = Projection::new(1.0, 0.2);
        let mut v = Vector3::new(0.1, 0.0, 0.0);
        for k in 0..200_000 {
            let z = Vector3::new(1.0, (k as f64 * 0.01).sin(), 0.5);
            v += proj.apply(&v, &z) * 1e-4;
            assert!(v.norm() <= 1.0 + 1e-3, "|v| = {} at step {k}", v.norm());
        }
    }
}
