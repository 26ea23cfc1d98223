//! Sine and cosine of the three Euler angles at once, for the model's rotation matrices
//! (eqs. 8 and 10), evaluated four times per tick by the RK4 integrator.
//!
//! An attitude angle is almost always within `pi/4` of level. There the sine and cosine are
//! the minimax polynomials of FreeBSD's (and musl's) `k_sin.c` and `k_cos.c` kernels (Sun
//! Microsystems' fdlibm, error under 1 ulp), in plain multiplications and additions: no
//! function call, no range reduction. The three angles are written side by side as four lanes
//! (the last idle). An angle outside `[-pi/4, pi/4]`, or not finite, takes the standard
//! library's `sin_cos` instead.
//!
//! On an x86-64 CPU with AVX the four lanes are one 256-bit register ([`kernels_avx`], chosen
//! at run time): the same IEEE operations in the same order, no FMA, so the same bits as the
//! lanes one by one (tested). The compiler had left the lanes almost all scalar; packed and
//! inlined into the AVX code of [`crate::plant::integrator::step`], a 20 s L1 case ran ~7 % faster.
//!
//! The polynomials use no fused multiply-add, so within `pi/4` they give the same bits on every
//! x86-64 and ARM machine, where a libm's own `sincos` may choose an FMA variant at run time on
//! one worker of a campaign and not on another. Beyond `pi/4` (a vehicle losing control) the
//! libm's result is used, as before.

// The coefficients keep the digits fdlibm prints (each rounds to the same double).
#![allow(clippy::excessive_precision)]

use std::f64::consts::FRAC_PI_4;

// k_sin.c: sin(x) ~ x + S1 x^3 + ... + S6 x^13 on [-pi/4, pi/4].
const S1: f64 = -1.666_666_666_666_663_243_48e-1;
const S2: f64 = 8.333_333_333_322_489_461_24e-3;
const S3: f64 = -1.984_126_982_985_794_931_34e-4;
const S4: f64 = 2.755_731_370_707_006_767_89e-6;
const S5: f64 = -2.505_076_025_340_686_341_95e-8;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;
// k_cos.c: cos(x) ~ 1 - x^2/2 + C1 x^4 + ... + C6 x^14 on [-pi/4, pi/4].
const C1: f64 = 4.166_666_666_666_660_190_37e-2;
const C2: f64 = -1.388_888_888_887_410_957_49e-3;
const C3: f64 = 2.480_158_728_947_672_941_78e-5;
const C4: f64 = -2.755_731_435_139_066_330_35e-7;
const C5: f64 = 2.087_572_321_298_174_827_90e-9;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// `(sin a_i, cos a_i)` for each of the three angles `a`.
#[inline(always)]
pub fn sin_cos3(a: [f64; 3]) -> [(f64, f64); 3] {
    // Four lanes (the last idle): each step of the polynomials is the same operation on all
    // four, one packed operation under AVX.
    let x = [a[0], a[1], a[2], 0.0];
    let (s, c) = kernels(x);
    let mut out = [(0.0, 0.0); 3];
    for i in 0..3 {
        out[i] = if a[i] == 0.0 {
            // The polynomial would turn -0 into +0.
            (a[i], 1.0)
        } else if a[i].abs() <= FRAC_PI_4 {
            (s[i], c[i])
        } else {
            a[i].sin_cos()
        };
    }
    out
}

/// Both kernels on the four lanes: packed into one AVX register where the CPU has AVX, else
/// lane by lane. The same bits either way.
#[inline(always)]
fn kernels(x: [f64; 4]) -> ([f64; 4], [f64; 4]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: `kernels_avx` is compiled for AVX, and this CPU has it (the check above,
        // which also checks that the OS saves the registers).
        return unsafe { kernels_avx(x) };
    }
    (kernel_sin(x), kernel_cos(x))
}

/// [`kernel_sin`] and [`kernel_cos`] with the four lanes in one 256-bit register: each
/// operation and its operands as there, in the same order (multiplication commutes exactly).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
fn kernels_avx(x: [f64; 4]) -> ([f64; 4], [f64; 4]) {
    use std::arch::x86_64::{
        __m256d, _mm256_add_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_set1_pd, _mm256_storeu_pd,
        _mm256_sub_pd,
    };
    let k = |c: f64| _mm256_set1_pd(c);
    let mul = |a: __m256d, b: __m256d| _mm256_mul_pd(a, b);
    let add = |a: __m256d, b: __m256d| _mm256_add_pd(a, b);
    let sub = |a: __m256d, b: __m256d| _mm256_sub_pd(a, b);
    // SAFETY: reads the four elements of `x`.
    let x = unsafe { _mm256_loadu_pd(x.as_ptr()) };
    let z = mul(x, x);
    let w = mul(z, z);
    // kernel_sin.
    let r = add(
        add(k(S2), mul(z, add(k(S3), mul(z, k(S4))))),
        mul(mul(z, w), add(k(S5), mul(z, k(S6)))),
    );
    let v = mul(z, x);
    let sin = add(x, mul(v, add(k(S1), mul(z, r))));
    // kernel_cos.
    let r = add(
        mul(z, add(k(C1), mul(z, add(k(C2), mul(z, k(C3)))))),
        mul(mul(w, w), add(k(C4), mul(z, add(k(C5), mul(z, k(C6)))))),
    );
    let hz = mul(k(0.5), z);
    let one_minus_hz = sub(k(1.0), hz);
    let cos = add(
        one_minus_hz,
        add(sub(sub(k(1.0), one_minus_hz), hz), mul(z, r)),
    );
    let (mut s, mut c) = ([0.0; 4], [0.0; 4]);
    // SAFETY: writes the four elements of `s` and of `c`.
    unsafe {
        _mm256_storeu_pd(s.as_mut_ptr(), sin);
        _mm256_storeu_pd(c.as_mut_ptr(), cos);
    }
    (s, c)
}

