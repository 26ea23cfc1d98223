//! A counter-based normal generator: the draw for `(seed, tick, channel)` is a pure function of
//! those three numbers, so the in-process runner, the plant process in lockstep and a campaign
//! worker give the same bits whatever order they run in, with no generator state to carry.
//!
//! The channels come in [`Batch`]es of six, each drawn only on the ticks that need it (the IMU's
//! samples, the GNSS fixes, the slow clock of the bias walk and the turbulence): [`batch`].
//!
//! Bits: the SplitMix64 finaliser (Steele, Lea and Flood, "Fast splittable pseudorandom number
//! generators", OOPSLA 2014) hashes the counter (seed, tick, pair of channels) once per two
//! draws, and (a key of seed and tick, channel, attempt) for each further attempt.
//! Normal: Doornik's ziggurat (J. A. Doornik, "An Improved Ziggurat Method to Generate Normal
//! Random Samples", 2005; Marsaglia and Tsang's method with the layer and the abscissa from
//! independent bits): 256 layers, of which the rectangle under the curve answers about 99.3 % of
//! the draws with one comparison and one product; the wedges and the tail beyond 3.65 draw again
//! (with the next `attempt`), so the draws are exactly normal, up to the resolution of the
//! uniforms (24 bits in a first attempt, 53 after).

/// The draws of one [`Batch`].
pub const BATCH: usize = 6;

/// The channels `6 b .. 6 b + 6` of batch `b`, each batch drawn on its own ticks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Batch {
    /// The IMU's sample: the white noise of the Euler angles (phi, theta, psi) and of the body
    /// rates (P, Q, R).
    Imu = 0,
    /// A GNSS fix: the white noise of the position (X, Y, Z) and of the body velocity (U, V, W).
    Gnss = 1,
    /// A step of the slow clock: the gyro bias walk of P, Q, R and the turbulence along, across
    /// and below the mean wind.
    Slow = 2,
}

/// The channels there are: every batch's.
pub const CHANNELS: u64 = 3 * BATCH as u64;

/// The SplitMix64 finaliser: a bijection of `u64` whose output bits each depend on every input bit.
#[inline(always)]
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The seed spread by an odd multiplier (a bijection), so that nearby seeds differ in every
/// bit before they meet the tick.
#[inline(always)]
fn spread(seed: u64) -> u64 {
    seed.wrapping_mul(0xd6e8_feb8_6659_fd93)
}

/// The bits of the first attempt of channels `2 pair` and `2 pair + 1` at `(seed, tick)`: the
/// SplitMix64 finaliser of the counter `(tick, pair)`, one hash per two draws.
#[inline(always)]
fn first_bits(seed: u64, tick: u64, pair: u64) -> u64 {
    let counter = tick.wrapping_mul(CHANNELS / 2).wrapping_add(pair);
    mix(spread(seed) ^ counter.wrapping_mul(0x9e37_79b9_7f4a_7c15))
}

/// The key of a tick's further attempts (off the first attempt's counter: another multiplier),
/// from which [`layer_bits`] hashes each.
#[inline(always)]
fn tick_key(seed: u64, tick: u64) -> u64 {
    mix(spread(seed) ^ tick.wrapping_mul(0xbf58_476d_1ce4_e5b9))
}

