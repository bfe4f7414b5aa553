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
//!   cost. Toksvig was chosen over LEAN mapping (Olano and Baker 2010) and Han et al.'s
//!   frequency-domain normal map filtering (2007) because both need extra tables (second
//!   moments, or spherical lobes per texel) for every normal map, while the length comes
//!   free with the table the renderer builds anyway; LEAN's advantage, anisotropic
//!   variance, matters little after the isotropic GGX it feeds.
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

use super::MetalRoughBrdf;
use glam::Vec3;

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
/// (module docs: the widened lobe bounds the peak, the original keeps the tails).
pub fn envelope(
    brdf: &MetalRoughBrdf,
    wide: Option<&MetalRoughBrdf>,
    n: Vec3,
    v: Vec3,
    l: Vec3,
) -> Vec3 {
    let f = brdf.eval(n, v, l);
    wide.map_or(f, |w| f.min(w.eval(n, v, l)))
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
        let peak = envelope(&narrow, Some(&wide), n, v, mirror);
        assert_eq!(peak, wide.eval(n, v, mirror));
        assert!(peak.x < 0.1 * narrow.eval(n, v, mirror).x);
        // 30 degrees off the mirror direction the narrow lobe has fallen below the
        // wide one's tail: the envelope keeps the narrow value.
        let off = Vec3::new(-0.1, 0.0, 0.8).normalize();
        let tail = envelope(&narrow, Some(&wide), n, v, off);
        assert!(narrow.eval(n, v, off).x < wide.eval(n, v, off).x);
        assert_eq!(tail, narrow.eval(n, v, off));
        // Without widening it is the lobe itself.
        assert_eq!(envelope(&narrow, None, n, v, off), narrow.eval(n, v, off));
    }
}
