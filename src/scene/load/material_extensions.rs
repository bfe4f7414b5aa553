//! Material extensions read from a material's `extensions` JSON:
//! `KHR_materials_unlit`, `KHR_materials_ior`, `KHR_materials_specular` and
//! `KHR_materials_pbrSpecularGlossiness` (whose diffuse texture takes the base colour
//! slot; the conversion to metallic-roughness happens per point in
//! `shading::spec_gloss`), `KHR_materials_clearcoat` and `KHR_materials_sheen` (their
//! layers are evaluated in `shading::clearcoat` and `shading::sheen`),
//! `KHR_materials_transmission` and `KHR_materials_volume` (`shading::transmission`).

use super::error::{Diag, SceneError};
use super::materials::{number, numbers, Slot};
use crate::scene::{
    Clearcoat, Material, Sheen, SpecularGlossiness, TextureRef, Transmission, Volume,
};
use glam::{Vec3, Vec4};
use serde_json::{Map, Value};

type SlotFn<'f> = dyn FnMut(Slot<'_>, &mut Diag) -> Result<Option<TextureRef>, SceneError> + 'f;

/// The `textureInfo` at `v[key]`, resolved through `slot_ref`.
fn texture(
    v: &Value,
    key: &str,
    srgb: bool,
    path: &str,
    slot_ref: &mut SlotFn<'_>,
    diag: &mut Diag,
) -> Result<Option<TextureRef>, SceneError> {
    let Some(info) = v.get(key) else { return Ok(None) };
    let here = format!("{path}.{key}");
    let index = info
        .get("index")
        .and_then(Value::as_u64)
        .ok_or_else(|| diag.json(format!("{here}.index"), "must be a texture index"))?;
    let tex_coord = match info.get("texCoord") {
        None => 0,
        Some(t) => t.as_u64().filter(|&t| t <= u32::MAX as u64).ok_or_else(|| {
            diag.json(format!("{here}.texCoord"), "must be a non-negative integer")
        })? as u32,
    };
    let transform = info.get("extensions").and_then(|e| e.get("KHR_texture_transform"));
    slot_ref(Slot { index: index as usize, tex_coord, transform, srgb, path: here }, diag)
}

