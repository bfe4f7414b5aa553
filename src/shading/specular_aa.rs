//! Specular antialiasing: widening the GGX roughness by the normal variation that one
//! pixel (or sub-pixel) footprint averages away.
//!
//! A glossy lobe narrower than the spread of normals inside a footprint sparkles: the
//! one normal that shading evaluates stands for many. Both sources of spread are turned
//! into a variance of the normal distribution and added to `alpha^2`, the convention of
//! Tokuyoshi and Kaplanyan, "Improved Geometric Specular Antialiasing" (I3D 2019), which
//! refines Kaplanyan, Hill, Patney and Lefohn, "Filtering Distributions of Normals for
//! Shading Antialiasing" (HPG 2016):
//!
//! `alpha'^2 = clamp(alpha^2 + min(2 sigma_g^2, KAPPA) + 2 sigma_t^2, 0, 1)`.
//!
//! - **Geometry (curvature), `sigma_g^2`**: the paper estimates the normal's screen
//!   derivatives with `ddx`/`ddy` and a pixel filter of variance `SIGMA2`
//!   (`sigma_g^2 = SIGMA2 (|dn/dx|^2 + |dn/dy|^2)`). The bundle gives the same
//!   derivatives without neighbours: the interpolated (vertex) normals at the four
//!   corner hits, differenced across the bundle ([`bundle_normal_derivatives`]). The
//!   clamp `KAPPA` keeps a mis-estimated derivative (a corner on another part of the
//!   same mesh) from turning a mirror into chalk.
//! - **Normal map, `sigma_t^2`**: Toksvig, "Mipmapping Normal Maps" (JGT 2005): the
//!   average of unit normals over a footprint is shorter than 1 by how much they spread,
//!   and a Gaussian spread of variance `sigma^2` gives a mean of length `|N|` with
//!   `sigma^2 = (1 - |N|) / |N|`. The summed-area table already averages the normal map
//!   over the footprint (texel values, and the tangent-space decode `2t - 1` is affine),
//!   so the un-renormalised filtered normal's length *is* Toksvig's `|N|` at no extra
//!   cost. Since session 7 it serves only where LEAN mapping (below) does not apply:
//!   layered materials (sheen, clear-coat, transmission), near-mirrors, clear-coat
//!   normal maps and the path integrator's sampled lobe.
//!
//! The supersampled reference (`--filter nearest --spp N`) averages nothing and is
//! therefore never widened (the renderer switches this off for the nearest filter).
//!
//! **The lower envelope.** Replacing the lobe by the widened one makes images worse
//! against that reference: widening `alpha^2` keeps a lobe's energy but gives GGX's
//! long tails to the whole footprint, whereas the true footprint average of a narrow
//! lobe over normals that are *not* an isotropic Gaussian (the helmet visor's scratches
//! are lines in normal space; smooth bumps are gradients across the pixel) keeps the
//! narrow lobe's tails. Under a bright point light those tails show (DamagedHelmet
//! 600x600, interior tone-mapped RMSE against `--filter nearest --spp 256`: 0.0037
//! without, 0.035 with the replaced lobe). What the widened lobe does get right is the
//! peak: where the centre normal catches a highlight narrower than the footprint, the
//! footprint's average is at most the widened lobe's value. So the renderer evaluates
//! both and takes the smaller, per punctual light and channel
//! (`min(f(alpha), f(alpha'))`): away from the peak that is the unwidened lobe, at the
//! peak the widened one. Measured on the same scene and reference: interior 0.00369
//! (0.00372 without specular antialiasing), whole frame 0.00433 (0.00430), and the
//! brightest pixel 3623 where the reference's is 3800 (10412 without: a firefly of a
//! sub-pixel highlight lighting its whole pixel). A heuristic, not a filter: it can only
//! remove energy, never add the highlights a bumpy surface spreads out. The path
//! integrator samples one lobe, so there the widened lobe replaces the original.
//! **On by default**; `--no-specular-aa` turns it off.
//!
//! # LEAN mapping
//!
//! Toksvig's isotropic widening under the envelope cannot add the highlights that the
//! normals inside a footprint catch and its mean normal does not (the bumpy glossy
//! sphere, `scenes/glossy_sphere.glb`: one bundle was 2.4x the error of 16 samples per
//! pixel). Olano and Baker, "LEAN Mapping" (I3D 2010), keep the normal map's slope
//! moments in filterable tables, so a footprint's box average gives the mean slope `b`
//! and the covariance `Sigma` of the normals it covers ([`crate::texture::moments`]:
//! five `u32` SAT channels per normal map, box averages exact up to 16-bit rounding of
//! each texel, with a slack that makes a constant map's covariance exactly 0). Where
//! they exist the renderer shades punctual lights with [`LeanLobe`] instead of Toksvig's
//! term:
//!
//! - **Frame**: the lobe is centred on the shading normal `n` of the filtered map (so a
//!   constant map, flat or tilted, gives today's lobe: [`LeanLobe::new`] returns `None`
//!   and the unchanged GGX lobe is evaluated, bit for bit), and `Sigma` is carried into
//!   `n`'s tangent frame to first order (`Sigma' = (n.N)^2 R Sigma R^T`).
//! - **Distribution**: LEAN's Beckmann lobe is a Gaussian of slopes of covariance
//!   `Sigma + alpha^2 / 2 I` (Dupuy et al., "Linear Efficient Antialiased Displacement
//!   and Reflectance Mapping", SIGGRAPH Asia 2013, give the same relation `alpha^2 = 2
//!   sigma^2` between a Beckmann roughness and its slope variance; Walter et al. 2007
//!   match GGX and Beckmann at equal `alpha`). The glTF lobe is GGX, whose tails are
//!   far longer than a Gaussian's, and the true footprint average is the GGX lobe
//!   convolved with the footprint's slopes: a Gaussian core of that covariance where
//!   the spread dominates, and GGX's own tail `alpha^2 / (pi |p|^4)` far from it. So the
//!   slope density is the Gaussian core with weight `1 - a2 / c` plus the GGX-shaped tail
//!   `a2 / (pi (c + |p|^2)^2)` of mass `a2 / c` (`c = a2 + tr Sigma'`, `a2 = alpha^2`):
//!   it integrates to 1, is exactly GGX for `Sigma' = 0`, and matched a Monte-Carlo
//!   convolution at `alpha = 0.0225`, `Sigma = 0.05 I` within 5% up to two standard
//!   deviations and 10-36% beyond (where the values are 1/100 to 1/30000 of the peak). Measured on the sphere (600x600, tone-mapped RMSE against
//!   `--filter nearest --spp 256`): an anisotropic GGX of matrix `alpha^2 I + 2 Sigma'`
//!   0.0971 (its tails light the whole bump), the pure Gaussian (Beckmann) 0.0496, the
//!   core with the GGX tail **0.0415** (16 samples per pixel: 0.0236, so 1.76x; 4
//!   samples: 0.0439). Visibility is the anisotropic height-correlated Smith term with
//!   the same matrix (Heitz 2014).
//! - **Near-mirrors are left out** ([`LEAN_MIN_ALPHA`]): a lobe narrower than an 8-bit
//!   map's slope step shows each texel's reflection of a point light at its own pixel,
//!   and a Gaussian of the footprint's moments (most of the helmet visor's footprints
//!   straddle a scratch or a panel edge: two clusters of normals) spreads it over every
//!   footprint whose spread reaches the light. With LEAN there, DamagedHelmet's whole
//!   frame error was 0.00508 (0.00423 before); without, 0.00399.
//! - The curvature term keeps its envelope: `min(f_lean(alpha), f_lean(alpha'))` with
//!   `alpha'` widened by the curvature alone.
//!
//! A two-part fit by the method of moments was tried and not kept: a fourth-moment
//! table (`E|s|^4`, `f64`, 8 more bytes per texel) chose a spike-and-slab (peaked
//! distributions) or a split into two Gaussians along the principal axis (flat ones,
//! Pearson 1894); it took the helmet from 0.00399 to 0.00392 and the sphere from 0.0415
//! to 0.0416, for 33.5 MB more on the helmet's 2048 x 2048 normal map.

