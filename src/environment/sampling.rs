//! Importance sampling of an environment map from a summed-area table.
//!
//! The density is `p(i, j) = L(i, j) sin(theta_j)` per texel (`L` the Rec. 709
//! luminance, `theta_j` the polar angle of the row's centre): proportional to the power
//! arriving from the texel, since a texel's solid angle is `2 pi^2 sin(theta) / (W H)`.
//! Its summed-area table (the project's exact `f64` table, [`SummedAreaTable`]) *is*
//! the 2-D CDF: the marginal over rows is `C(j) = S(W, j)`, the conditional within
//! row `j` is `R_j(i) = S(i, j+1) - S(i, j)`, and both are inverted by binary search
//! over O(1) box queries. No separate 1-D tables are built (pbrt's
//! `PiecewiseConstant2D` builds the same two CDFs explicitly).
//!
//! Inside the chosen texel `(u, v)` is uniform, so the density in `(u, v)` is
//! `p(i, j) W H / S(W, H)` and per steradian it is that over `2 pi^2 sin(theta)`
//! (with `theta` of the sample, not of the row centre): [`EnvDistribution::pdf_uv`]
//! is exactly the density that [`EnvDistribution::sample`] draws from.

use crate::texture::sat::SummedAreaTable;
use crate::texture::{TexelImage, Texels, WrapMode};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// Rec. 709 / sRGB luminance weights.
pub const LUMINANCE: Vec3 = Vec3::new(0.2126, 0.7152, 0.0722);

/// A sample of the map: texel-space position in `[0, 1]^2` and its density in `(u, v)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvSample {
    /// Map coordinates of the sample.
    pub uv: Vec2,
    /// Density per unit `(u, v)` area.
    pub pdf_uv: f32,
    /// The texel `(i, j)` the sample lies in (its radiance goes with `pdf_uv`).
    pub texel: (u32, u32),
}

/// The sampling distribution of one map (see the module docs).
#[derive(Clone, Debug)]
pub struct EnvDistribution {
    sat: SummedAreaTable,
    width: u32,
    height: u32,
    total: f64,
}

/// Largest in-texel fraction of a sample (see [`EnvDistribution::sample`]).
const MAX_FRACTION: f64 = 1.0 - 1.0 / 256.0;

/// Clamps both axes: every query stays inside `[0, W] x [0, H]` anyway.
const CLAMP: WrapMode = WrapMode::ClampToEdge;

impl EnvDistribution {
    /// The distribution of a `width x height` map of `rgb` texels (rows top to bottom);
    /// `None` when the map carries no light at all.
    pub fn new(width: u32, height: u32, rgb: &[Vec3]) -> Option<Self> {
        let (w, h) = (width.max(1), height.max(1));
        let mut density = Vec::with_capacity(w as usize * h as usize);
        for j in 0..h {
            let sin_theta = (PI * (j as f32 + 0.5) / h as f32).sin();
            for i in 0..w {
                let c = rgb.get((j * w + i) as usize).copied().unwrap_or(Vec3::ZERO);
                let l = c.max(Vec3::ZERO).dot(LUMINANCE) * sin_theta;
                density.push(if l.is_finite() { l } else { 0.0 });
            }
        }
        let image =
            TexelImage { width: w, height: h, channels: 1, texels: Texels::F32(density.into()) };
        let sat = SummedAreaTable::new(&image);
        let mut d = Self { sat, width: w, height: h, total: 0.0 };
        d.total = d.rows_before(h);
        (d.total > 0.0 && d.total.is_finite()).then_some(d)
    }

    /// `sum` of the density over `[x0, x1) x [y0, y1)` (integer texel bounds, non-empty).
    fn box_sum(&self, x0: u32, y0: u32, x1: u32, y1: u32) -> f64 {
        let (x0, y0, x1, y1) = (f64::from(x0), f64::from(y0), f64::from(x1), f64::from(y1));
        self.sat.box_average(x0, y0, x1, y1, CLAMP, CLAMP)[0] * (x1 - x0) * (y1 - y0)
    }

