//! A glTF material at one point: factors x vertex colour x filtered textures
//! (glTF 2.0 specification, section 3.9).

use super::dielectric::f0_from_ior;
use super::spec_gloss::to_metallic_roughness;
use crate::scene::{Material, TextureRef};
use glam::{Vec3, Vec4};

/// The shading inputs of one point after every texture lookup.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceParams {
    /// Linear base colour and alpha: factor x COLOR_0 x texture.
    pub base_color: Vec4,
    /// Metalness: factor x texture B.
    pub metallic: f32,
    /// Perceptual roughness: factor x texture G.
    pub roughness: f32,
    /// Tangent-space normal from the normal map, already scaled by `normalTexture.scale`
    /// (`(2t - 1) * (scale, scale, 1)`, spec 3.9.3), not normalised; `None` without a map.
    pub normal_ts: Option<Vec3>,
    /// Ambient occlusion, `1 + strength * (texture R - 1)` (spec 3.9.3); 1 without a map.
    pub occlusion: f32,
    /// Emitted radiance: factor x strength x texture.
    pub emissive: Vec3,
    /// `KHR_materials_unlit`: the base colour is the radiance, no lighting.
    pub unlit: bool,
    /// Dielectric normal-incidence reflectance from `KHR_materials_ior` and the
    /// `KHR_materials_specular` colour (`min(f0(ior) * colour, 1)`; 0.04 by default).
    pub dielectric_f0: Vec3,
    /// `KHR_materials_specular` strength (factor x texture A; 1 by default).
    pub specular_weight: f32,
    /// `KHR_materials_clearcoat` strength: factor x texture R (0 without a coat).
    pub clearcoat: f32,
    /// Coat perceptual roughness: factor x texture G.
    pub clearcoat_roughness: f32,
    /// Tangent-space coat normal from `clearcoatNormalTexture`, scaled like
    /// `normal_ts`; `None` without one (the coat then keeps the unmapped normal).
    pub clearcoat_normal_ts: Option<Vec3>,
    /// `KHR_materials_sheen` colour: factor x texture RGB (black without sheen).
    pub sheen_color: Vec3,
    /// Sheen roughness: factor x texture A.
    pub sheen_roughness: f32,
    /// `KHR_materials_transmission`: factor x texture R (0 without transmission).
    pub transmission: f32,
    /// Whether the surface bounds a `KHR_materials_volume` (`thicknessFactor` > 0):
    /// refractive; false is thin-walled (also without the extension). Decided per
    /// material, not per texel: a ray tracer measures the distance travelled inside,
    /// so `thicknessTexture` (a rasterizer's stand-in for it) is not read, and a mesh
    /// is never partly thin.
    pub volume: bool,
    /// `KHR_materials_ior` index of refraction (1.5 by default), used by refraction.
    pub ior: f32,
    /// The volume's extinction coefficient per unit length
    /// ([`crate::scene::Volume::sigma_t`]; 0 without attenuation).
    pub sigma_t: Vec3,
}

#[cfg(test)]
impl SurfaceParams {
    /// A test surface: the given base colour, metalness and roughness, glTF's defaults
    /// for the rest (no maps, no emission, IOR 1.5, full specular, no layers).
    pub(crate) fn test_surface(base_color: Vec4, metallic: f32, roughness: f32) -> Self {
        Self {
            base_color,
            metallic,
            roughness,
            normal_ts: None,
            occlusion: 1.0,
            emissive: Vec3::ZERO,
            unlit: false,
            dielectric_f0: Vec3::splat(0.04),
            specular_weight: 1.0,
            clearcoat: 0.0,
            clearcoat_roughness: 0.0,
            clearcoat_normal_ts: None,
            sheen_color: Vec3::ZERO,
            sheen_roughness: 0.0,
            transmission: 0.0,
            volume: false,
            ior: 1.5,
            sigma_t: Vec3::ZERO,
        }
    }
}

