//! Jittered sub-pixel samples for `--spp N`.
//!
//! The pixel is split into a `cols x rows` grid of equal cells with
//! `cols * rows == N` (`rows` is the largest divisor of `N` not above `sqrt(N)`, so
//! square counts give square cells and primes give strips: always an unbiased
//! stratification). Sample `i` sits at a random point of cell `i` and carries its own
//! sub-pixel bundle: the corner rays go through the corners of a cell-sized box
//! centred on the sample, so each sample's footprint is `1/N` of the pixel's.
//! With `N = 1` the sample is the pixel bundle itself, unjittered.
//!
//! Jitter comes from a hash of `(x, y, i, seed)`, not a stateful generator, so a
//! sample does not depend on tile order, thread count or `--crop`.

use glam::Vec2;

/// Sample positions for a fixed sample count.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SampleLayout {
    spp: u32,
    cols: u32,
    rows: u32,
    seed: u64,
}

/// One sample: raster position of its centre ray and the size of its bundle box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubPixel {
    /// Raster position of the centre ray.
    pub center: Vec2,
    /// Width and height of the sample's bundle box, in pixels.
    pub size: Vec2,
}

impl SampleLayout {
    /// The layout for `spp` samples per pixel (at least 1) and a jitter seed.
    pub fn new(spp: u32, seed: u64) -> Self {
        let spp = spp.max(1);
        let mut rows = (spp as f64).sqrt() as u32;
        while rows > 1 && !spp.is_multiple_of(rows) {
            rows -= 1;
        }
        let rows = rows.max(1);
        Self { spp, cols: spp / rows, rows, seed }
    }

    /// Samples per pixel.
    pub fn spp(&self) -> u32 {
        self.spp
    }

    /// Sample `i` of pixel `(x, y)`.
    pub fn sample(&self, x: u32, y: u32, i: u32) -> SubPixel {
        let pixel = Vec2::new(x as f32, y as f32);
        if self.spp == 1 {
            return SubPixel { center: pixel + Vec2::splat(0.5), size: Vec2::ONE };
        }
        let size = Vec2::new(1.0 / self.cols as f32, 1.0 / self.rows as f32);
        let cell = Vec2::new((i % self.cols) as f32, (i / self.cols) as f32);
        let h = hash4(x, y, i, self.seed);
        let jitter = Vec2::new(unit_float(h as u32), unit_float((h >> 32) as u32));
        SubPixel { center: pixel + (cell + jitter) * size, size }
    }
}

/// A float in `[0, 1)` from the top 24 bits of `bits`.
fn unit_float(bits: u32) -> f32 {
    (bits >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// SplitMix64 finaliser (Steele, Lea and Flood 2014) over the packed coordinates.
fn hash4(x: u32, y: u32, i: u32, seed: u64) -> u64 {
    let mut z = seed
        ^ (x as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (y as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F).rotate_left(21)
        ^ (i as u64).wrapping_mul(0x1656_67B1_9E37_79F9).rotate_left(42);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_factorises_the_count() {
        let l = SampleLayout::new(256, 0);
        assert_eq!((l.cols, l.rows), (16, 16));
        let l = SampleLayout::new(7, 0);
        assert_eq!((l.cols, l.rows), (7, 1));
        let l = SampleLayout::new(8, 0);
        assert_eq!((l.cols, l.rows), (4, 2));
    }

    #[test]
    fn samples_stay_in_their_cells() {
        let l = SampleLayout::new(16, 3);
        for i in 0..16 {
            let s = l.sample(5, 9, i);
            let cell = ((s.center - Vec2::new(5.0, 9.0)) / s.size).floor();
            assert_eq!(cell, Vec2::new((i % 4) as f32, (i / 4) as f32));
            assert_eq!(s, l.sample(5, 9, i), "deterministic");
        }
        assert_ne!(l.sample(5, 9, 0), SampleLayout::new(16, 4).sample(5, 9, 0), "seeded");
    }

    #[test]
    fn one_sample_is_the_pixel() {
        let s = SampleLayout::new(1, 9).sample(2, 3, 0);
        assert_eq!(s.center, Vec2::new(2.5, 3.5));
        assert_eq!(s.size, Vec2::ONE);
    }
}