use super::MetalRoughBrdf;
use crate::texture::moments::SlopeStats;
use glam::{Vec3, Vec4};
use std::f32::consts::PI;

/// Variance of the pixel filter in pixel units that turns normal derivatives into a
/// normal variance: 1/12, the variance of the unit box filter the renderer's pixels and
/// its supersampled reference integrate over (Tokuyoshi and Kaplanyan 2019 use 0.25 for
/// the wider kernel of temporal antialiasing, which over-widens a box pixel threefold).
pub const SIGMA2: f32 = 1.0 / 12.0;

/// Clamp on the curvature term (Tokuyoshi and Kaplanyan 2019: 0.18), so a footprint that
/// spans a crease of the same mesh is not blurred into a diffuse surface.
pub const KAPPA: f32 = 0.18;

/// Slack on the filtered normal's length before it counts as shortened: 8-bit normal
/// maps decode in steps of 2/255 per component, so even a constant map's texels are unit
/// length only to about that; without the slack every texel would widen the lobe.
pub const LENGTH_SLACK: f32 = 2.0 / 255.0;

/// Toksvig's variance `(1 - |N|) / |N|` for the length of an averaged unit normal
/// (lengths within [`LENGTH_SLACK`] of 1, above, or NaN give 0).
pub fn toksvig_variance(length: f32) -> f32 {
    let len = (length + LENGTH_SLACK).min(1.0);
    if len <= 1e-4 {
        // No direction survives the average: as wide as it gets.
        return 1.0;
    }
    (1.0 - len) / len
}

