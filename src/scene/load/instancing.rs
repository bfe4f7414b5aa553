//! Which meshes are instanced: `EXT_mesh_gpu_instancing` (a node's mesh drawn once per
//! instance, each placed by its own TRANSLATION / ROTATION / SCALE, applied as T * R * S
//! and then the node's world transform, as the extension's specification defines) and
//! meshes that several nodes of the scene reference with the same morph weights. Such a
//! mesh is built once in object space and placed by one [`crate::scene::Instance`] per
//! draw; the loader's caller decides nothing else.

use super::accessor::{AccessorSource, Semantic};
use super::error::{Diag, SceneError};
use glam::{Mat4, Quat, Vec3};
use gltf::json::Root;
use serde_json::Value;

/// A mesh as built: glTF mesh index and the morph weights applied (as bits).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub(crate) struct MeshKey {
    /// `meshes[mesh]`.
    pub mesh: usize,
    /// `f32::to_bits` of each morph weight.
    pub weights: Vec<u32>,
}

/// The meshes (with their morph weights, `weights(node)`) that two or more unskinned
/// `placed` nodes draw.
pub(crate) fn shared_meshes(
    root: &Root,
    placed: &[super::nodes::Placed],
    weights: impl Fn(usize) -> Vec<u32>,
) -> std::collections::HashSet<MeshKey> {
    let mut seen = std::collections::HashMap::<MeshKey, usize>::new();
    for p in placed {
        let Some(node) = root.nodes.get(p.node) else { continue };
        let (Some(m), None) = (node.mesh, node.skin) else { continue };
        *seen.entry(MeshKey { mesh: m.value(), weights: weights(p.node) }).or_default() += 1;
    }
    seen.into_iter().filter(|(_, n)| *n > 1).map(|(k, _)| k).collect()
}

/// Extension name.
pub(crate) const EXTENSION: &str = "EXT_mesh_gpu_instancing";

/// The extension's attribute accessors of `nodes[node]`, when it has the extension.
fn attributes(root: &Root, node: usize) -> Option<&serde_json::Map<String, Value>> {
    root.nodes.get(node)?.extensions.as_ref()?.others.get(EXTENSION)?.get("attributes")?.as_object()
}

/// The number of instances `nodes[node]` draws, from accessor counts alone (1 without
/// the extension); used by the triangle estimate before anything is decoded.
pub(crate) fn instance_count(root: &Root, node: usize) -> u64 {
    let Some(attrs) = attributes(root, node) else { return 1 };
    attrs
        .values()
        .filter_map(|v| v.as_u64())
        .filter_map(|i| root.accessors.get(i as usize))
        .map(|a| a.count.0)
        .max()
        .unwrap_or(1)
}

/// Instance-to-node transforms of `nodes[node]`: `None` without the extension.
/// Every present attribute must have the same count (extension spec).
pub(crate) fn transforms(
    src: &AccessorSource<'_>,
    node: usize,
    quantization_declared: bool,
    diag: &Diag,
) -> Result<Option<Vec<Mat4>>, SceneError> {
    let Some(attrs) = attributes(src.root, node) else { return Ok(None) };
    let path = format!("nodes[{node}].extensions.{EXTENSION}.attributes");
    let read = |key: &str, semantic: Semantic| -> Result<Option<Vec<f32>>, SceneError> {
        let Some(v) = attrs.get(key) else { return Ok(None) };
        let index = v
            .as_u64()
            .ok_or_else(|| diag.json(format!("{path}.{key}"), "must be an accessor index"))?;
        let from = format!("{path}.{key}");
        let (f, quantized) = src.floats(index as usize, semantic, &from, diag)?;
        if quantized && !quantization_declared {
            return Err(diag.json(
                from,
                "stores integers, which needs KHR_mesh_quantization in extensionsUsed",
            ));
        }
        Ok(Some(f.values))
    };
    let t = read("TRANSLATION", Semantic::Vector3)?;
    let r = read("ROTATION", Semantic::Rotation)?;
    let s = read("SCALE", Semantic::Vector3)?;
    let counts = [
        t.as_ref().map(|v| v.len() / 3),
        r.as_ref().map(|v| v.len() / 4),
        s.as_ref().map(|v| v.len() / 3),
    ];
    let present: Vec<usize> = counts.iter().flatten().copied().collect();
    let Some(&n) = present.first() else {
        return Err(diag.json(path, "has none of TRANSLATION, ROTATION and SCALE"));
    };
    if present.iter().any(|&c| c != n) {
        return Err(diag.json(path, format!("attributes have different counts {counts:?}")));
    }
    let out = (0..n)
        .map(|i| {
            let tr = t.as_ref().map_or(Vec3::ZERO, |v| Vec3::from_slice(&v[3 * i..]));
            let q = r.as_ref().map_or(Quat::IDENTITY, |v| Quat::from_slice(&v[4 * i..]));
            let q = if q.length_squared() > 0.0 { q.normalize() } else { Quat::IDENTITY };
            let sc = s.as_ref().map_or(Vec3::ONE, |v| Vec3::from_slice(&v[3 * i..]));
            Mat4::from_scale_rotation_translation(sc, q, tr)
        })
        .collect::<Vec<_>>();
    if let Some(i) = out.iter().position(|m| !m.is_finite()) {
        return Err(diag.json(path, format!("instance {i} has a NaN or infinite transform")));
    }
    Ok(Some(out))
}
