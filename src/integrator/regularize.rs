//! Path regularisation: no lobe met after a scattering event is narrower than the path
//! that reached it already is.
//!
//! A light path of the form camera -> rough -> smooth -> small bright light (a caustic:
//! the sun of an HDR sky seen in a polished metal from a diffuse wall) is found only by
//! the BSDF sample of the smooth vertex, with a probability of the order of the sun's
//! solid angle, and then carries the sun's radiance: a rare, huge sample. Such paths
//! make a pixel's error heavy-tailed: on DamagedHelmet under `sunrise.exr` (192 px,
//! 4 seeds each) single samples of 300-1000 times a pixel's value held most of the
//! image's squared error, and `N x MSE` over the frame was 2,366 at 4 spp but 5,302 at
//! 16 and 5,196 at 64: the rare paths appeared only once enough samples were drawn, so
//! the error did not fall as `1/sqrt(N)` in any run one could afford.
//!
//! Regularisation (Kaplanyan and Dachsbacher, "Path Space Regularization for Holistic
//! and Robust Light Transport", Eurographics 2013) trades those paths for a small bias:
//! it widens the smooth lobes that only such paths reach. The form used here is the
//! one production path tracers ship (Cycles' "Filter Glossy" blurs lobes by the
//! smallest pdf of the path so far; Weier et al., "Optimised Path Space
//! Regularisation", EGSR 2021, survey the variants):
//!
//! - each BSDF sample's density `p` (per steradian) is turned into the GGX `alpha`
//!   whose reflected lobe has that peak density at normal incidence. The reflected
//!   direction's density is `D(h) (n.h) / (4 v.h)`, which at the peak of an isotropic
//!   GGX (`D = 1 / (pi alpha^2)`, `h = n = v`) is `1 / (4 pi alpha^2)`, so
//!   `alpha_eq(p) = 1 / sqrt(4 pi p)` (a cosine-weighted diffuse sample, `p <= 1/pi`,
//!   gives `alpha_eq >= 0.5`; a mirror's huge density gives ~0);
//! - the path's blur is the largest `alpha_eq` of its samples so far, times
//!   [`BLUR_SCALE`], at most [`MAX_BLUR`];
//! - at every later vertex, each GGX lobe (base specular and transmission, clear coat)
//!   whose `alpha` is smaller is widened to the path's blur; the primary hit, which
//!   the camera reaches directly, is never changed, nor are paths through smooth
//!   surfaces only (their blur stays ~0), so mirrors and glass still show sharp
//!   reflections and refractions of the scene.
//!
//! Measured (`scripts/convergence.sh`: DamagedHelmet under sunrise.exr, 192 px, a
//! 4096-spp reference, 4 seeds): `N x MSE` 2,351 / 2,668 / 1,862 at 4 / 16 / 64 spp
//! (was 2,366 / 5,302 / 5,196), so the 4 -> 64 spp error ratio is 4.37 (2.66 before);
//! the regularised reference differs from the plain one by an RMSE of 0.0075 and its
//! mean by -0.2%, a quarter of the 64-spp images' error.
//!
//! The bias: caustics are blurred. A widened lobe is still a normalised GGX, but a
//! rough single-scattering lobe reflects less than a mirror and spreads the rest: in
//! the extreme case of `render_tests` (a diffuse floor under a perfect mirror sphere)
//! the floor receives 10% less light. `--no-regularize` turns it off.

use crate::shading::SurfaceParams;

/// Scale of the path's blur: 1 widens a later lobe exactly to the equivalent alpha of
/// the roughest sample before it (Cycles' default "Filter Glossy" is likewise 1).
pub const BLUR_SCALE: f32 = 1.0;

/// Most a lobe is widened to: GGX alpha 0.25 (perceptual roughness 0.5). The fireflies
/// come from narrow lobes (polished metal, glass, alpha ~0.01-0.05: a peak density
/// 25-600 times that of alpha 0.25), so widening them that far removes them; lobes
/// already that rough are left alone, because the glTF lobe is single-scattering and
/// loses energy as it widens (a white rough metal keeps ~0.88 of the light at alpha
/// 0.25, ~0.65 at alpha 1): with a cap of 0.5, two rough (alpha 0.25) thin walls in a
/// row kept 0.68 of a white furnace instead of 0.77. Cycles caps its blur at 0.5, but
/// its default GGX is multiple-scattering and loses nothing when widened.
pub const MAX_BLUR: f32 = 0.25;