/// Normal derivatives across a bundle from the normals at its corners (raster order
/// `(x, y)`, `(x+1, y)`, `(x+1, y+1)`, `(x, y+1)`): `(dn/dx, dn/dy)` per bundle width.
/// Missing corners (misses, other meshes) take the centre normal `center`, which can
/// only under-estimate the curvature.
pub fn bundle_normal_derivatives(center: Vec3, corners: [Option<Vec3>; 4]) -> (Vec3, Vec3) {
    let n = corners.map(|c| c.unwrap_or(center));
    let dx = 0.5 * ((n[1] - n[0]) + (n[2] - n[3]));
    let dy = 0.5 * ((n[3] - n[0]) + (n[2] - n[1]));
    (dx, dy)
}

/// The widened `alpha^2` for `alpha2 = alpha^2`, normal derivatives `(dx, dy)` across
/// the footprint and the filtered normal map's length (`None` without a normal map).
pub fn widen_alpha2(alpha2: f32, (dx, dy): (Vec3, Vec3), normal_map_length: Option<f32>) -> f32 {
    let geometric = (2.0 * SIGMA2 * (dx.length_squared() + dy.length_squared())).min(KAPPA);
    let geometric = if geometric.is_finite() { geometric } else { 0.0 };
    let mapped = normal_map_length.map_or(0.0, |l| 2.0 * toksvig_variance(l));
    (alpha2 + geometric + mapped).clamp(0.0, 1.0)
}

/// The perceptual roughness whose `alpha = roughness^2` has the widened `alpha^2`
/// (glTF's `alpha = roughness^2`, specification appendix B.2).
pub fn widen_roughness(roughness: f32, dn: (Vec3, Vec3), normal_map_length: Option<f32>) -> f32 {
    let r = if roughness.is_nan() { 0.0 } else { roughness.clamp(0.0, 1.0) };
    widen_alpha2(r.powi(4), dn, normal_map_length).sqrt().sqrt()
}

/// A punctual light's BRDF value with specular antialiasing: the lower envelope
/// `min(f(alpha), f(alpha'))` of the lobe and its widened version `wide`, per channel
/// (module docs: the widened lobe bounds the peak, the original keeps the tails). With
/// LEAN data (`lean`) both lobes are its anisotropic ones ([`LeanLobe::eval`]).
pub fn envelope(
    brdf: &MetalRoughBrdf,
    wide: Option<&MetalRoughBrdf>,
    lean: Option<&LeanLobe>,
    n: Vec3,
    v: Vec3,
    l: Vec3,
) -> Vec3 {
    let eval = |b: &MetalRoughBrdf| lean.map_or_else(|| b.eval(n, v, l), |x| x.eval(b, n, v, l));
    let f = eval(brdf);
    wide.map_or(f, |w| f.min(eval(w)))
}

/// Smallest `alpha` LEAN mapping shades: the slope step of an 8-bit normal map (`2 /
/// 255` per component). A lobe narrower than that resolves single texels' normals, so
/// a near-mirror under a point light shows each texel's reflection as a sparkle at its
/// own pixel, which no moments of the footprint can place; LEAN's lobe spreads them over
/// every footprint whose distribution reaches the light (DamagedHelmet's visor, alpha
/// 0.001: whole-frame error 0.00508 instead of 0.00399 with this bound, module docs).
pub const LEAN_MIN_ALPHA: f32 = 2.0 / 255.0;

