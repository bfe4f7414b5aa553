//! `KHR_materials_clearcoat`: a specular coat over the material.
//!
//! From the extension ("Implementation", the normative layering and its simplified
//! form):
//! - `clearcoat_brdf = D(alpha_c) G(alpha_c) / (4 |V.Nc| |L.Nc|)`, the specular lobe of
//!   the glTF BRDF (appendix B: GGX `D`, height-correlated Smith visibility) with
//!   `alpha_c = clearcoatRoughness^2` about the coat's normal `Nc`, and no Fresnel of
//!   its own;
//! - `clearcoat_fresnel = 0.04 + (1 - 0.04) (1 - |V.Nc|)^5` (`fresnel_coat` at
//!   ior 1.5, taken at `V.Nc` rather than `V.H`, as the extension says, so the layering
//!   is energy conserving);
//! - `coated_material = mix(material, clearcoat_brdf, clearcoat * clearcoat_fresnel)`;
//! - `coated_emission = emission (1 - clearcoat * clearcoat_fresnel)`.
//!
//! `Nc` is the interpolated normal perturbed by `clearcoatNormalTexture`, or not
//! perturbed at all without one (the base's normal map does not apply to the coat).
//! The coat's cosine is taken about `Nc`, as its own lobe ([`MetalRoughBrdf::eval`]
//! folds `(L.Nc) / (L.N)` into its value so callers keep multiplying by `L.N`).
//!
//! [`MetalRoughBrdf::eval`]: super::MetalRoughBrdf::eval

use super::brdf::ggx_dv;
use glam::Vec3;

/// Normal-incidence reflectance of the coat, `((1 - 1.5) / (1 + 1.5))^2`.
pub const COAT_F0: f32 = 0.04;

/// Smallest `alpha` of the coat (as the base's: a finite, very sharp lobe at 0).
const MIN_ALPHA: f32 = 1e-3;

/// The clear coat of one shading point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClearcoatLobe {
    /// `clearcoat` = factor x texture R, in `[0, 1]`.
    pub weight: f32,
    /// Perceptual roughness `clearcoatRoughness` (factor x texture G).
    pub roughness: f32,
    /// `alpha_c = clearcoatRoughness^2`, at least `MIN_ALPHA`.
    pub alpha: f32,
    /// Unit coat normal `Nc` in world space, on the viewer's side.
    pub normal: Vec3,
}

impl ClearcoatLobe {
    /// The coat for `weight`, `roughness` and unit normal `normal`; `None` when the
    /// weight is 0 (the extension: the layer is disabled).
    pub fn new(weight: f32, roughness: f32, normal: Vec3) -> Option<Self> {
        let weight = if weight.is_nan() { 0.0 } else { weight.clamp(0.0, 1.0) };
        let roughness = if roughness.is_nan() { 0.0 } else { roughness.clamp(0.0, 1.0) };
        (weight > 0.0).then_some(Self {
            weight,
            roughness,
            alpha: (roughness * roughness).max(MIN_ALPHA),
            normal,
        })
    }

    /// `clearcoat * clearcoat_fresnel` for view `v`: the share of the coat in the mix.
    pub fn blend(&self, v: Vec3) -> f32 {
        let c = self.normal.dot(v).abs().min(1.0);
        self.weight * (COAT_F0 + (1.0 - COAT_F0) * (1.0 - c).powi(5))
    }

    /// `clearcoat_brdf(v, l)` (GGX `D` x visibility, no Fresnel); 0 below the coat.
    pub fn eval(&self, v: Vec3, l: Vec3) -> f32 {
        let (n_v, n_l) = (self.normal.dot(v), self.normal.dot(l));
        if n_v <= 0.0 || n_l <= 0.0 {
            return 0.0;
        }
        let h = (v + l).normalize_or_zero();
        ggx_dv(self.alpha, self.normal.dot(h).max(0.0), n_l, n_v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coat_fresnel_is_four_percent_head_on_and_one_at_grazing() {
        let c = ClearcoatLobe::new(1.0, 0.03, Vec3::Z).unwrap();
        assert!((c.blend(Vec3::Z) - 0.04).abs() < 1e-7);
        assert!((c.blend(Vec3::X) - 1.0).abs() < 1e-6);
        let half = ClearcoatLobe::new(0.5, 0.03, Vec3::Z).unwrap();
        assert!((half.blend(Vec3::Z) - 0.02).abs() < 1e-7);
        assert!(ClearcoatLobe::new(0.0, 0.5, Vec3::Z).is_none());
    }

    #[test]
    fn coat_lobe_integrates_to_at_most_one() {
        // The coat BRDF has no Fresnel: its albedo is 1 minus the single-scattering
        // GGX loss (about a tenth at alpha 0.25 seen at 37 degrees).
        let c = ClearcoatLobe::new(1.0, 0.5, Vec3::Z).unwrap();
        let v = Vec3::new(0.6, 0.0, 0.8);
        let e = crate::shading::hemisphere_integral(256, |l| f64::from(c.eval(v, l) * l.z));
        assert!(e > 0.85 && e <= 1.0 + 1e-3, "{e}");
    }
}
