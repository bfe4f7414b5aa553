//! Slope moments of a tangent-space normal map for LEAN mapping (Olano and Baker,
//! "LEAN Mapping", I3D 2010): per texel the slopes `x = -n_x / n_z`, `y = -n_y / n_z`
//! of its normal and their products `x^2`, `y^2`, `x y`, each in a summed-area table,
//! so the exact box average over a footprint gives the slope mean `b = E[(x, y)]` and
//! covariance `Sigma = E[s s^T] - b b^T` of the normals the footprint covers
//! ([`SlopeStats`]). The averages use the same boxes as the normal map's own lookup
//! ([`SatFilter`], one [`LookupCache`]), so they describe exactly the texels whose
//! average normal the renderer shades with.
//!
//! Slopes are those of the map's own normals, before `normalTexture.scale` (which
//! scales slopes by `s` and the second moments by `s^2`: [`SlopeStats::scaled`]); they do
//! not depend on the decoded normal's length, so 8-bit maps need no renormalisation.
//!
//! Storage: five wrapping `u32` channels (a four-channel table of `x, y, x^2, y^2` and
//! a one-channel table of `x y`) of 16-bit fixed-point values, 20 bytes per texel, which
//! replace the map's RGB table: the mean slope also gives the filtered normal
//! ([`SlopeStats::encoded_normal`], `PreparedTexture::with_moments`). Slopes are clamped to length [`MAX_SLOPE`] (63 degrees from
//! the macro normal), which bounds the fixed-point range; zero is exact in every channel
//! (a flat map's moments are exactly 0). Rounding each texel's value to 16 bits moves a
//! variance by at most [`SlopeStats::quantisation_slack`], which
//! [`SlopeStats::covariance`] subtracts, so a constant map (flat or tilted) has zero
//! covariance and its lobe is exactly the unfiltered one.

use super::filter::{Filter, LookupCache, SatFilter, TexelFootprint};
use super::sat::SummedAreaTable;
use super::{TexelImage, Texels, WrapMode};
use glam::{DVec2, Vec3};

/// Largest slope length stored (`tan 63.4` degrees); steeper texels are clamped along
/// their direction. It sets the fixed-point step (module notes).
pub const MAX_SLOPE: f64 = 2.0;

/// Half the code range of the signed channels (`x`, `y`, `x y`): code `HALF` is 0.
const HALF: f64 = 32767.0;
/// Code range of the non-negative channels (`x^2`, `y^2`).
const FULL: f64 = 65535.0;

/// The slopes `(x, y) = (-n_x / n_z, -n_y / n_z)` of a decoded tangent-space normal
/// `n = 2t - 1`, clamped to length [`MAX_SLOPE`] (a texel at or below the horizon,
/// `n_z <= 0`, takes the steepest slope along its direction; a zero normal is flat).
pub fn texel_slopes(n: Vec3) -> DVec2 {
    let n = n.as_dvec3();
    let t = DVec2::new(-n.x, -n.y);
    // Squared lengths: the square root (the build's bottleneck, run for every texel of
    // every normal map) is needed only when the slope is clamped.
    let len2 = t.length_squared();
    if len2 == 0.0 || !len2.is_finite() {
        return DVec2::ZERO;
    }
    if n.z <= 0.0 || (n.z * MAX_SLOPE) * (n.z * MAX_SLOPE) <= len2 {
        return t / len2.sqrt() * MAX_SLOPE;
    }
    t / n.z
}

/// Footprint statistics of the slopes: the box averages `E[x], E[y], E[x^2], E[y^2],
/// E[x y]` (module notes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlopeStats {
    /// Mean slope `b = (E[x], E[y])`.
    pub mean: DVec2,
    /// Second moments `(E[x^2], E[y^2], E[x y])`.
    pub second: [f64; 3],
    /// Scale the moments were multiplied by ([`SlopeStats::scaled`]), for the slack.
    scale: f64,
}

impl SlopeStats {
    /// Statistics with the given moments (unscaled map slopes).
    pub fn new(mean: DVec2, second: [f64; 3]) -> Self {
        Self { mean, second, scale: 1.0 }
    }