/// Whether LEAN mapping can shade `brdf`: a base layer alone (the glTF lobe; sheen,
/// clear-coat and transmission keep Toksvig's widening) at least [`LEAN_MIN_ALPHA`]
/// wide.
pub fn lean_applies(brdf: &MetalRoughBrdf) -> bool {
    let layered = brdf.sheen.is_some() || brdf.clearcoat.is_some() || brdf.transmission.is_some();
    brdf.specular && !layered && brdf.alpha >= LEAN_MIN_ALPHA
}

/// LEAN mapping's specular lobe for one footprint (module docs, "LEAN mapping"): the
/// GGX lobe around the shading normal `n` with the slope matrix `alpha^2 I + 2 Sigma'`,
/// `Sigma'` the footprint's slope covariance carried into `n`'s tangent frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LeanLobe {
    /// Tangent of `n`'s frame (the normal map's tangent, orthogonalised against `n`).
    t: Vec3,
    /// Bitangent `n x t`.
    b: Vec3,
    /// `2 Sigma'` as `(xx, yy, xy)` in `(t, b)`.
    spread: [f32; 3],
}

impl LeanLobe {
    /// The lobe of a footprint with slope statistics `stats` (in the map's tangent
    /// frame, already scaled by `normalTexture.scale`), interpolated normal `big_n`,
    /// tangent `tangent` (`xyz`, handedness `w`) and shading normal `n` (the filtered
    /// map's normal, as shading uses it). `None` when the covariance is 0 (a constant
    /// map: the unfiltered lobe is exact) or the frame is degenerate.
    ///
    /// Slopes `s` in the map's frame `(T, B, N)` become slopes `s'` in `n`'s frame
    /// `(t, b, n)`; to first order around the lobe's centre `ds' = (n.N) R ds`, with
    /// `R_ij = e_i . E_j` (`e = (t, b)`, `E = (T, B)`): the microfacet normal
    /// `u(s) = N - s_x T - s_y B` has `du/ds_j = -E_j`, and `u` is parallel to `n`
    /// there with `|u| = 1 / (n.N)`. So `Sigma' = (n.N)^2 R Sigma R^T`, exact for a map
    /// whose mean normal is `N` (`R = I`).
    pub fn new(stats: &SlopeStats, big_n: Vec3, tangent: Vec4, n: Vec3) -> Option<Self> {
        let [sxx, syy, sxy] = stats.covariance();
        if sxx == 0.0 && syy == 0.0 {
            return None;
        }
        let tt = tangent.truncate();
        let big_t = (tt - big_n * big_n.dot(tt)).normalize_or_zero();
        let t = (tt - n * n.dot(tt)).normalize_or_zero();
        if big_t == Vec3::ZERO || t == Vec3::ZERO {
            return None;
        }
        let sign = if tangent.w < 0.0 { -1.0 } else { 1.0 };
        let big_b = big_n.cross(big_t) * sign;
        let b = n.cross(t) * sign;
        let k = f64::from(n.dot(big_n)).powi(2);
        let r = [
            [f64::from(t.dot(big_t)), f64::from(t.dot(big_b))],
            [f64::from(b.dot(big_t)), f64::from(b.dot(big_b))],
        ];
        let sigma = [[sxx, sxy], [sxy, syy]];
        // 2 (n.N)^2 R Sigma R^T.
        let m = |i: usize, j: usize| {
            let mut acc = 0.0;
            for p in 0..2 {
                for q in 0..2 {
                    acc += r[i][p] * sigma[p][q] * r[j][q];
                }
            }
            (2.0 * k * acc) as f32
        };
        let spread = [m(0, 0), m(1, 1), m(0, 1)];
        let finite = spread.iter().all(|x| x.is_finite());
        finite.then_some(Self { t, b, spread })
    }

    /// `2 Sigma'` as `(xx, yy, xy)` in the lobe's tangent frame.
    pub fn spread(&self) -> [f32; 3] {
        self.spread
    }

