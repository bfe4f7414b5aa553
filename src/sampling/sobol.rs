//! Owen-scrambled Sobol' points per pixel (Burley 2020, "Practical Hash-based Owen
//! Scrambling", JCGT 9(4)).
//!
//! Dimensions come in pairs. Pair `d` of sample `i` is the first two dimensions of the
//! Sobol' sequence (van der Corput, and the sequence of the primitive polynomial
//! `x + 1`) at a shuffled index, each coordinate Owen-scrambled:
//! `index = nested_uniform_scramble(i, seed_d)`, `x_k = nested_uniform_scramble(sobol_k(index), seed_dk)`.
//! The index shuffle decorrelates pairs ("padding", Burley section 4); the nested
//! uniform scramble is Laine and Karras's hash permutation in Burley's improved form,
//! applied to the bit-reversed value so it acts from the most significant bit down
//! (an Owen scramble). Each pair stays a (0, 2)-sequence in base 2: any `2^k` prefix
//! of it is stratified in every elementary interval.
//!
//! Seeds are hashes of `(seed, pixel x, pixel y, pair)`, nothing else: a pixel's
//! samples are the same whatever tile, thread or crop renders it.

use glam::Vec2;

/// Sobol' dimension 0: the van der Corput sequence (bit reversal).
fn sobol0(i: u32) -> u32 {
    i.reverse_bits()
}

/// Sobol' dimension 1 (primitive polynomial `x + 1`, all direction numbers 1):
/// generator matrix rows `v_0 = 2^31`, `v_k = v_{k-1} ^ (v_{k-1} >> 1)`.
fn sobol1(mut i: u32) -> u32 {
    let mut v = 1u32 << 31;
    let mut x = 0u32;
    while i != 0 {
        if i & 1 != 0 {
            x ^= v;
        }
        i >>= 1;
        v ^= v >> 1;
    }
    x
}

/// Laine-Karras style hash permutation, Burley's constants (his listing 2 / 3).
fn laine_karras(mut x: u32, seed: u32) -> u32 {
    x = x.wrapping_add(seed);
    x ^= x.wrapping_mul(0x6c50_b47c);
    x ^= x.wrapping_mul(0xb82f_1e52);
    x ^= x.wrapping_mul(0xc7af_e638);
    x ^= x.wrapping_mul(0x8d22_f6e6);
    x
}

/// Owen scramble of `x`: each bit is flipped depending on the bits above it.
pub fn nested_uniform_scramble(x: u32, seed: u32) -> u32 {
    laine_karras(x.reverse_bits(), seed).reverse_bits()
}

/// A 64-bit mix (SplitMix64's finaliser) folded into 32 bits.
fn hash(a: u64, b: u64) -> u32 {
    let mut z = a ^ b.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    (z ^ (z >> 32)) as u32
}

/// `[0, 1)` from the top 24 bits.
fn to_unit(x: u32) -> f32 {
    (x >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// The sample stream of one pixel: call [`PixelSampler::start`] for each sample index,
/// then draw pairs with [`PixelSampler::next_2d`] in a fixed order.
#[derive(Clone, Copy, Debug)]
pub struct PixelSampler {
    pixel_seed: u64,
    index: u32,
    pair: u32,
}

impl PixelSampler {
    /// The sampler of pixel `(x, y)` for `seed`.
    pub fn new(seed: u64, x: u32, y: u32) -> Self {
        let p = u64::from(hash(seed, (u64::from(x) << 32) | u64::from(y)));
        Self { pixel_seed: p ^ (seed << 32), index: 0, pair: 0 }
    }

    /// Begins sample `index` (dimension pairs restart at 0).
    pub fn start(&mut self, index: u32) {
        self.index = index;
        self.pair = 0;
    }

    /// The next pair of dimensions of the current sample, in `[0, 1)^2`.
    pub fn next_2d(&mut self) -> Vec2 {
        let d = u64::from(self.pair);
        self.pair += 1;
        let s = hash(self.pixel_seed, d);
        let i = nested_uniform_scramble(self.index, s);
        let x = nested_uniform_scramble(sobol0(i), hash(u64::from(s), 1));
        let y = nested_uniform_scramble(sobol1(i), hash(u64::from(s), 2));
        Vec2::new(to_unit(x), to_unit(y))
    }

    /// One dimension (the first of a fresh pair).
    pub fn next_1d(&mut self) -> f32 {
        self.next_2d().x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_points_of_the_unscrambled_sequence() {
        let p: Vec<(u32, u32)> = (0..4).map(|i| (sobol0(i) >> 30, sobol1(i) >> 30)).collect();
        // (0,0), (.5,.5), (.25,.75), (.75,.25) in units of 1/4.
        assert_eq!(p, vec![(0, 0), (2, 2), (1, 3), (3, 1)]);
    }

    #[test]
    fn scrambled_pairs_stay_stratified() {
        // 256 points: every 16x16 grid cell, and every 2^a x 2^b elementary interval
        // with a + b = 8, holds exactly one point.
        let mut s = PixelSampler::new(7, 3, 5);
        for pair in 0..3 {
            let pts: Vec<Vec2> = (0..256)
                .map(|i| {
                    s.start(i);
                    for _ in 0..pair {
                        s.next_2d();
                    }
                    s.next_2d()
                })
                .collect();
            for a in 0..=8 {
                let (nx, ny) = (1u32 << a, 1u32 << (8 - a));
                let mut seen = vec![false; 256];
                for p in &pts {
                    let c = ((p.x * nx as f32) as u32) * ny + (p.y * ny as f32) as u32;
                    assert!(!seen[c as usize], "pair {pair}: interval {a} hit twice");
                    seen[c as usize] = true;
                }
            }
        }
    }

    #[test]
    fn deterministic_per_pixel_and_different_between_pixels() {
        let draw = |seed, x, y| {
            let mut s = PixelSampler::new(seed, x, y);
            s.start(5);
            (s.next_2d(), s.next_2d())
        };
        assert_eq!(draw(1, 10, 20), draw(1, 10, 20));
        assert_ne!(draw(1, 10, 20), draw(1, 11, 20));
        assert_ne!(draw(1, 10, 20), draw(2, 10, 20));
        let (a, b) = draw(1, 10, 20);
        assert_ne!(a, b);
    }

    #[test]
    fn scramble_is_a_permutation_of_low_bits() {
        let mut seen = [false; 256];
        for x in 0..256u32 {
            let y = nested_uniform_scramble(x << 24, 12345) >> 24;
            assert!(!seen[y as usize]);
            seen[y as usize] = true;
        }
    }
}
