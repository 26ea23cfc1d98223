//! The random numbers of a case: a SplitMix64 stream (Steele, Lea and Flood 2014) keyed by a
//! hash of the campaign's seed and the case's draw number. No global state: any worker, on any
//! machine, in any order, draws the same numbers for the same (seed, draw).

/// SplitMix64's increment, `2^64 / phi`.
const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's output function (a bijective 64-bit mixer).
pub fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The key of draw `draw` of a campaign run with `seed`: `mix(mix(seed) ^ draw)`.
pub fn key(seed: u64, draw: u64) -> u64 {
    mix(mix(seed) ^ draw)
}

/// A SplitMix64 stream.
#[derive(Clone, Debug)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// The stream that starts from `state`.
    pub fn new(state: u64) -> Self {
        Self { state }
    }

    /// The stream of draw `draw` under `seed` ([`key`]).
    pub fn for_draw(seed: u64, draw: u64) -> Self {
        Self::new(key(seed, draw))
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GOLDEN);
        mix(self.state)
    }

    /// A number uniform in `[0, 1)`: the top 53 bits of [`Self::next_u64`] times `2^-53`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A number uniform in `0..n` (`n > 0`): the high word of `next_u64() * n` (Lemire's
    /// multiply-shift, bias below `n / 2^64`).
    pub fn below(&mut self, n: u64) -> u64 {
        ((u128::from(self.next_u64()) * u128::from(n)) >> 64) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stream_is_splitmix64() {
        // The reference outputs of SplitMix64 seeded with 1234567 (Vigna's splitmix64.c).
        let mut r = SplitMix64::new(1234567);
        let want = [
            6457827717110365317u64,
            3203168211198807973,
            9817491932198370423,
            4593380528125082431,
            16408922859458223821,
        ];
        for w in want {
            assert_eq!(r.next_u64(), w);
        }
    }

    #[test]
    fn draws_are_in_range_and_spread() {
        let mut r = SplitMix64::for_draw(7, 3);
        let (mut lo, mut hi, mut sum) = (1.0f64, 0.0f64, 0.0);
        let mut counts = [0u32; 3];
        for _ in 0..30_000 {
            let u = r.unit();
            assert!((0.0..1.0).contains(&u));
            (lo, hi, sum) = (lo.min(u), hi.max(u), sum + u);
            counts[r.below(3) as usize] += 1;
        }
        assert!(lo < 1e-3 && hi > 1.0 - 1e-3, "{lo} {hi}");
        assert!((sum / 30_000.0 - 0.5).abs() < 0.01);
        assert!(
            counts.iter().all(|&c| (9_500..10_500).contains(&c)),
            "{counts:?}"
        );
    }

    #[test]
    fn keys_differ_by_seed_and_draw() {
        assert_ne!(key(1, 2), key(2, 1));
        assert_ne!(key(0, 0), key(0, 1));
        assert_eq!(key(42, 9), key(42, 9));
    }
}