    /// `brdf`'s base layer (appendix B) at `n`, `v`, `l` with the anisotropic lobe:
    /// `D(h) = P(h_t / (n.h)) / (n.h)^4` with [`LeanLobe::slope_density`]'s `P`, and
    /// the height-correlated Smith visibility of the slope matrix `A = alpha^2 I +
    /// 2 Sigma'` `V = 1 / ((n.l + sqrt(l_t^T A l_t + (n.l)^2)) (n.v + sqrt(v_t^T A
    /// v_t + (n.v)^2)))` (Heitz, "Understanding the Masking-Shadowing Function in
    /// Microfacet-Based BRDFs", JCGT 2014, anisotropic GGX: `A = diag(alpha_x^2,
    /// alpha_y^2)` in its principal frame), `h_t`, `l_t`, `v_t` the components along `t`,
    /// `b`. With `Sigma' = 0` both are the isotropic GGX lobe's. A layered BRDF
    /// ([`lean_applies`] false) is evaluated unchanged.
    pub fn eval(&self, brdf: &MetalRoughBrdf, n: Vec3, v: Vec3, l: Vec3) -> Vec3 {
        if !lean_applies(brdf) {
            return brdf.eval(n, v, l);
        }
        let (n_l, n_v) = (n.dot(l), n.dot(v));
        if n_l <= 0.0 || n_v <= 0.0 {
            return Vec3::ZERO;
        }
        let h = (l + v).normalize_or_zero();
        if h == Vec3::ZERO {
            return Vec3::ZERO;
        }
        let f = brdf.schlick(v.dot(h).abs());
        let diffuse = (Vec3::ONE - f) * brdf.c_diff * brdf.diffuse_energy(n_v) / PI;
        let n_h = n.dot(h);
        if n_h <= 0.0 {
            return diffuse;
        }
        diffuse + f * self.dv(brdf.alpha * brdf.alpha, n_h, n_l, n_v, h, l, v)
    }

    /// The lobe's distribution of microfacet slopes `p` (in its frame) for `alpha^2 =
    /// a2`; `D(h) = P(p_h) / (n.h)^4` with `p_h = h_t / (n.h)`. Two parts (module docs):
    /// the Gaussian core of covariance `A / 2` (LEAN's Beckmann lobe) with weight
    /// `1 - a2 / c`, and the GGX tail `a2 / (pi (c + |p|^2)^2)` of mass `a2 / c`,
    /// `c = a2 + tr Sigma'`; it integrates to 1 over the slope plane and is the GGX
    /// distribution itself when `Sigma' = 0`.
    pub fn slope_density(&self, a2: f32, px: f32, py: f32) -> f32 {
        slab(a2, self.spread, px, py)
    }

    /// `D V` of the lobe for `alpha^2 = a2` (see [`LeanLobe::eval`]): `D` from
    /// [`LeanLobe::slope_density`], `V` with the slope matrix `A`.
    #[allow(clippy::too_many_arguments)]
    fn dv(&self, a2: f32, n_h: f32, n_l: f32, n_v: f32, h: Vec3, l: Vec3, v: Vec3) -> f32 {
        let [sx, sy, sxy] = self.spread;
        let (axx, ayy) = (a2 + sx, a2 + sy);
        let along = |w: Vec3| (w.dot(self.t), w.dot(self.b));
        let (hx, hy) = along(h);
        let d = self.slope_density(a2, hx / n_h, hy / n_h) / (n_h * n_h).powi(2);
        let lambda = |w: Vec3, c: f32| {
            let (x, y) = along(w);
            c + (axx * x * x + 2.0 * sxy * x * y + ayy * y * y + c * c).sqrt()
        };
        d / (lambda(l, n_l) * lambda(v, n_v))
    }
}