/// Lane by lane, `f(x_i)`.
#[inline(always)]
fn lanes(x: [f64; 4], f: impl Fn(f64) -> f64) -> [f64; 4] {
    [f(x[0]), f(x[1]), f(x[2]), f(x[3])]
}

/// `k_sin.c`'s `__kernel_sin(x, 0, 0)`, for `|x| <= pi/4`.
#[inline(always)]
fn kernel_sin(x: [f64; 4]) -> [f64; 4] {
    lanes(x, |x| {
        let z = x * x;
        let w = z * z;
        let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
        let v = z * x;
        x + v * (S1 + z * r)
    })
}

/// `k_cos.c`'s `__kernel_cos(x, 0)`, for `|x| <= pi/4`.
#[inline(always)]
fn kernel_cos(x: [f64; 4]) -> [f64; 4] {
    lanes(x, |x| {
        let z = x * x;
        let w = z * z;
        let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
        let hz = 0.5 * z;
        let one_minus_hz = 1.0 - hz;
        one_minus_hz + (((1.0 - one_minus_hz) - hz) + z * r)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place between two finite doubles of the same sign.
    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    #[test]
    fn within_an_ulp_of_the_standard_library_on_the_kernels_range() {
        let n = 200_001;
        let mut worst = (0, 0);
        for i in 0..n {
            let x = -FRAC_PI_4 + 2.0 * FRAC_PI_4 * i as f64 / (n - 1) as f64;
            let [(s, c), _, _] = sin_cos3([x, 0.0, 0.0]);
            let (ws, wc) = x.sin_cos();
            if x != 0.0 {
                worst.0 = worst.0.max(ulps(s, ws));
            }
            worst.1 = worst.1.max(ulps(c, wc));
        }
        assert!(
            worst.0 <= 1 && worst.1 <= 1,
            "worst ulps (sin, cos): {worst:?}"
        );
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx_kernels_give_the_lanes_bits() {
        if !std::arch::is_x86_feature_detected!("avx") {
            return;
        }
        let n = 100_003;
        let bits = |v: [f64; 4]| v.map(f64::to_bits);
        for i in 0..n {
            let t = -FRAC_PI_4 + 2.0 * FRAC_PI_4 * i as f64 / (n - 1) as f64;
            let x = [t, -0.5 * t, t * t, 1e-3 * t];
            // SAFETY: this CPU has AVX (checked above).
            let (s, c) = unsafe { kernels_avx(x) };
            assert_eq!(bits(s), bits(kernel_sin(x)), "sin at {x:?}");
            assert_eq!(bits(c), bits(kernel_cos(x)), "cos at {x:?}");
        }
    }

    #[test]
    fn small_and_signed_angles_are_exact_where_the_functions_are() {
        assert_eq!(
            sin_cos3([0.0, -0.0, 1e-300]),
            [(0.0, 1.0), (-0.0, 1.0), (1e-300, 1.0)]
        );
        assert!(sin_cos3([-0.0, 0.0, 0.0])[0].0.is_sign_negative());
        let [(s, c), (s2, c2), _] = sin_cos3([0.3, -0.3, 0.0]);
        assert_eq!((s, c), (-s2, c2), "odd sine, even cosine");
    }

    #[test]
    fn each_angle_outside_the_range_takes_the_standard_library() {
        for a in [FRAC_PI_4 * 1.000001, -2.0, 3.0, 1e6, f64::MAX] {
            let [(s, c), (s0, c0), (s2, c2)] = sin_cos3([a, 0.1, a]);
            assert_eq!((s, c), a.sin_cos(), "{a}");
            assert_eq!((s2, c2), a.sin_cos(), "{a}");
            assert_eq!(
                (s0, c0),
                sin_cos3([0.1, 0.1, 0.1])[0],
                "the others keep the kernel"
            );
        }
        for a in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let [(s, c), ..] = sin_cos3([a, 0.0, 0.0]);
            assert!(s.is_nan() && c.is_nan(), "{a}");
        }
    }
}