/// 53 bits of `h` as a uniform in (0, 1) (a half step from either end).
#[inline(always)]
fn unit(h: u64) -> f64 {
    ((h >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

/// Doornik's ziggurat for the standard normal: `x[i]` the right edge of layer i (`x[0]` the
/// base layer's virtual width `V / f(R)`, `x[1] = R`, `x[256] = 0`), `ratio[i] = x[i + 1] /
/// x[i]`, the part of layer i that lies wholly under the curve, and `f[i]` the curve at `x[i]`
/// (`f(x) = e^(-x^2 / 2)`), the layer's bottom.
struct Ziggurat {
    x: [f64; LAYERS + 1],
    ratio: [f64; LAYERS],
    f: [f64; LAYERS + 1],
}

const LAYERS: usize = 256;
/// The start of the tail, and the area of each layer (Marsaglia and Tsang's constants for 256
/// layers, "The Ziggurat Method for Generating Random Variables", J. Stat. Softw. 5(8), 2000).
const R: f64 = 3.654_152_885_361_009;
#[cfg(test)]
const V: f64 = 4.928_673_233_99e-3;

#[cfg(test)]
impl Ziggurat {
    /// The tables from `R` and `V`: each layer's edge from the one below it, so that every
    /// layer has the area `V`.
    fn new() -> Self {
        let mut x = [0.0; LAYERS + 1];
        let mut f = (-0.5 * R * R).exp();
        x[0] = V / f;
        x[1] = R;
        for i in 2..LAYERS {
            x[i] = (-2.0 * (V / x[i - 1] + f).ln()).sqrt();
            f = (-0.5 * x[i] * x[i]).exp();
        }
        Self {
            x,
            ratio: std::array::from_fn(|i| x[i + 1] / x[i]),
            f: x.map(|x| (-0.5 * x * x).exp()),
        }
    }
}

/// The tables, as `Ziggurat::new` (in the tests) computes them from `R` and `V`, written out as
/// constants (`ziggurat_table.rs`, checked against it by a test): no tick waits on their
/// making, and no draw checks that they are made.
static ZIGGURAT: Ziggurat = Ziggurat {
    x: floats(table::X),
    ratio: floats(table::RATIO),
    f: floats(table::F),
};

/// The `f64`s of `bits`.
const fn floats<const N: usize>(bits: [u64; N]) -> [f64; N] {
    let mut out = [0.0; N];
    let mut i = 0;
    while i < N {
        out[i] = f64::from_bits(bits[i]);
        i += 1;
    }
    out
}

#[path = "ziggurat_table.rs"]
mod table;

/// The standard normal draw of `channel` (below 256) of `(seed, tick)`. The first attempt takes
/// 32 bits of its pair's [`first_bits`] (8 for the layer, 24 for the abscissa), so one hash
/// serves two channels; its rectangle's test is inline, the rest (about one draw in 150) in
/// [`ziggurat_edge`], whose further attempts take a hash each.
#[inline(always)]
fn ziggurat(z: &Ziggurat, pair_bits: u64, seed: u64, tick: u64, channel: u64) -> f64 {
    let bits = (pair_bits >> (32 * (channel & 1))) as u32;
    let i = (bits & 255) as usize;
    // u = (b + 1/2) 2^-23 - 1, b the 24 bits above the layer's: b 2^-23 is exact and the
    // constant 2^-24 - 1 is too, so the one rounding is that of the sum, as in the form.
    let u = f64::from(bits >> 8) * (1.0 / (1u64 << 23) as f64) + (0.5 / (1u64 << 23) as f64 - 1.0);
    if u.abs() < z.ratio[i] {
        u * z.x[i]
    } else {
        ziggurat_edge(z, seed, tick, channel, i, u)
    }
}

/// The hash of a channel's further bits: its edge test of attempt a is `(channel, 2 a + 1)`, its
/// attempt a >= 1 `(channel, 2 a)`.
#[inline(always)]
fn layer_bits(key: u64, slot: u64, attempt: u64) -> u64 {
    mix(key ^ (slot | attempt << 8).wrapping_mul(0xd1b5_4a32_d192_ed03))
}

/// A draw whose first attempt fell outside its layer's rectangle: the wedge's test, the tail,
/// and further attempts (the tick's key is hashed here, off the rectangle's path).
#[cold]
#[inline(never)]
fn ziggurat_edge(
    z: &Ziggurat,
    seed: u64,
    tick: u64,
    channel: u64,
    mut i: usize,
    mut u: f64,
) -> f64 {
    let key = tick_key(seed, tick);
    let mut attempt = 0u64;
    loop {
        if u.abs() < z.ratio[i] {
            return u * z.x[i];
        }
        let more = layer_bits(key, channel, 2 * attempt + 1);
        if i == 0 {
            return tail(more, u < 0.0);
        }
        // A wedge: keep x with the probability that the curve lies above a uniform height
        // between the layer's bottom `f[i]` and top `f[i + 1]`.
        let x = u * z.x[i];
        if z.f[i] + unit(more) * (z.f[i + 1] - z.f[i]) < (-0.5 * x * x).exp() {
            return x;
        }
        attempt += 1;
        let h = layer_bits(key, channel, 2 * attempt);
        i = (h & 255) as usize;
        // u in (-1, 1) from the 53 bits above the layer's 8 (and 3 unused).
        u = 2.0 * unit(h) - 1.0;
    }
}

/// A draw from the normal's tail beyond `R` (Marsaglia's method), its sign from `negative`.
fn tail(mut h: u64, negative: bool) -> f64 {
    loop {
        let a = mix(h);
        h = mix(a);
        let x = unit(a).ln() / R;
        let y = unit(h).ln();
        if -2.0 * y >= x * x {
            return if negative { x - R } else { R - x };
        }
    }
}

/// The standard normal draw for `(seed, tick, channel)`, `channel <` [`CHANNELS`].
#[inline]
pub fn normal(seed: u64, tick: u64, channel: u64) -> f64 {
    let bits = first_bits(seed, tick, channel / 2);
    ziggurat(&ZIGGURAT, bits, seed, tick, channel)
}

/// The standard normal draws of batch `which` of `(seed, tick)`: `batch(s, k, b)[j]` is
/// [`normal`]`(s, k, 6 b + j)`. Inlined into each sensor's sample, so that the hashes'
/// latency overlaps the tick's other work.
#[inline(always)]
pub fn batch(seed: u64, tick: u64, which: Batch) -> [f64; BATCH] {
    let z = &ZIGGURAT;
    let first = (which as usize * BATCH) as u64;
    let mut out = [0.0; BATCH];
    for pair in 0..BATCH / 2 {
        let c = first + 2 * pair as u64;
        let bits = first_bits(seed, tick, c / 2);
        out[2 * pair] = ziggurat(z, bits, seed, tick, c);
        out[2 * pair + 1] = ziggurat(z, bits, seed, tick, c + 1);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The standard normal CDF at a few points, from the standard normal table.
    const PHI: [(f64, f64); 8] = [
        (-3.0, 0.001_349_898),
        (-2.0, 0.022_750_132),
        (-1.0, 0.158_655_254),
        (-0.25, 0.401_293_674),
        (0.0, 0.5),
        (0.5, 0.691_462_461),
        (1.5, 0.933_192_799),
        (3.5, 0.999_767_371),
    ];

    /// `ziggurat_table.rs`: the tables [`Ziggurat::new`] computes, as exact bits, four a line.
    fn table_text() -> String {
        let z = Ziggurat::new();
        let array = |name: &str, what: &str, v: &[f64]| {
            let mut t = format!(
                "/// {what}\n#[rustfmt::skip]\npub(super) const {name}: [u64; {}] = [\n",
                v.len()
            );
            for row in v.chunks(4) {
                let row: Vec<_> = row
                    .iter()
                    .map(|x| format!("0x{:016x},", x.to_bits()))
                    .collect();
                t += &format!("    {}\n", row.join(" "));
            }
            t + "];\n"
        };
        [
            "//! The ziggurat's tables (`super::Ziggurat`) as the bits of each `f64`, as `Ziggurat::new`\n\
             //! computes them. Generated: `UPDATE_DOCS=1 cargo test -p quad-engine --lib ziggurat_table`.\n"
                .to_string(),
            array("X", "The layers' right edges.", &z.x),
            array("RATIO", "The part of each layer wholly under the curve.", &z.ratio),
            array("F", "The curve at each edge.", &z.f),
        ]
        .join("\n")
    }

    #[test]
    fn the_ziggurat_table_is_the_one_computed() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/src/plant/effects/ziggurat_table.rs"
        );
        let want = table_text();
        if std::env::var_os("UPDATE_DOCS").is_some() {
            std::fs::write(path, &want).unwrap();
        }
        let have = std::fs::read_to_string(path).unwrap_or_default();
        assert!(
            have == want,
            "{path} differs from the tables Ziggurat::new computes: rerun with UPDATE_DOCS=1"
        );
        assert_eq!(
            ZIGGURAT.x.map(f64::to_bits),
            Ziggurat::new().x.map(f64::to_bits)
        );
    }

    #[test]
    fn the_ziggurat_s_layers_have_equal_areas_and_close_at_the_top() {
        let z = Ziggurat::new();
        let f = |x: f64| (-0.5 * x * x).exp();
        for i in 1..LAYERS - 1 {
            let area = z.x[i] * (f(z.x[i + 1]) - f(z.x[i]));
            assert!((area - V).abs() < 1e-12, "layer {i}: {area}");
        }
        // The top layer reaches the curve's peak: its area, with x[256] = 0, is V too.
        let top = z.x[LAYERS - 1] * (1.0 - f(z.x[LAYERS - 1]));
        assert!((top - V).abs() < 1e-9, "top layer {top}");
    }

    #[test]
    fn draws_follow_the_normal_distribution() {
        let n = 1_000_000u64;
        let mut below = [0u64; PHI.len()];
        let (mut sum, mut sq, mut cross) = (0.0, 0.0, 0.0);
        for k in 0..n / 2 {
            let (imu, slow) = (batch(7, k, Batch::Imu), batch(7, k, Batch::Slow));
            for a in [imu[3], slow[4]] {
                for (j, (z, _)) in PHI.iter().enumerate() {
                    below[j] += u64::from(a < *z);
                }
                sum += a;
                sq += a * a;
            }
            cross += imu[3] * imu[4];
        }
        let nf = n as f64;
        for (j, (z, p)) in PHI.iter().enumerate() {
            // Four standard errors of a proportion from 10^6 draws.
            let tol = 4.0 * (p * (1.0 - p) / nf).sqrt();
            let got = below[j] as f64 / nf;
            assert!((got - p).abs() < tol, "P(Z < {z}) = {got}, table {p}");
        }
        let (mean, var) = (sum / nf, sq / nf - (sum / nf).powi(2));
        assert!(
            mean.abs() < 0.005 && (var - 1.0).abs() < 0.006,
            "mean {mean}, var {var}"
        );
        assert!(
            (cross / (nf / 2.0)).abs() < 0.006,
            "channels 3 and 4 correlate"
        );
    }

    #[test]
    fn a_draw_is_a_pure_function_of_seed_tick_and_channel() {
        assert_ne!(
            normal(1, 5, 0),
            normal(2, 5, 0),
            "the seed changes the draw"
        );
        assert_ne!(
            normal(1, 5, 0),
            normal(1, 6, 0),
            "the tick changes the draw"
        );
        for k in 0..2000 {
            for which in [Batch::Imu, Batch::Gnss, Batch::Slow] {
                for (j, z) in batch(9, k, which).iter().enumerate() {
                    let c = (which as usize * BATCH + j) as u64;
                    assert_eq!(
                        z.to_bits(),
                        normal(9, k, c).to_bits(),
                        "tick {k} channel {c}"
                    );
                }
            }
        }
    }
}