    /// The statistics of the slopes scaled by `s` (`normalTexture.scale` multiplies a
    /// normal's x and y, hence its slopes): mean `s b`, second moments `s^2 E[.]`.
    pub fn scaled(self, s: f64) -> Self {
        let s2 = s * s;
        Self {
            mean: self.mean * s,
            second: self.second.map(|m| m * s2),
            scale: self.scale * s.abs(),
        }
    }

    /// The largest error the 16-bit rounding of each texel's values (and the filter's
    /// `f32` result) can put into a variance `E[x^2] - E[x]^2` whose mean is `mean`:
    /// `d2 + 2 |mean| d1 + d1^2` for the per-texel rounding bounds `d1 = MAX_SLOPE / (2
    /// HALF)` of a slope and `d2 = MAX_SLOPE^2 / (2 FULL)` of a square, plus `2^-22`
    /// of each channel's range for the `f32` averages; scaled like the moments.
    pub fn quantisation_slack(&self, mean: f64) -> f64 {
        let f32_rel = f64::powi(2.0, -22);
        let d1 = MAX_SLOPE / (2.0 * HALF) + f32_rel * 2.0 * MAX_SLOPE;
        let d2 = MAX_SLOPE * MAX_SLOPE / (2.0 * FULL) + f32_rel * MAX_SLOPE * MAX_SLOPE;
        let (d1, d2) = (d1 * self.scale, d2 * self.scale * self.scale);
        d2 + 2.0 * mean.abs() * d1 + d1 * d1
    }

    /// The slope covariance `(S_xx, S_yy, S_xy)`, each variance lowered by
    /// [`SlopeStats::quantisation_slack`] (never below 0) and the covariance limited to
    /// keep the matrix positive semi-definite: exactly 0 for a constant map.
    pub fn covariance(&self) -> [f64; 3] {
        let [xx, yy, xy] = self.second;
        let (bx, by) = (self.mean.x, self.mean.y);
        let sxx = (xx - bx * bx - self.quantisation_slack(bx)).max(0.0);
        let syy = (yy - by * by - self.quantisation_slack(by)).max(0.0);
        let limit = (sxx * syy).sqrt();
        let sxy = (xy - bx * by).clamp(-limit, limit);
        if sxx.is_finite() && syy.is_finite() && sxy.is_finite() {
            [sxx, syy, sxy]
        } else {
            [0.0; 3]
        }
    }
}

impl SlopeStats {
    /// The filtered normal these statistics describe, encoded as a normal map's RGB
    /// (`(n + 1) / 2`): the direction of the mean slope, `normalize(-b_x, -b_y, 1)`
    /// (LEAN's mean normal, Olano and Baker 2010, section 3), at the length an average
    /// of the footprint's unit normals would have, `sqrt((1 + |b|^2) / (1 + E[x^2] +
    /// E[y^2]))` (variances after [`SlopeStats::covariance`]'s slack), so Toksvig's
    /// widening still sees the spread where LEAN's lobe does not apply. The length is
    /// exact for a constant map (1) and for slopes of one length spread evenly around
    /// a zero mean (`1 / sqrt(1 + r^2)`, the mean unit normal's length), and to second
    /// order for small spreads.
    pub fn encoded_normal(&self) -> Vec3 {
        let b = self.mean;
        let [sxx, syy, _] = self.covariance();
        let m2 = 1.0 + b.length_squared();
        let length = (m2 / (m2 + sxx + syy)).sqrt();
        let n = glam::DVec3::new(-b.x, -b.y, 1.0).normalize() * length;
        let n = if n.is_finite() { n } else { glam::DVec3::Z };
        (n * 0.5 + glam::DVec3::splat(0.5)).as_vec3()
    }
}

/// The slope-moment tables of one normal map, filtered like its [`SatFilter`].
pub struct SlopeMoments {
    /// `x, y, x^2, y^2`.
    first: SatFilter,
    /// `x y`.
    cross: SatFilter,
    /// Unique per set of tables (process-wide), the key of [`LookupCache`]'s memo: an
    /// address could be reused by the next frame's tables.
    id: u64,
}

/// Source of [`SlopeMoments::id`].
static NEXT_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// The fixed-point code of `v` in `[0, FULL]`, rounded to nearest: truncating `v + 0.5`
/// after the clamp (all operands are then non-negative; NaN becomes 0 either way), as
/// `f64::round` is a libm call on baseline x86-64.
fn code(v: f64) -> u16 {
    (v.clamp(0.0, FULL) + 0.5) as u16
}

