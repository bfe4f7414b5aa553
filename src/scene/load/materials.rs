//! Materials (spec 3.9): metallic-roughness factors and textures, normal, occlusion
//! and emissive maps, alpha mode and the extensions KHR_materials_emissive_strength
//! and KHR_texture_transform. The latter is read from the extension JSON on
//! normal and occlusion textures, which the `gltf` crate does not expose.

use super::error::{Diag, SceneError};
use super::material_extensions;
use crate::scene::{AlphaMode, Material, TextureRef, UvTransform};
use crate::texture::ColorSpace;
use glam::{Vec2, Vec3, Vec4};
use gltf::json::validation::Checked;
use gltf::json::{material, Root};
use serde_json::Value;
use std::collections::HashMap;

/// A distinct decoded texture: one image with one sampler in one colour space. Two
/// glTF textures naming the same image and sampler share it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct TextureKey {
    /// `images[image]`.
    pub image: usize,
    /// `samplers[sampler]`, `None` for the default sampler.
    pub sampler: Option<usize>,
    /// Whether the slot is sRGB-encoded (base colour, emissive).
    pub srgb: bool,
}

impl TextureKey {
    /// The colour space of the key.
    pub fn color_space(self) -> ColorSpace {
        if self.srgb {
            ColorSpace::Srgb
        } else {
            ColorSpace::Linear
        }
    }
}

/// Every texture the materials need, in order of first use.
#[derive(Default)]
pub(crate) struct TextureTable {
    /// Distinct keys; a draft [`TextureRef::texture`] indexes this list.
    pub keys: Vec<TextureKey>,
    by_key: HashMap<TextureKey, usize>,
}

impl TextureTable {
    fn intern(&mut self, key: TextureKey) -> usize {
        *self.by_key.entry(key).or_insert_with(|| {
            self.keys.push(key);
            self.keys.len() - 1
        })
    }
}

/// `v[key]` as a finite number (`default` when absent).
pub(super) fn number(
    v: &Value,
    key: &str,
    default: f32,
    path: &str,
    diag: &Diag,
) -> Result<f32, SceneError> {
    match v.get(key) {
        None => Ok(default),
        Some(x) => x
            .as_f64()
            .map(|f| f as f32)
            .filter(|f| f.is_finite())
            .ok_or_else(|| diag.json(format!("{path}.{key}"), "must be a finite number")),
    }
}

/// `v[key]` as an array of `N` finite numbers (`default` when absent).
pub(super) fn numbers<const N: usize>(
    v: &Value,
    key: &str,
    default: [f32; N],
    path: &str,
    diag: &Diag,
) -> Result<[f32; N], SceneError> {
    let Some(x) = v.get(key) else { return Ok(default) };
    let bad =
        || diag.json(format!("{path}.{key}"), format!("must be an array of {N} finite numbers"));
    let a = x.as_array().filter(|a| a.len() == N).ok_or_else(bad)?;
    let mut out = [0.0; N];
    for (o, e) in out.iter_mut().zip(a) {
        *o = e.as_f64().map(|f| f as f32).filter(|f| f.is_finite()).ok_or_else(bad)?;
    }
    Ok(out)
}

/// Reads a `KHR_texture_transform` object (offset, rotation, scale, texCoord).
fn parse_transform(
    v: &Value,
    path: &str,
    diag: &Diag,
) -> Result<(UvTransform, Option<usize>), SceneError> {
    let offset = Vec2::from(numbers(v, "offset", [0.0; 2], path, diag)?);
    let scale = Vec2::from(numbers(v, "scale", [1.0; 2], path, diag)?);
    let rotation = number(v, "rotation", 0.0, path, diag)?;
    let tex_coord = match v.get("texCoord") {
        None => None,
        Some(x) => Some(x.as_u64().ok_or_else(|| {
            diag.json(format!("{path}.texCoord"), "must be a non-negative integer")
        })? as usize),
    };
    Ok((UvTransform::from_offset_rotation_scale(offset, rotation, scale), tex_coord))
}

/// One texture slot of a material as written in the file.
pub(super) struct Slot<'a> {
    /// `textures[index]`.
    pub index: usize,
    /// `texCoord`.
    pub tex_coord: u32,
    /// The `KHR_texture_transform` object, when present.
    pub transform: Option<&'a Value>,
    /// Whether the slot holds sRGB-encoded colour.
    pub srgb: bool,
    /// JSON path of the `textureInfo`.
    pub path: String,
}