    /// The marginal CDF (unnormalised): density of all rows above row `j`, `S(W, j)`.
    fn rows_before(&self, j: u32) -> f64 {
        if j == 0 {
            0.0
        } else {
            self.box_sum(0, 0, self.width, j)
        }
    }

    /// The conditional CDF of row `j` (unnormalised): `S(i, j+1) - S(i, j)`.
    fn row_prefix(&self, j: u32, i: u32) -> f64 {
        if i == 0 {
            0.0
        } else {
            self.box_sum(0, j, i, j + 1)
        }
    }

    /// Smallest `k` in `1..=n` with `cdf(k) > x` (`cdf(n) > x` must hold), and `cdf`
    /// at `k - 1` and `k`.
    fn invert(n: u32, x: f64, cdf: impl Fn(u32) -> f64) -> (u32, f64, f64) {
        let (mut lo, mut hi) = (1u32, n);
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if cdf(mid) > x {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
        (lo, cdf(lo - 1), cdf(lo))
    }

    /// Draws a map position from two uniform numbers in `[0, 1)`: `r.x` picks the row
    /// from the marginal, `r.y` the column from the row's conditional, and the
    /// remainders place the point inside the texel.
    pub fn sample(&self, r: Vec2) -> UvSample {
        let x = (f64::from(r.x.clamp(0.0, 1.0)) * self.total).min(self.total * (1.0 - 1e-12));
        let (k, c0, c1) = Self::invert(self.height, x, |j| self.rows_before(j));
        let j = k - 1;
        // Fractions stay clear of the texel's far edge: in f32, (j + 0.99999) / H can
        // round onto the next texel, whose radiance (the sun's, say) would then be
        // paired with this texel's density.
        let fv = ((x - c0) / (c1 - c0)).clamp(0.0, MAX_FRACTION);
        let row = c1 - c0;
        // The row's own total from the table (equal to `row` up to rounding; the
        // conditional search must use the CDF it inverts).
        let rw = self.row_prefix(j, self.width);
        let y = (f64::from(r.y.clamp(0.0, 1.0)) * rw).min(rw * (1.0 - 1e-12));
        let (k, r0, r1) = Self::invert(self.width, y, |i| self.row_prefix(j, i));
        let i = k - 1;
        let fu = ((y - r0) / (r1 - r0)).clamp(0.0, MAX_FRACTION);
        let uv = Vec2::new(
            ((f64::from(i) + fu) / f64::from(self.width)) as f32,
            ((f64::from(j) + fv) / f64::from(self.height)) as f32,
        );
        // The texel's probability mass, from the same table differences the search used.
        let mass = row / self.total * (r1 - r0) / rw;
        let pdf_uv = (mass * f64::from(self.width) * f64::from(self.height)) as f32;
        UvSample { uv, pdf_uv, texel: (i, j) }
    }

    /// The density per unit `(u, v)` area at map position `uv`.
    pub fn pdf_uv(&self, uv: Vec2) -> f32 {
        let i = ((uv.x * self.width as f32) as u32).min(self.width - 1);
        let j = ((uv.y * self.height as f32) as u32).min(self.height - 1);
        let texel = self.box_sum(i, j, i + 1, j + 1);
        (texel / self.total * f64::from(self.width) * f64::from(self.height)) as f32
    }

    /// The table behind the distribution (for its bytes per texel).
    pub fn table(&self) -> &SummedAreaTable {
        &self.sat
    }
}

/// Converts a density per unit `(u, v)` into one per steradian at polar angle `theta`
/// with `sin(theta) = sin_theta`: divides by the Jacobian `2 pi^2 sin(theta)`.
/// Zero at the poles (where the map has no area per steradian).
pub fn uv_pdf_to_solid_angle(pdf_uv: f32, sin_theta: f32) -> f32 {
    if sin_theta <= 1e-7 {
        0.0
    } else {
        pdf_uv / (2.0 * PI * PI * sin_theta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small map with a bright spot, a dark band and a black row.
    fn map() -> (u32, u32, Vec<Vec3>) {
        let (w, h) = (16u32, 8u32);
        let mut px = Vec::new();
        for j in 0..h {
            for i in 0..w {
                let v = if j == 6 {
                    0.0
                } else if (i, j) == (11, 2) {
                    50.0
                } else {
                    0.2 + 0.1 * ((i * 7 + j * 3) % 5) as f32
                };
                px.push(Vec3::new(v, 0.5 * v, 2.0 * v));
            }
        }
        (w, h, px)
    }

    #[test]
    fn pdf_integrates_to_one_over_the_sphere() {
        let (w, h, px) = map();
        let d = EnvDistribution::new(w, h, &px).unwrap();
        // Midpoint rule in (u, v) of pdf_omega * 2 pi^2 sin(theta): exact per texel
        // up to the sin variation, so use a fine grid.
        let n = 256;
        let mut sum = 0.0f64;
        for a in 0..2 * n {
            for b in 0..n {
                let uv = Vec2::new((a as f32 + 0.5) / (2 * n) as f32, (b as f32 + 0.5) / n as f32);
                let st = (PI * uv.y).sin();
                let p = uv_pdf_to_solid_angle(d.pdf_uv(uv), st);
                sum += f64::from(p * 2.0 * PI * PI * st) / (2 * n * n) as f64;
            }
        }
        assert!((sum - 1.0).abs() < 1e-4, "{sum}");
    }

    #[test]
    fn histogram_matches_density_and_pdf_of_sample_is_consistent() {
        let (w, h, px) = map();
        let d = EnvDistribution::new(w, h, &px).unwrap();
        let n = 200_000u32;
        let mut counts = vec![0u32; (w * h) as usize];
        for k in 0..n {
            // A 2-D low-discrepancy grid (Hammersley) covers [0,1)^2 evenly.
            let r =
                Vec2::new((k as f32 + 0.5) / n as f32, (k.reverse_bits() as f32) / 2f32.powi(32));
            let s = d.sample(r);
            assert!(s.uv.x >= 0.0 && s.uv.x < 1.0 && s.uv.y >= 0.0 && s.uv.y < 1.0);
            assert!((s.pdf_uv - d.pdf_uv(s.uv)).abs() <= 1e-4 * s.pdf_uv, "{s:?}");
            let i = (s.uv.x * w as f32) as u32;
            let j = (s.uv.y * h as f32) as u32;
            counts[(j * w + i) as usize] += 1;
        }
        let mut total = 0.0;
        for j in 0..h {
            for i in 0..w {
                let c = px[(j * w + i) as usize];
                total += c.dot(LUMINANCE) * (PI * (j as f32 + 0.5) / h as f32).sin();
            }
        }
        for j in 0..h {
            for i in 0..w {
                let c = px[(j * w + i) as usize];
                let p = c.dot(LUMINANCE) * (PI * (j as f32 + 0.5) / h as f32).sin() / total;
                let expect = p * n as f32;
                let got = counts[(j * w + i) as usize] as f32;
                // Stratified input: far tighter than Poisson noise, allow 1% + 3 counts.
                assert!((got - expect).abs() <= 0.01 * expect + 3.0, "({i},{j}) {got} vs {expect}");
                if j == 6 {
                    assert_eq!(got, 0.0);
                }
            }
        }
    }

    #[test]
    fn black_map_has_no_distribution() {
        assert!(EnvDistribution::new(4, 2, &[Vec3::ZERO; 8]).is_none());
        assert_eq!(uv_pdf_to_solid_angle(1.0, 0.0), 0.0);
    }
}