/// The codes of the first table, `x, y, x^2, y^2`, of one texel's slopes (module notes).
fn first_codes(s: DVec2) -> [u16; 4] {
    let signed = |v: f64| code(HALF + (v / MAX_SLOPE) * HALF);
    let square = |v: f64| code((v / (MAX_SLOPE * MAX_SLOPE)) * FULL);
    [signed(s.x), signed(s.y), square(s.x * s.x), square(s.y * s.y)]
}

/// The code of the cross table, `x y`, of one texel's slopes.
fn cross_code(s: DVec2) -> [u16; 1] {
    [code(HALF + s.x * s.y / (MAX_SLOPE * MAX_SLOPE) * HALF)]
}

/// The `N` codes `encode` gives each texel from index `start` of `data` (`cs` channels
/// each, `unit` turning a channel into `[0, 1]`) into `out`; texels past a short
/// buffer are flat.
fn code_row<S: Copy, const N: usize>(
    data: &[S],
    start: usize,
    cs: usize,
    out: &mut [u16],
    unit: impl Fn(S) -> f32,
    encode: impl Fn(DVec2) -> [u16; N],
) {
    for (i, codes_out) in out.chunks_exact_mut(N).enumerate() {
        let k = start + i * cs;
        let t = match data.get(k..k + 3) {
            Some(t) => Vec3::new(unit(t[0]), unit(t[1]), unit(t[2])),
            None => Vec3::new(0.5, 0.5, 1.0),
        };
        codes_out.copy_from_slice(&encode(texel_slopes(t * 2.0 - Vec3::ONE)));
    }
}

/// Row `j` of `image`'s codes (`encode`'s `N` per texel), computed where a table build
/// reads it: no 16-bit code image of the whole map (42 MB for 2048 x 2048) is held.
fn code_rows<'a, const N: usize>(
    image: &'a TexelImage,
    unit8: &'a [f32; 256],
    encode: fn(DVec2) -> [u16; N],
) -> impl Fn(usize, &mut [u16]) + Sync + 'a {
    let cs = usize::from(image.channels);
    let w = image.width as usize;
    move |j, row| {
        let start = j * w * cs;
        match &image.texels {
            Texels::U8(d) => code_row(d, start, cs, row, |v| unit8[usize::from(v)], encode),
            Texels::U16(d) => code_row(d, start, cs, row, |v| f32::from(v) / 65535.0, encode),
            Texels::F32(d) => code_row(d, start, cs, row, |v| v, encode),
        }
    }
}

impl SlopeMoments {
    /// The tables of `image` (a normal map: R, G, B hold `(n + 1) / 2`) under the
    /// sampler's wrap modes; `None` for an image of fewer than three channels. Missing
    /// texels of a short buffer are flat.
    pub fn new(image: &TexelImage, wrap_s: WrapMode, wrap_t: WrapMode) -> Option<Self> {
        let cs = usize::from(image.channels);
        if cs < 3 {
            return None;
        }
        // 8-bit channels through a table of the same quotients (no division per texel).
        let unit8: [f32; 256] = std::array::from_fn(|v| v as f32 / 255.0);
        let (width, height) = (image.width, image.height);
        // Computed rows are built in one band each (no carry pass computing them twice),
        // so the two tables are built side by side, each computing only its own codes.
        let (first, cross) = rayon::join(
            || {
                let rows = code_rows(image, &unit8, first_codes);
                SummedAreaTable::from_u16_rows(width, height, 4, &[0, 1, 2, 3], rows)
            },
            || {
                let rows = code_rows(image, &unit8, cross_code);
                SummedAreaTable::from_u16_rows(width, height, 1, &[0], rows)
            },
        );
        Some(Self {
            first: SatFilter::new(first, wrap_s, wrap_t),
            cross: SatFilter::new(cross, wrap_s, wrap_t),
            id: NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
        })
    }

    /// The footprint's slope statistics (`cache`: the boxes of the other lookups of the
    /// same footprint, reused; a second call for the same footprint, as the filtered
    /// normal and LEAN's lobe make, returns the first's result).
    pub fn stats(&self, fp: &TexelFootprint, cache: &mut LookupCache) -> SlopeStats {
        if let Some((id, key, st)) = cache.slopes {
            if id == self.id && key == *fp {
                return st;
            }
        }
        let st = self.compute(fp, cache);
        cache.slopes = Some((self.id, *fp, st));
        st
    }