/// Resolves one texture reference of a material to a draft [`TextureRef`] whose
/// `texture` indexes `table.keys`.
pub(super) fn texture_ref(
    root: &Root,
    slot: Slot<'_>,
    table: &mut TextureTable,
    diag: &mut Diag,
) -> Result<Option<TextureRef>, SceneError> {
    let Slot { index, tex_coord, transform: transform_json, srgb, path } = slot;
    let texture = root.textures.get(index).ok_or_else(|| {
        diag.json(
            format!("{path}.index"),
            format!("texture {index} does not exist ({} textures)", root.textures.len()),
        )
    })?;
    // KHR_texture_basisu: the KTX2 image replaces `source` (which, when present, is a
    // fallback for clients without the extension).
    let basisu = texture.extensions.as_ref().and_then(|e| e.others.get("KHR_texture_basisu"));
    let (image, source_path) = match basisu {
        Some(ext) => {
            let at = format!("textures[{index}].extensions.KHR_texture_basisu.source");
            let image = ext
                .get("source")
                .and_then(Value::as_u64)
                .ok_or_else(|| diag.json(&at, "missing or not an image index"))?;
            (usize::try_from(image).unwrap_or(usize::MAX), at)
        }
        None => (texture.source.value(), format!("textures[{index}].source")),
    };
    if basisu.is_none() && image == u32::MAX as usize {
        return Err(diag.json(
            format!("textures[{index}]"),
            "texture has no PNG, JPEG or KTX2 (KHR_texture_basisu) source image (WebP, AVIF and DDS textures are not supported)",
        ));
    }
    if image >= root.images.len() {
        return Err(diag.json(
            source_path,
            format!("image {image} does not exist ({} images)", root.images.len()),
        ));
    }
    let sampler = texture.sampler.map(|s| s.value());
    if let Some(s) = sampler.filter(|&s| s >= root.samplers.len()) {
        return Err(diag.json(
            format!("textures[{index}].sampler"),
            format!("sampler {s} does not exist ({} samplers)", root.samplers.len()),
        ));
    }
    let (transform, set_override) = match transform_json {
        Some(v) => parse_transform(v, &format!("{path}.extensions.KHR_texture_transform"), diag)?,
        None => (UvTransform::default(), None),
    };
    let set = set_override.unwrap_or(tex_coord as usize);
    if set > 1 {
        diag.warn(format!(
            "{path} reads TEXCOORD_{set}; only TEXCOORD_0 and TEXCOORD_1 are loaded, so the texture is ignored"
        ))?;
        return Ok(None);
    }
    let key = table.intern(TextureKey { image, sampler, srgb });
    Ok(Some(TextureRef { texture: key, tex_coord: set, transform }))
}

/// `KHR_texture_transform` of a `textureInfo`, as JSON.
fn info_transform(info: &gltf::json::texture::Info) -> Option<Value> {
    let t = info.extensions.as_ref()?.texture_transform.as_ref()?;
    let mut obj = serde_json::json!({
        "offset": t.offset.0,
        "rotation": t.rotation.0,
        "scale": t.scale.0,
    });
    if let (Some(tc), Some(map)) = (t.tex_coord, obj.as_object_mut()) {
        map.insert("texCoord".into(), tc.into());
    }
    Some(obj)
}