/// One slab of a LEAN lobe's slope distribution at slope `(px, py)`: the Gaussian core
/// of covariance `A / 2` (`A = a2 I + spread`) with weight `1 - a2 / c` and the GGX
/// tail `a2 / (pi (c + |p|^2)^2)` of mass `a2 / c`, `c = a2 + tr(spread) / 2`; it
/// integrates to 1 and is GGX's slope distribution itself for `spread = 0`.
fn slab(a2: f32, spread: [f32; 3], px: f32, py: f32) -> f32 {
    let [sx, sy, sxy] = spread;
    let (axx, ayy, axy) = (a2 + sx, a2 + sy, sxy);
    let det = axx * ayy - axy * axy;
    if det <= 0.0 || !det.is_finite() {
        return 0.0;
    }
    let e = (ayy * px * px - 2.0 * axy * px * py + axx * py * py) / det;
    let c = a2 + 0.5 * (sx + sy);
    let core = (1.0 - a2 / c) * (-e).exp() / (PI * det.sqrt());
    let r = c + px * px + py * py;
    core + a2 / (PI * r * r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toksvig_matches_its_formula_and_ignores_quantisation() {
        assert_eq!(toksvig_variance(1.0), 0.0);
        assert_eq!(toksvig_variance(1.0 - 1.0 / 255.0), 0.0);
        let l = 0.8 - LENGTH_SLACK;
        assert!((toksvig_variance(l) - 0.25).abs() < 1e-6);
        assert!(toksvig_variance(0.0) > 100.0 && toksvig_variance(f32::NAN) == 0.0);
    }

    #[test]
    fn flat_and_unmapped_surfaces_keep_their_roughness() {
        let flat = bundle_normal_derivatives(Vec3::Z, [Some(Vec3::Z); 4]);
        assert_eq!(flat, (Vec3::ZERO, Vec3::ZERO));
        assert_eq!(widen_roughness(0.3, flat, None), 0.3f32.powi(4).sqrt().sqrt());
        assert_eq!(widen_roughness(0.3, flat, Some(1.0)), widen_roughness(0.3, flat, None));
    }

    #[test]
    fn curvature_widens_up_to_kappa() {
        // A cylinder seen across: normals turn by 0.1 rad per bundle width in x.
        let a = 0.05f32;
        let n = |t: f32| Vec3::new(t.sin(), 0.0, t.cos());
        let c = [Some(n(-a)), Some(n(a)), Some(n(a)), Some(n(-a))];
        let (dx, dy) = bundle_normal_derivatives(Vec3::Z, c);
        assert!((dx.length() - 2.0 * a.sin()).abs() < 1e-6 && dy.length() < 1e-7);
        let expected = 2.0 * SIGMA2 * dx.length_squared();
        assert!((widen_alpha2(0.0, (dx, dy), None) - expected).abs() < 1e-7);
        // A huge turn is clamped to KAPPA; the normal map term adds on top.
        let big = (Vec3::X, Vec3::Y);
        assert_eq!(widen_alpha2(0.01, big, None), 0.01 + KAPPA);
        let l = 0.9 - LENGTH_SLACK;
        let w = widen_alpha2(0.01, big, Some(l));
        assert!((w - (0.01 + KAPPA + 2.0 * (0.1 / 0.9))).abs() < 1e-5, "{w}");
        assert_eq!(widen_alpha2(0.9, big, Some(0.0)), 1.0);
    }

    #[test]
    fn envelope_lowers_the_peak_and_keeps_the_tails() {
        let narrow = MetalRoughBrdf::new(Vec3::ONE, 1.0, 0.1);
        let wide = MetalRoughBrdf::new(Vec3::ONE, 1.0, 0.4);
        let (n, v) = (Vec3::Z, Vec3::new(0.6, 0.0, 0.8));
        // Mirror direction: the narrow peak is far above the wide lobe's.
        let mirror = Vec3::new(-0.6, 0.0, 0.8);
        let peak = envelope(&narrow, Some(&wide), None, n, v, mirror);
        assert_eq!(peak, wide.eval(n, v, mirror));
        assert!(peak.x < 0.1 * narrow.eval(n, v, mirror).x);
        // 30 degrees off the mirror direction the narrow lobe has fallen below the
        // wide one's tail: the envelope keeps the narrow value.
        let off = Vec3::new(-0.1, 0.0, 0.8).normalize();
        let tail = envelope(&narrow, Some(&wide), None, n, v, off);
        assert!(narrow.eval(n, v, off).x < wide.eval(n, v, off).x);
        assert_eq!(tail, narrow.eval(n, v, off));
        // Without widening it is the lobe itself.
        assert_eq!(envelope(&narrow, None, None, n, v, off), narrow.eval(n, v, off));
    }

    fn lobe(spread: [f32; 3]) -> LeanLobe {
        LeanLobe { t: Vec3::X, b: Vec3::Y, spread }
    }

    #[test]
    fn lean_distribution_integrates_to_one() {
        // The integral of D(h) (n.h) over the hemisphere of h is that of P over the
        // slope plane (D = P / (n.h)^4, dp = dw / (n.h)^3): 1 for every spread.
        for (a2, spread) in
            [(0.04, [0.1, 0.02, 0.03]), (0.0025, [0.2, 0.3, -0.1]), (0.04, [1e-4, 0.0, 0.0])]
        {
            let l = lobe(spread);
            let e = crate::shading::hemisphere_integral(600, |h| {
                f64::from(l.slope_density(a2, h.x / h.z, h.y / h.z) / h.z.powi(3))
            });
            assert!((e - 1.0).abs() < 5e-3, "{a2} {spread:?}: {e}");
        }
    }

    #[test]
    fn lean_lobe_without_spread_is_the_ggx_lobe() {
        let brdf = MetalRoughBrdf::new(Vec3::new(0.9, 0.7, 0.4), 1.0, 0.3);
        let v = Vec3::new(0.3, 0.1, 0.9).normalize();
        for l in [Vec3::new(-0.3, -0.1, 0.9), Vec3::new(0.5, -0.2, 0.7), Vec3::Z] {
            let l = l.normalize();
            let (a, b) = (lobe([0.0; 3]).eval(&brdf, Vec3::Z, v, l), brdf.eval(Vec3::Z, v, l));
            assert!((a - b).abs().max_element() <= 1e-5 * b.max_element(), "{a} vs {b}");
        }
        // A constant map (zero covariance) has no LEAN lobe: the unfiltered one is
        // exact and the renderer evaluates it unchanged.
        let st = SlopeStats::new(glam::DVec2::new(0.3, -0.2), [0.09, 0.04, -0.06]);
        let t = Vec4::new(1.0, 0.0, 0.0, 1.0);
        assert_eq!(LeanLobe::new(&st, Vec3::Z, t, Vec3::Z), None);
    }

    #[test]
    fn covariance_moves_into_the_shading_frame() {
        let st = SlopeStats::new(glam::DVec2::ZERO, [0.04, 0.01, 0.0]);
        let [sxx, syy, _] = st.covariance();
        let t = Vec4::new(1.0, 0.0, 0.0, 1.0);
        let l = LeanLobe::new(&st, Vec3::Z, t, Vec3::Z).unwrap();
        assert_eq!(l.spread(), [2.0 * sxx as f32, 2.0 * syy as f32, 0.0]);
        // Shading normal tilted by 30 degrees about the tangent: (n.N)^2 R Sigma R^T
        // with R = diag(1, cos 30).
        let c = 30f32.to_radians().cos();
        let n = Vec3::new(0.0, -(1.0 - c * c).sqrt(), c);
        let l = LeanLobe::new(&st, Vec3::Z, t, n).unwrap();
        let want = [2.0 * c * c * sxx as f32, 2.0 * c.powi(4) * syy as f32, 0.0];
        for (a, b) in l.spread().iter().zip(want) {
            assert!((a - b).abs() < 1e-6, "{:?} vs {want:?}", l.spread());
        }
    }

    #[test]
    fn two_valued_slopes_are_one_lobe_within_the_gaussian_error() {
        // A footprint whose normals take slopes +d and -d in x half each: the true
        // footprint average is the mean of the two lobes, 0.5 (P(p - d) + P(p + d)),
        // with GGX's P for alpha^2 = a2. LEAN replaces it by one lobe of the same mean
        // (0) and covariance (d^2 + the lobe's own). At x = d^2 / (a2 / 2) = 0.5 the
        // single Gaussian overestimates a mixture of two Gaussians by 4.8% at the centre
        // and 1.1% at the peaks (exp(-x/2) sqrt(1 + x) and its like); GGX's core is
        // sharper than a Gaussian, so here the centre is 25.5% high and the peaks 6.8%
        // low (the error of the Gaussian core).
        let (a2, d) = (0.04f32, 0.1f32);
        let st = SlopeStats::new(glam::DVec2::ZERO, [f64::from(d * d), 0.0, 0.0]);
        let l = LeanLobe::new(&st, Vec3::Z, Vec4::new(1.0, 0.0, 0.0, 1.0), Vec3::Z).unwrap();
        let ggx = |p: f32| a2 / (PI * (a2 + p * p).powi(2));
        let two = |p: f32| 0.5 * (ggx(p - d) + ggx(p + d));
        let err = |p: f32| l.slope_density(a2, p, 0.0) / two(p) - 1.0;
        assert!((err(0.0) - 0.255).abs() < 0.01, "{}", err(0.0));
        assert!((err(d) + 0.068).abs() < 0.01, "{}", err(d));
        // Far from both, the GGX tails agree (the tail term; 10% low at p = 1 from its
        // offset c = a2 + d^2).
        assert!(err(1.0).abs() < 0.12, "{}", err(1.0));
    }
}