/// Reads the supported material extensions of `materials[..]` at `path` into
/// `material`. `ior` is the `gltf` crate's parsed `KHR_materials_ior`.
pub(super) fn apply(
    material: &mut Material,
    extensions: Option<&Map<String, Value>>,
    ior: Option<f32>,
    path: &str,
    slot_ref: &mut SlotFn<'_>,
    diag: &mut Diag,
) -> Result<(), SceneError> {
    if let Some(ior) = ior {
        // Spec: ior >= 1, or exactly 0 (the limit of an infinitely large ior, F0 = 1).
        if !(ior == 0.0 || (ior.is_finite() && ior >= 1.0)) {
            return Err(diag.json(
                format!("{path}.extensions.KHR_materials_ior.ior"),
                format!("{ior} is not >= 1 (or 0)"),
            ));
        }
        material.ior = ior;
    }
    let Some(ext) = extensions else { return Ok(()) };
    if ext.contains_key("KHR_materials_unlit") {
        material.unlit = true;
    }
    if let Some(v) = ext.get("KHR_materials_specular") {
        let p = format!("{path}.extensions.KHR_materials_specular");
        material.specular.factor = number(v, "specularFactor", 1.0, &p, diag)?;
        material.specular.texture = texture(v, "specularTexture", false, &p, slot_ref, diag)?;
        material.specular.color_factor =
            Vec3::from_array(numbers(v, "specularColorFactor", [1.0; 3], &p, diag)?);
        material.specular.color_texture =
            texture(v, "specularColorTexture", true, &p, slot_ref, diag)?;
    }
    if let Some(v) = ext.get("KHR_materials_pbrSpecularGlossiness") {
        let p = format!("{path}.extensions.KHR_materials_pbrSpecularGlossiness");
        let diffuse_factor = Vec4::from_array(numbers(v, "diffuseFactor", [1.0; 4], &p, diag)?);
        let specular_factor = Vec3::from_array(numbers(v, "specularFactor", [1.0; 3], &p, diag)?);
        let glossiness_factor = number(v, "glossinessFactor", 1.0, &p, diag)?;
        // The diffuse texture is sRGB colour with alpha, like a base colour texture.
        material.base_color_texture = texture(v, "diffuseTexture", true, &p, slot_ref, diag)?;
        material.base_color_factor = diffuse_factor;
        let texture = texture(v, "specularGlossinessTexture", true, &p, slot_ref, diag)?;
        material.specular_glossiness = Some(SpecularGlossiness {
            diffuse_factor,
            specular_factor,
            glossiness_factor,
            texture,
        });
        // The metallic-roughness inputs are derived; the file's are not used.
        material.metallic_roughness_texture = None;
    }
    if let Some(v) = ext.get("KHR_materials_clearcoat") {
        let p = format!("{path}.extensions.KHR_materials_clearcoat");
        let factor = number(v, "clearcoatFactor", 0.0, &p, diag)?;
        let normal_scale = match v.get("clearcoatNormalTexture") {
            Some(info) => number(info, "scale", 1.0, &format!("{p}.clearcoatNormalTexture"), diag)?,
            None => 1.0,
        };
        let coat = Clearcoat {
            factor,
            texture: texture(v, "clearcoatTexture", false, &p, slot_ref, diag)?,
            roughness_factor: number(v, "clearcoatRoughnessFactor", 0.0, &p, diag)?,
            roughness_texture: texture(v, "clearcoatRoughnessTexture", false, &p, slot_ref, diag)?,
            normal_texture: texture(v, "clearcoatNormalTexture", false, &p, slot_ref, diag)?,
            normal_scale,
        };
        // Spec: "If clearcoatFactor is zero, the whole clearcoat layer is disabled."
        material.clearcoat = (factor > 0.0).then_some(coat);
    }
    if let Some(v) = ext.get("KHR_materials_sheen") {
        let p = format!("{path}.extensions.KHR_materials_sheen");
        let color_factor = Vec3::from_array(numbers(v, "sheenColorFactor", [0.0; 3], &p, diag)?);
        let sheen = Sheen {
            color_factor,
            // The sheen colour texture is sRGB-encoded, its roughness (A) linear.
            color_texture: texture(v, "sheenColorTexture", true, &p, slot_ref, diag)?,
            roughness_factor: number(v, "sheenRoughnessFactor", 0.0, &p, diag)?,
            roughness_texture: texture(v, "sheenRoughnessTexture", false, &p, slot_ref, diag)?,
        };
        // Spec: "If sheenColorFactor is zero, the whole sheen layer is disabled."
        material.sheen = (color_factor.max_element() > 0.0).then_some(sheen);
    }
    if let Some(v) = ext.get("KHR_materials_transmission") {
        let p = format!("{path}.extensions.KHR_materials_transmission");
        let factor = number(v, "transmissionFactor", 0.0, &p, diag)?;
        let texture = texture(v, "transmissionTexture", false, &p, slot_ref, diag)?;
        // The texture's R multiplies the factor: a zero factor transmits nothing.
        material.transmission = (factor > 0.0).then_some(Transmission { factor, texture });
    }
    if let Some(v) = ext.get("KHR_materials_volume") {
        let p = format!("{path}.extensions.KHR_materials_volume");
        let thickness_factor = number(v, "thicknessFactor", 0.0, &p, diag)?;
        let attenuation_distance = number(v, "attenuationDistance", f32::INFINITY, &p, diag)?;
        if attenuation_distance <= 0.0 {
            return Err(diag.json(
                format!("{p}.attenuationDistance"),
                format!("{attenuation_distance} is not > 0"),
            ));
        }
        let volume = Volume {
            thickness_factor,
            attenuation_color: Vec3::from_array(numbers(
                v,
                "attenuationColor",
                [1.0; 3],
                &p,
                diag,
            )?),
            attenuation_distance,
        };
        // Spec: "If the value is 0 the material is thin-walled."
        material.volume = (thickness_factor > 0.0).then_some(volume);
    }
    Ok(())
}