    fn compute(&self, fp: &TexelFootprint, cache: &mut LookupCache) -> SlopeStats {
        let f = self.first.filter_cached(fp, cache).map(f64::from);
        let c = f64::from(self.cross.filter_cached(fp, cache)[0]);
        let signed = |v: f64| (v * FULL - HALF) / HALF * MAX_SLOPE;
        let square = |v: f64| v * MAX_SLOPE * MAX_SLOPE;
        let cross = (c * FULL - HALF) / HALF * MAX_SLOPE * MAX_SLOPE;
        SlopeStats::new(DVec2::new(signed(f[0]), signed(f[1])), [square(f[2]), square(f[3]), cross])
    }

    /// Bytes of the moment tables per texel.
    pub fn bytes_per_texel(&self) -> f64 {
        self.first.bytes_per_texel() + self.cross.bytes_per_texel()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `w x h` RGB 8-bit normal map from a function of the texel.
    fn map(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 3]) -> TexelImage {
        let mut d = Vec::new();
        for y in 0..h {
            for x in 0..w {
                d.extend_from_slice(&f(x, y));
            }
        }
        TexelImage { width: w, height: h, channels: 3, texels: Texels::U8(d.into()) }
    }

    fn decoded(t: [u8; 3]) -> Vec3 {
        Vec3::new(f32::from(t[0]), f32::from(t[1]), f32::from(t[2])) / 255.0 * 2.0 - Vec3::ONE
    }

    fn box_fp(x0: f64, y0: f64, x1: f64, y1: f64) -> TexelFootprint {
        let (a, b) = (DVec2::new(x0, y0), DVec2::new(x1, y1));
        TexelFootprint {
            center: 0.5 * (a + b),
            corners: [a, DVec2::new(x1, y0), b, DVec2::new(x0, y1)],
        }
    }

    #[test]
    fn box_moments_match_a_brute_force_f64_sum() {
        // A pseudo-random 8-bit normal map with steep texels (some beyond MAX_SLOPE).
        let texel = |x: u32, y: u32| {
            let h = (x.wrapping_mul(2654435761) ^ y.wrapping_mul(40503)).wrapping_mul(2246822519);
            [(h >> 8) as u8, (h >> 16) as u8, 128 + ((h >> 24) as u8 >> 1)]
        };
        let img = map(37, 23, texel);
        let m = SlopeMoments::new(&img, WrapMode::Repeat, WrapMode::Repeat).unwrap();
        let mut cache = LookupCache::default();
        for (x0, y0, x1, y1) in [(0, 0, 37, 23), (3, 5, 11, 9), (30, 2, 45, 30), (7, 7, 8, 8)] {
            let st = m.stats(&box_fp(x0 as f64, y0 as f64, x1 as f64, y1 as f64), &mut cache);
            let mut sum = [0.0f64; 5];
            let mut count = 0.0;
            for y in y0..y1 {
                for x in x0..x1 {
                    let s = texel_slopes(decoded(texel(x % 37, y % 23)));
                    for (a, v) in sum.iter_mut().zip([s.x, s.y, s.x * s.x, s.y * s.y, s.x * s.y]) {
                        *a += v;
                    }
                    count += 1.0;
                }
            }
            let e = sum.map(|v| v / count);
            // Per texel rounding: half a code step of each channel.
            let (d1, d2) = (MAX_SLOPE / (2.0 * HALF), MAX_SLOPE * MAX_SLOPE / (2.0 * FULL));
            let tol = |d: f64| d + 2e-6 * MAX_SLOPE * MAX_SLOPE;
            assert!((st.mean.x - e[0]).abs() <= tol(d1), "{st:?} {e:?}");
            assert!((st.mean.y - e[1]).abs() <= tol(d1), "{st:?} {e:?}");
            assert!((st.second[0] - e[2]).abs() <= tol(d2), "{st:?} {e:?}");
            assert!((st.second[1] - e[3]).abs() <= tol(d2), "{st:?} {e:?}");
            assert!((st.second[2] - e[4]).abs() <= tol(2.0 * d2), "{st:?} {e:?}");
            // A spread of steep random normals has a real covariance.
            if (x1 - x0) * (y1 - y0) > 1 {
                let c = st.covariance();
                assert!(c[0] > 0.1 && c[1] > 0.1 && c[2].abs() < (c[0] * c[1]).sqrt(), "{c:?}");
            }
        }
    }

