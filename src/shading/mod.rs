//! glTF metallic-roughness shading, lights and shadow rays.
//!
//! [`material`] turns a glTF material plus filtered texture values into the shading
//! inputs of one point, [`normal_map`] applies tangent-space normal maps, [`brdf`] is
//! the BRDF of the glTF specification's appendix B and [`lights`] the
//! `KHR_lights_punctual` lights (or the default rig). The renderer combines them with
//! shadow rays. Material extensions: [`dielectric`] (`KHR_materials_ior`,
//! `KHR_materials_specular`), [`spec_gloss`] (`KHR_materials_pbrSpecularGlossiness`
//! converted to metallic-roughness); `KHR_materials_unlit` skips the BRDF.

pub mod brdf;
pub mod bsdf_sample;
pub mod dielectric;
pub mod lights;
pub mod material;
pub mod normal_map;
pub mod spec_gloss;
pub mod specular_aa;

pub use brdf::MetalRoughBrdf;
pub use lights::{incident, Incident, Lighting};
pub use material::{evaluate, SurfaceParams};
