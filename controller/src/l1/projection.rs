//! The projection operator of Appendix A (eqs. 65-66), which keeps every adaptive estimate
//! inside its bound while passing the adaptation gradient unchanged in the interior.

use nalgebra::SVector;

/// Projection onto `{p : |p| <= p_max}` with tolerance `epsilon` (eq. 66):
/// `f(p) = ((epsilon + 1) p^T p - p_max^2) / (epsilon p_max^2)`, which is 0 on the ball of radius
/// `p_max / sqrt(1 + epsilon)` and 1 on the ball of radius `p_max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projection {
    /// Norm bound `p_max`.
    pub max: f64,
    /// Tolerance `epsilon_p > 0`.
    pub epsilon: f64,
}

impl Projection {
    /// A projection for bound `max` and tolerance `epsilon`.
    pub const fn new(max: f64, epsilon: f64) -> Self {
        Self { max, epsilon }
    }

    /// The convex function `f` of eq. 66.
    pub fn f<const N: usize>(&self, p: &SVector<f64, N>) -> f64 {
        let m2 = self.max * self.max;
        ((self.epsilon + 1.0) * p.norm_squared() - m2) / (self.epsilon * m2)
    }

    /// `proj(p, z)` of eq. 65 for a vector estimate `p` and gradient `z`.
    ///
    /// ```
    /// use controller::l1::projection::Projection;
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
        let m2 = self.max * self.max;
        let grad = p * (2.0 * (self.epsilon + 1.0) / (self.epsilon * m2));
        let outward = grad.dot(z);
        if f < 0.0 || outward <= 0.0 {
            return *z;
        }
        z - grad * (outward / grad.norm_squared() * f)
    }

    /// The scalar case (each estimate element has its own bound, eqs. 53-55):
    /// `proj(p, z) = z (1 - f(p))` when `f(p) >= 0` and `p z > 0`, else `z`.
    pub fn apply_scalar(&self, p: f64, z: f64) -> f64 {
        let m2 = self.max * self.max;
        let f = ((self.epsilon + 1.0) * p * p - m2) / (self.epsilon * m2);
        if f < 0.0 || p * z <= 0.0 {
            z
        } else {
            z * (1.0 - f)
        }
    }

    /// One forward-Euler step `p + h proj(p, z)`, finished with a clamp to `[-max, max]` so
    /// that the discrete update can never leave the bound the continuous law respects.
    pub fn step_scalar(&self, p: f64, z: f64, h: f64) -> f64 {
        (p + h * self.apply_scalar(p, z)).clamp(-self.max, self.max)
    }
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
