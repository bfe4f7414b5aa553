//! The dielectric Fresnel inputs of `KHR_materials_ior` and `KHR_materials_specular`,
//! and the BRDF built from them.
//!
//! From the KHR_materials_specular specification ("Implementation"):
//! `dielectric_f0 = min(((ior - 1) / (ior + 1))^2 * specularColor, 1)`, and the
//! dielectric Fresnel term is scaled by the strength `specular`, so
//! `F_dielectric = specular * (f0 + (1 - f0) (1 - |V.H|)^5)`. Mixed with the metal
//! (`F0 = baseColor`, `F90 = 1`) by `metallic`, this is Schlick's form with
//! `F0 = lerp(specular * dielectric_f0, baseColor, metallic)` and
//! `F90 = lerp(specular, 1, metallic)`. Without either extension (`ior = 1.5`,
//! `specular = 1`, white colour) it is the core glTF BRDF (`F0 = 0.04`).

use super::brdf::MetalRoughBrdf;
use super::material::SurfaceParams;
use super::transmission::TransmissionLobe;
use glam::Vec3;

/// `((ior - 1) / (ior + 1))^2`: normal-incidence reflectance of a dielectric in air
/// (1 for `ior = 0`, the extension's "infinitely large ior").
pub fn f0_from_ior(ior: f32) -> f32 {
    let r = (ior - 1.0) / (ior + 1.0);
    r * r
}

impl MetalRoughBrdf {
    /// The BRDF of a shading point, with its dielectric F0 and specular strength.
    pub fn for_surface(p: &SurfaceParams) -> Self {
        let mut brdf = MetalRoughBrdf::new(p.base_color.truncate(), p.metallic, p.roughness);
        let metallic = p.metallic.clamp(0.0, 1.0);
        let base = p.base_color.truncate().max(Vec3::ZERO);
        let weight = p.specular_weight.clamp(0.0, 1.0);
        let f0 = (p.dielectric_f0 * weight).clamp(Vec3::ZERO, Vec3::ONE);
        brdf.f0 = f0.lerp(base, metallic);
        brdf.f90 = Vec3::splat(weight).lerp(Vec3::ONE, metallic);
        if p.transmission > 0.0 {
            // KHR_materials_transmission: mix(diffuse, specular_btdf * baseColor,
            // transmission) — the diffuse keeps 1 - transmission of its weight.
            let volume_ior = p.volume.then_some(p.ior);
            brdf.transmission = TransmissionLobe::new(p.transmission, metallic, base, volume_ior);
            if brdf.transmission.is_some() {
                brdf.c_diff *= 1.0 - p.transmission.clamp(0.0, 1.0);
            }
        }
        brdf
    }

    /// This point's BSDF seen from the inside of its volume (the viewer on the back
    /// face): the refraction's index ratio inverts. Unchanged without a refracting
    /// transmission lobe.
    pub fn seen_from_inside(mut self) -> Self {
        if let Some(t) = &mut self.transmission {
            *t = t.flipped();
        }
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec4;

    fn params(ior: f32, color: Vec3, weight: f32, metallic: f32) -> SurfaceParams {
        SurfaceParams {
            dielectric_f0: (color * f0_from_ior(ior)).min(Vec3::ONE),
            specular_weight: weight,
            ..SurfaceParams::test_surface(Vec4::new(0.8, 0.2, 0.1, 1.0), metallic, 0.5)
        }
    }

    #[test]
    fn defaults_give_the_core_brdf() {
        assert!((f0_from_ior(1.5) - 0.04).abs() < 1e-7);
        let p = params(1.5, Vec3::ONE, 1.0, 0.3);
        let core = MetalRoughBrdf::new(p.base_color.truncate(), 0.3, 0.5);
        let ext = MetalRoughBrdf::for_surface(&p);
        assert!((ext.f0 - core.f0).abs().max_element() < 1e-7);
        assert_eq!(ext.f90, Vec3::ONE);
    }

    #[test]
    fn ior_and_specular_change_f0_and_f90_as_the_spec_says() {
        // ior 1 reflects nothing at normal incidence; ior 2 gives (1/3)^2.
        assert_eq!(f0_from_ior(1.0), 0.0);
        assert!((f0_from_ior(2.0) - 1.0 / 9.0).abs() < 1e-7);
        assert_eq!(f0_from_ior(0.0), 1.0);
        let p = params(2.0, Vec3::new(1.0, 0.5, 0.0), 0.5, 0.0);
        let b = MetalRoughBrdf::for_surface(&p);
        let want = Vec3::new(1.0, 0.5, 0.0) * (1.0 / 9.0) * 0.5;
        assert!((b.f0 - want).abs().max_element() < 1e-7, "{}", b.f0);
        assert_eq!(b.f90, Vec3::splat(0.5));
        // A metal ignores both (F0 = base colour, F90 = 1).
        let m = MetalRoughBrdf::for_surface(&params(2.0, Vec3::ZERO, 0.0, 1.0));
        assert_eq!((m.f0, m.f90), (Vec3::new(0.8, 0.2, 0.1), Vec3::ONE));
    }
}