/// Evaluates `material` with vertex colour `vertex_color`; `sample` returns a texture's
/// filtered value (footprint already chosen for its UV set and transform), or `None`
/// when it cannot be read (the mesh lacks the UV set), in which case the texture is
/// ignored.
pub fn evaluate(
    material: &Material,
    vertex_color: Vec4,
    mut sample: impl FnMut(&TextureRef) -> Option<Vec4>,
) -> SurfaceParams {
    let mut look = |t: &Option<TextureRef>| t.as_ref().and_then(&mut sample);
    let mut base_color = material.base_color_factor * vertex_color;
    if let Some(t) = look(&material.base_color_texture) {
        base_color *= t;
    }
    let mut metallic = material.metallic_factor;
    let mut roughness = material.roughness_factor;
    if let Some(t) = look(&material.metallic_roughness_texture) {
        roughness *= t.y;
        metallic *= t.z;
    }
    let normal_ts = look(&material.normal_texture).map(|t| {
        let s = material.normal_scale;
        (t.truncate() * 2.0 - Vec3::ONE) * Vec3::new(s, s, 1.0)
    });
    let occlusion = look(&material.occlusion_texture)
        .map_or(1.0, |t| 1.0 + material.occlusion_strength * (t.x - 1.0));
    let mut emissive = material.emissive_factor * material.emissive_strength;
    if emissive != Vec3::ZERO {
        if let Some(t) = look(&material.emissive_texture) {
            emissive *= t.truncate();
        }
    }
    let spec = &material.specular;
    let mut specular_weight = spec.factor;
    if let Some(t) = look(&spec.texture) {
        specular_weight *= t.w;
    }
    let mut specular_color = spec.color_factor;
    if let Some(t) = look(&spec.color_texture) {
        specular_color *= t.truncate();
    }
    let dielectric_f0 = (specular_color * f0_from_ior(material.ior)).min(Vec3::ONE);
    if let Some(sg) = &material.specular_glossiness {
        // The diffuse colour is in the base colour slot (factor x texture x COLOR_0).
        let mut specular = sg.specular_factor;
        let mut glossiness = sg.glossiness_factor;
        if let Some(t) = look(&sg.texture) {
            specular *= t.truncate();
            glossiness *= t.w;
        }
        let (base, m, r) = to_metallic_roughness(base_color.truncate(), specular, glossiness);
        base_color = base.extend(base_color.w);
        metallic = m;
        roughness = r;
    }
    let (mut clearcoat, mut clearcoat_roughness, mut clearcoat_normal_ts) = (0.0, 0.0, None);
    if let Some(c) = &material.clearcoat {
        // KHR_materials_clearcoat: clearcoat = factor x R, roughness = factor x G.
        clearcoat = c.factor * look(&c.texture).map_or(1.0, |t| t.x);
        clearcoat_roughness = c.roughness_factor * look(&c.roughness_texture).map_or(1.0, |t| t.y);
        clearcoat_normal_ts = look(&c.normal_texture).map(|t| {
            let s = c.normal_scale;
            (t.truncate() * 2.0 - Vec3::ONE) * Vec3::new(s, s, 1.0)
        });
    }
    let (mut sheen_color, mut sheen_roughness) = (Vec3::ZERO, 0.0);
    if let Some(sh) = &material.sheen {
        // KHR_materials_sheen: colour = factor x RGB, roughness = factor x A.
        sheen_color = sh.color_factor * look(&sh.color_texture).map_or(Vec3::ONE, |t| t.truncate());
        sheen_roughness = sh.roughness_factor * look(&sh.roughness_texture).map_or(1.0, |t| t.w);
    }
    let (mut transmission, mut volume, mut sigma_t) = (0.0, false, Vec3::ZERO);
    if let Some(t) = &material.transmission {
        // KHR_materials_transmission: factor x R; KHR_materials_volume acts only
        // together with transmission.
        transmission = t.factor * look(&t.texture).map_or(1.0, |v| v.x);
        if let Some(v) = &material.volume {
            volume = true;
            sigma_t = v.sigma_t();
        }
    }
    SurfaceParams {
        base_color,
        metallic,
        roughness,
        normal_ts,
        occlusion,
        emissive,
        unlit: material.unlit,
        dielectric_f0,
        specular_weight,
        clearcoat,
        clearcoat_roughness,
        clearcoat_normal_ts,
        sheen_color,
        sheen_roughness,
        transmission,
        volume,
        ior: material.ior,
        sigma_t,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::UvTransform;

    fn tref(i: usize) -> Option<TextureRef> {
        Some(TextureRef { texture: i, tex_coord: 0, transform: UvTransform::default() })
    }

    #[test]
    fn factors_multiply_textures_and_vertex_colour() {
        let m = Material {
            base_color_factor: Vec4::new(0.5, 1.0, 1.0, 1.0),
            base_color_texture: tref(0),
            metallic_roughness_texture: tref(1),
            metallic_factor: 0.5,
            roughness_factor: 0.8,
            normal_texture: tref(2),
            normal_scale: 2.0,
            occlusion_texture: tref(3),
            occlusion_strength: 0.5,
            emissive_factor: Vec3::ONE,
            emissive_strength: 4.0,
            emissive_texture: tref(4),
            ..Material::default()
        };
        let texels = [
            Vec4::new(0.5, 0.25, 1.0, 0.5),
            Vec4::new(0.0, 0.5, 0.5, 1.0),
            Vec4::new(0.75, 0.5, 1.0, 1.0),
            Vec4::new(0.2, 0.0, 0.0, 1.0),
            Vec4::new(0.5, 0.0, 1.0, 1.0),
        ];
        let p = evaluate(&m, Vec4::new(1.0, 1.0, 0.5, 1.0), |t| Some(texels[t.texture]));
        assert_eq!(p.base_color, Vec4::new(0.25, 0.25, 0.5, 0.5));
        assert_eq!((p.metallic, p.roughness), (0.25, 0.4));
        assert_eq!(p.normal_ts, Some(Vec3::new(1.0, 0.0, 1.0)));
        assert!((p.occlusion - 0.6).abs() < 1e-6);
        assert_eq!(p.emissive, Vec3::new(2.0, 0.0, 4.0));
    }

    #[test]
    fn unreadable_textures_are_ignored() {
        let m = Material { base_color_texture: tref(0), ..Material::default() };
        let p = evaluate(&m, Vec4::ONE, |_| None);
        assert_eq!(p.base_color, Vec4::ONE);
        assert_eq!(p.normal_ts, None);
        assert_eq!(p.occlusion, 1.0);
    }
}
