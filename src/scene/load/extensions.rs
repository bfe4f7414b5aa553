//! What the loader does with each entry of `extensionsUsed`: every extension is
//! either implemented or named in one warning that says what is drawn instead, so a
//! file never renders differently from its author's intent without a message.

use super::error::{Diag, SceneError};
use crate::scene::{ExtensionSupport, ExtensionUse};
use gltf::json::Root;

/// Extensions whose meaning this loader implements, with what is done; any of them
/// may also be required.
pub(crate) const SUPPORTED: &[(&str, &str)] = &[
    ("KHR_mesh_quantization", "integer vertex attributes are decoded"),
    ("KHR_texture_transform", "UV offset, rotation, scale and texCoord override are applied"),
    ("KHR_materials_emissive_strength", "emissive colour is scaled by the strength"),
    ("KHR_lights_punctual", "directional, point and spot lights are used"),
    ("KHR_materials_unlit", "the base colour is drawn as it is, without lighting"),
    ("KHR_materials_ior", "the index of refraction sets the dielectric Fresnel reflectance F0"),
    (
        "KHR_materials_specular",
        "specular strength and colour scale the dielectric Fresnel term (F0 and F90)",
    ),
    (
        "KHR_materials_clearcoat",
        "a GGX coat (F0 0.04) with its own factor, roughness and normal map is layered over the material",
    ),
    (
        "KHR_materials_sheen",
        "a Charlie sheen layer (Estevez & Kulla 2017) with albedo scaling is layered over the base",
    ),
    (
        "KHR_materials_transmission",
        "a GGX transmission lobe (thin-walled, or refracting with KHR_materials_volume) replaces that share of the diffuse; traced by --integrator path, followed as a smooth ray by direct",
    ),
    (
        "KHR_materials_volume",
        "closed meshes refract by their ior (Walter et al. 2007) and absorb by Beer-Lambert over the distance travelled inside (thicknessTexture, a rasterizer's stand-in for that distance, is not read)",
    ),
    (
        "KHR_materials_pbrSpecularGlossiness",
        "converted to metallic-roughness per shading point (Khronos convert-between-workflows)",
    ),
    (
        "KHR_draco_mesh_compression",
        "compressed primitives are decoded (pure-Rust draco-core) and checked like plain accessors",
    ),
    (
        "KHR_texture_basisu",
        "KTX2 images (ETC1S or UASTC, optionally Zstandard) are transcoded (pure-Rust basisu) to RGBA8",
    ),
    (
        "EXT_mesh_gpu_instancing",
        "every instance's TRANSLATION/ROTATION/SCALE is applied (the mesh is stored once and traced through instances)",
    ),
];

/// What is drawn instead, for extensions that are known but not implemented.
fn ignored_note(name: &str) -> &'static str {
    match name {
        "KHR_materials_diffuse_transmission" => {
            "surfaces are rendered opaque (no light passes through them diffusely)"
        }
        "KHR_materials_iridescence" | "KHR_materials_anisotropy" | "KHR_materials_dispersion" => {
            "the base metallic-roughness material is shaded without this layer"
        }
        "KHR_materials_variants" => {
            "every primitive uses its default material; variants cannot be selected"
        }
        "EXT_meshopt_compression" => {
            "the uncompressed fallback buffers are used (meshopt data cannot be decoded)"
        }
        "EXT_texture_webp" | "EXT_texture_avif" | "MSFT_texture_dds" => {
            "textures use their PNG/JPEG source image (this image format cannot be decoded)"
        }
        "KHR_animation_pointer" => "animated material, camera and light properties are not applied",
        "MSFT_lod" => "only the full-detail level of each node is drawn",
        "EXT_lights_image_based" => "the image-based light is not used (default sky lighting)",
        "KHR_xmp_json_ld" | "KHR_xmp" | "ADOBE_materials_thin_transparency" => {
            "metadata or authoring data only: no effect on the image"
        }
        _ => "unknown to satrender: its data is not read",
    }
}

/// Classifies every `extensionsUsed` entry, in file order without duplicates, and
/// warns once for each ignored one.
pub(crate) fn classify(root: &Root, diag: &mut Diag) -> Result<Vec<ExtensionUse>, SceneError> {
    let mut out: Vec<ExtensionUse> = Vec::new();
    for name in &root.extensions_used {
        if out.iter().any(|e| &e.name == name) {
            continue;
        }
        let entry = match SUPPORTED.iter().find(|(n, _)| n == name) {
            Some((_, note)) => ExtensionUse {
                name: name.clone(),
                support: ExtensionSupport::Supported,
                note: (*note).to_owned(),
            },
            None => {
                let note = ignored_note(name);
                diag.warn(format!("extensionsUsed lists {name}, which is ignored: {note}"))?;
                ExtensionUse {
                    name: name.clone(),
                    support: ExtensionSupport::Ignored,
                    note: note.to_owned(),
                }
            }
        };
        out.push(entry);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn root_with(used: &[&str]) -> Root {
        let json = serde_json::json!({
            "asset": {"version": "2.0"},
            "extensionsUsed": used,
        });
        serde_json::from_value(json).unwrap_or_else(|e| panic!("test JSON: {e}"))
    }

    #[test]
    fn every_entry_is_classified_and_ignored_ones_warn_once() {
        let root = root_with(&[
            "KHR_texture_transform",
            "KHR_materials_iridescence",
            "VENDOR_something",
            "KHR_materials_iridescence",
        ]);
        let mut diag = Diag::new("t.gltf", false);
        let ext = classify(&root, &mut diag).unwrap();
        let got: Vec<(&str, ExtensionSupport)> =
            ext.iter().map(|e| (e.name.as_str(), e.support)).collect();
        assert_eq!(
            got,
            vec![
                ("KHR_texture_transform", ExtensionSupport::Supported),
                ("KHR_materials_iridescence", ExtensionSupport::Ignored),
                ("VENDOR_something", ExtensionSupport::Ignored),
            ]
        );
        assert_eq!(diag.warnings.len(), 2);
        assert!(diag.warnings[0].contains("KHR_materials_iridescence"), "{:?}", diag.warnings);
        assert!(diag.warnings[1].contains("unknown"), "{:?}", diag.warnings);
    }

    #[test]
    fn strict_loading_refuses_an_ignored_extension() {
        let root = root_with(&["KHR_materials_diffuse_transmission"]);
        let mut diag = Diag::new("t.gltf", true);
        assert!(classify(&root, &mut diag).is_err());
    }
}
