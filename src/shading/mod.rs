//! glTF metallic-roughness shading, lights and shadow rays.
//!
//! [`material`] turns a glTF material plus filtered texture values into the shading
//! inputs of one point, [`normal_map`] applies tangent-space normal maps, [`brdf`] is
//! the BRDF of the glTF specification's appendix B and [`lights`] the
//! `KHR_lights_punctual` lights (or the default rig). The renderer combines them with
//! shadow rays. Material extensions: [`dielectric`] (`KHR_materials_ior`,
//! `KHR_materials_specular`), [`spec_gloss`] (`KHR_materials_pbrSpecularGlossiness`
//! converted to metallic-roughness), [`sheen`] (`KHR_materials_sheen`), [`clearcoat`]
//! (`KHR_materials_clearcoat`), composed over the base by [`layers`], [`transmission`]
//! (`KHR_materials_transmission`, thin-walled or refracting with `KHR_materials_volume`);
//! `KHR_materials_unlit` skips the BRDF.

pub mod albedo;
pub mod brdf;
pub mod bsdf_sample;
pub mod clearcoat;
pub mod dielectric;
pub mod layers;
pub mod lights;
pub mod material;
pub mod normal_map;
pub mod sheen;
pub mod spec_gloss;
pub mod specular_aa;
pub mod transmission;

pub use brdf::MetalRoughBrdf;
pub use lights::{incident, Incident, Lighting};
pub use material::{evaluate, SurfaceParams};

/// Test quadrature: the integral of `f(l)` over the upper hemisphere (`l.z > 0`, unit
/// `l`) by the midpoint rule, `m` steps in theta and `2m` in phi.
#[cfg(test)]
pub(crate) fn hemisphere_integral(m: usize, mut f: impl FnMut(glam::Vec3) -> f64) -> f64 {
    use std::f32::consts::PI;
    let (dt, dp) = (0.5 * PI / m as f32, PI / m as f32);
    let mut sum = 0.0;
    for i in 0..m {
        let (st, ct) = ((i as f32 + 0.5) * dt).sin_cos();
        for j in 0..2 * m {
            let (sp, cp) = ((j as f32 + 0.5) * dp).sin_cos();
            sum += f(glam::Vec3::new(st * cp, st * sp, ct)) * f64::from(st);
        }
    }
    sum * f64::from(dt * dp)
}