/// The GGX `alpha` whose reflected lobe peaks at density `pdf` (per steradian) at
/// normal incidence: `1 / sqrt(4 pi pdf)`, at most 1 (0 for an infinite or non-positive
/// density, i.e. no blur).
pub fn equivalent_alpha(pdf: f32) -> f32 {
    if pdf.is_nan() || pdf <= 0.0 || pdf.is_infinite() {
        return 0.0;
    }
    (1.0 / (4.0 * std::f32::consts::PI * pdf).sqrt()).min(1.0)
}

/// The path's blur after one more BSDF sample of density `pdf` (at most [`MAX_BLUR`]).
pub fn accumulate(blur: f32, pdf: f32) -> f32 {
    blur.max(BLUR_SCALE * equivalent_alpha(pdf)).min(MAX_BLUR)
}

/// Widens the GGX lobes of `params` to at least `alpha` (perceptual roughness is
/// `sqrt(alpha)`): the base lobe (which the transmission lobe shares) and the clear
/// coat. Sheen's Charlie lobe is already as wide as a lobe gets and is left alone.
pub fn widen(params: &mut SurfaceParams, alpha: f32) {
    if alpha <= 0.0 {
        return;
    }
    let r = alpha.min(1.0).sqrt();
    params.roughness = params.roughness.max(r);
    params.clearcoat_roughness = params.clearcoat_roughness.max(r);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shading::bsdf_sample::ggx_pdf;
    use glam::Vec3;

    #[test]
    fn equivalent_alpha_inverts_the_ggx_peak_density() {
        // The GGX reflection pdf at its peak (l = v = n) for a few alphas: the
        // equivalent alpha of that density is the alpha itself.
        for alpha in [0.01f32, 0.05, 0.2, 0.5, 0.9] {
            let p = ggx_pdf(alpha, Vec3::Z, Vec3::Z, Vec3::Z);
            let got = equivalent_alpha(p);
            assert!((got - alpha).abs() < 1e-3 * alpha.max(0.1), "alpha {alpha}: {got}");
        }
        // A cosine-weighted diffuse sample at the normal (pdf 1/pi) is alpha 1/2.
        assert!((equivalent_alpha(std::f32::consts::FRAC_1_PI) - 0.5).abs() < 1e-6);
        assert_eq!(equivalent_alpha(0.0), 0.0);
        assert_eq!(equivalent_alpha(f32::INFINITY), 0.0);
        assert_eq!(equivalent_alpha(f32::NAN), 0.0);
        assert_eq!(equivalent_alpha(1e-9), 1.0);
    }

    #[test]
    fn blur_keeps_the_roughest_sample_and_widens_only_narrower_lobes() {
        let mut blur = 0.0;
        blur = accumulate(blur, 1e6); // a near-mirror: ~no blur
        assert!(blur < 1e-3);
        // A sample of a GGX lobe of alpha 0.1 at its peak gives blur 0.1.
        blur = accumulate(blur, ggx_pdf(0.1, Vec3::Z, Vec3::Z, Vec3::Z));
        assert!((blur - 0.1).abs() < 1e-3, "{blur}");
        blur = accumulate(blur, 1e6); // a later mirror does not sharpen the path
        assert!((blur - 0.1).abs() < 1e-3);
        // A diffuse sample (equivalent alpha 0.5) is capped.
        blur = accumulate(blur, std::f32::consts::FRAC_1_PI);
        assert_eq!(blur, MAX_BLUR);
        let mut p = SurfaceParams {
            clearcoat_roughness: 0.9,
            ..SurfaceParams::test_surface(glam::Vec4::ONE, 0.0, 0.1)
        };
        widen(&mut p, blur);
        assert!((p.roughness - MAX_BLUR.sqrt()).abs() < 1e-6);
        assert_eq!(p.clearcoat_roughness, 0.9);
        let before = p;
        widen(&mut p, 0.0);
        assert_eq!(p, before);
    }
}