/// Parses every material into drafts whose texture references index the returned
/// table's keys (resolved to scene textures once images are decoded).
pub(crate) fn parse(
    root: &Root,
    diag: &mut Diag,
) -> Result<(Vec<Material>, TextureTable), SceneError> {
    let mut table = TextureTable::default();
    let mut out = Vec::with_capacity(root.materials.len());
    for (i, m) in root.materials.iter().enumerate() {
        let path = format!("materials[{i}]");
        let pbr = &m.pbr_metallic_roughness;
        let mut info =
            |info: &Option<gltf::json::texture::Info>, srgb: bool, slot: &str, diag: &mut Diag| {
                match info {
                    None => Ok(None),
                    Some(t) => {
                        let transform = info_transform(t);
                        let slot = Slot {
                            index: t.index.value(),
                            tex_coord: t.tex_coord,
                            transform: transform.as_ref(),
                            srgb,
                            path: format!("{path}.{slot}"),
                        };
                        texture_ref(root, slot, &mut table, diag)
                    }
                }
            };
        let base_color_texture =
            info(&pbr.base_color_texture, true, "pbrMetallicRoughness.baseColorTexture", diag)?;
        let metallic_roughness_texture = info(
            &pbr.metallic_roughness_texture,
            false,
            "pbrMetallicRoughness.metallicRoughnessTexture",
            diag,
        )?;
        let emissive_texture = info(&m.emissive_texture, true, "emissiveTexture", diag)?;
        let (normal_texture, normal_scale) = match &m.normal_texture {
            None => (None, 1.0),
            Some(n) => {
                let json =
                    n.extensions.as_ref().and_then(|e| e.others.get("KHR_texture_transform"));
                let slot = Slot {
                    index: n.index.value(),
                    tex_coord: n.tex_coord,
                    transform: json,
                    srgb: false,
                    path: format!("{path}.normalTexture"),
                };
                let r = texture_ref(root, slot, &mut table, diag)?;
                (r, n.scale)
            }
        };
        let (occlusion_texture, occlusion_strength) = match &m.occlusion_texture {
            None => (None, 1.0),
            Some(o) => {
                let json =
                    o.extensions.as_ref().and_then(|e| e.others.get("KHR_texture_transform"));
                let slot = Slot {
                    index: o.index.value(),
                    tex_coord: o.tex_coord,
                    transform: json,
                    srgb: false,
                    path: format!("{path}.occlusionTexture"),
                };
                let r = texture_ref(root, slot, &mut table, diag)?;
                (r, o.strength.0)
            }
        };
        let alpha_mode = match m.alpha_mode {
            Checked::Valid(material::AlphaMode::Opaque) => AlphaMode::Opaque,
            Checked::Valid(material::AlphaMode::Mask) => AlphaMode::Mask,
            Checked::Valid(material::AlphaMode::Blend) => AlphaMode::Blend,
            Checked::Invalid => {
                return Err(diag.json(format!("{path}.alphaMode"), "must be OPAQUE, MASK or BLEND"))
            }
        };
        let emissive_strength = m
            .extensions
            .as_ref()
            .and_then(|e| e.emissive_strength.as_ref())
            .map_or(1.0, |s| s.emissive_strength.0);
        let material = Material {
            name: m.name.clone().unwrap_or_else(|| format!("materials[{i}]")),
            base_color_factor: Vec4::from_array(pbr.base_color_factor.0),
            base_color_texture,
            metallic_factor: pbr.metallic_factor.0,
            roughness_factor: pbr.roughness_factor.0,
            metallic_roughness_texture,
            normal_texture,
            normal_scale,
            occlusion_texture,
            occlusion_strength,
            emissive_factor: Vec3::from_array(m.emissive_factor.0),
            emissive_strength,
            emissive_texture,
            alpha_mode,
            alpha_cutoff: m.alpha_cutoff.map_or(0.5, |c| c.0),
            double_sided: m.double_sided,
            ..Material::default()
        };
        let mut material = material;
        let json_ext = m.extensions.as_ref().map(|e| &e.others);
        let ior = m.extensions.as_ref().and_then(|e| e.ior.as_ref()).map(|i| i.ior.0);
        let mut slot_ref =
            |slot: Slot<'_>, diag: &mut Diag| texture_ref(root, slot, &mut table, diag);
        material_extensions::apply(&mut material, json_ext, ior, &path, &mut slot_ref, diag)?;
        let factors = [
            material.base_color_factor.to_array().to_vec(),
            vec![material.metallic_factor, material.roughness_factor, material.normal_scale],
            vec![material.occlusion_strength, material.emissive_strength, material.alpha_cutoff],
            material.emissive_factor.to_array().to_vec(),
        ];
        if factors.iter().flatten().any(|f| !f.is_finite()) {
            return Err(diag.json(path, "a material factor is NaN or infinite"));
        }
        out.push(material);
    }
    Ok((out, table))
}

/// Points every draft texture reference at its scene texture; references whose
/// texture could not be loaded (`None` in `resolved`) are removed, so the slot falls
/// back to its factor.
pub(crate) fn resolve(materials: &mut [Material], resolved: &[Option<usize>]) {
    let fix = |slot: &mut Option<TextureRef>| {
        if let Some(r) = slot {
            match resolved.get(r.texture).copied().flatten() {
                Some(t) => r.texture = t,
                None => *slot = None,
            }
        }
    };
    for m in materials {
        m.texture_slots_mut().for_each(&fix);
    }
}