    #[test]
    fn constant_maps_have_zero_covariance_and_their_slope_as_mean() {
        let mut cache = LookupCache::default();
        let fp = box_fp(1.3, 2.7, 9.1, 5.2);
        // Exactly flat (float data), 8-bit "flat" (128, 128, 255) and a 30 degree tilt.
        let flat = TexelImage {
            width: 8,
            height: 8,
            channels: 3,
            texels: Texels::F32([0.5, 0.5, 1.0].repeat(64).into()),
        };
        let m = SlopeMoments::new(&flat, WrapMode::Repeat, WrapMode::Repeat).unwrap();
        let st = m.stats(&fp, &mut cache);
        assert!(st.second[..2] == [0.0; 2] && st.second[2].abs() < 1e-8, "{st:?}");
        assert_eq!(st.covariance(), [0.0; 3]);
        assert!(st.mean.length() < 1e-6, "{st:?}");
        for t in [[128u8, 128, 255], [192, 100, 222], [10, 250, 140]] {
            let m = SlopeMoments::new(&map(8, 8, |_, _| t), WrapMode::Repeat, WrapMode::Repeat)
                .unwrap();
            let st = m.stats(&fp, &mut cache);
            assert_eq!(st.covariance(), [0.0; 3], "{t:?}: {st:?}");
            assert_eq!(st.scaled(1.7).covariance(), [0.0; 3], "{t:?}: {st:?}");
            let s = texel_slopes(decoded(t));
            assert!((st.mean - s).length() < 1e-4, "{t:?}: {st:?} vs {s}");
        }
    }

    #[test]
    fn two_valued_maps_have_the_variance_of_their_slopes() {
        // Columns alternate between slopes +d and -d in x (normals tilted about y):
        // mean 0, E[x^2] = d^2, no y spread.
        let d = 0.3f32;
        let n = Vec3::new(d, 0.0, 1.0).normalize();
        let enc = |c: f32| [((c * 0.5 + 0.5) * 255.0).round() as u8];
        let img = map(16, 4, |x, _| {
            let nx = if x % 2 == 0 { n.x } else { -n.x };
            [enc(nx)[0], 128, enc(n.z)[0]]
        });
        let m = SlopeMoments::new(&img, WrapMode::Repeat, WrapMode::Repeat).unwrap();
        let st = m.stats(&box_fp(0.0, 0.0, 16.0, 4.0), &mut LookupCache::default());
        let s = texel_slopes(decoded([enc(n.x)[0], 128, enc(n.z)[0]]));
        let c = st.covariance();
        assert!((c[0] - s.x * s.x).abs() < 2e-3, "{c:?} vs {}", s.x * s.x);
        assert!(c[1] == 0.0 && c[2] == 0.0, "{c:?}");
        // Scaled by 2: four times the variance.
        let c2 = st.scaled(2.0).covariance();
        assert!((c2[0] - 4.0 * c[0]).abs() < 1e-3, "{c2:?}");
    }

    #[test]
    fn slopes_follow_the_normal_and_are_clamped() {
        assert_eq!(texel_slopes(Vec3::Z), DVec2::ZERO);
        assert_eq!(texel_slopes(Vec3::ZERO), DVec2::ZERO);
        let s = texel_slopes(Vec3::new(0.5, -0.25, 1.0));
        assert!((s - DVec2::new(-0.5, 0.25)).length() < 1e-7);
        // Below the horizon and beyond MAX_SLOPE: the steepest slope, same direction.
        let s = texel_slopes(Vec3::new(1.0, 0.0, -0.2));
        assert!((s - DVec2::new(-MAX_SLOPE, 0.0)).length() < 1e-12);
        let s = texel_slopes(Vec3::new(0.0, 3.0, 1.0));
        assert!((s - DVec2::new(0.0, -MAX_SLOPE)).length() < 1e-12);
    }
}
