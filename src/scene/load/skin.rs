//! Skins (spec 3.7.3, "Skins"): joint matrices from the joints' world transforms and
//! inverse bind matrices, and per-vertex skinning matrices from every
//! `JOINTS_n` / `WEIGHTS_n` set (so 4, 8, ... influences per vertex).
//!
//! The spec's joint matrix is `inverse(meshNodeWorld) * jointWorld * inverseBind`,
//! applied before the mesh node's world transform; the two mesh-node factors cancel,
//! so a skinned vertex goes to world space as `sum_i w_i * jointWorld_i *
//! inverseBind_i * p` and the mesh node's own transform plays no part.

use super::accessor::{AccessorSource, Semantic};
use super::error::{Diag, SceneError};
use glam::Mat4;
use gltf::json::mesh::{Primitive, Semantic as GltfSemantic};
use gltf::json::validation::Checked;

/// World-space joint matrices `jointWorld_j * inverseBind_j` of `skins[index]`, one per
/// joint, given every node's world transform.
pub(crate) fn joint_matrices(
    src: &AccessorSource<'_>,
    index: usize,
    worlds: &[Option<Mat4>],
    diag: &Diag,
) -> Result<Vec<Mat4>, SceneError> {
    let root = src.root;
    let path = format!("skins[{index}]");
    let skin = root.skins.get(index).ok_or_else(|| {
        diag.json(&path, format!("skin {index} does not exist ({} skins)", root.skins.len()))
    })?;
    let inverse_bind: Vec<Mat4> = match skin.inverse_bind_matrices {
        None => vec![Mat4::IDENTITY; skin.joints.len()],
        Some(a) => {
            let from = format!("{path}.inverseBindMatrices");
            let (f, _) = src.floats(a.value(), Semantic::Matrix, &from, diag)?;
            if f.count() < skin.joints.len() {
                return Err(diag.json(
                    from,
                    format!("has {} matrices for {} joints", f.count(), skin.joints.len()),
                ));
            }
            f.values.chunks_exact(16).map(Mat4::from_cols_slice).collect()
        }
    };
    skin.joints
        .iter()
        .enumerate()
        .map(|(j, joint)| {
            let node = joint.value();
            let world = worlds.get(node).copied().flatten().ok_or_else(|| {
                diag.json(
                    format!("{path}.joints[{j}]"),
                    format!("joint node {node} does not exist or is in a cycle"),
                )
            })?;
            let m = world * inverse_bind[j];
            if !m.is_finite() {
                return Err(diag.json(
                    format!("{path}.joints[{j}]"),
                    "joint matrix has NaN or infinite values",
                ));
            }
            Ok(m)
        })
        .collect()
}

/// The skinning matrix of each of the primitive's `n` vertices: the weighted sum of
/// its influences' joint matrices over all `JOINTS_n`/`WEIGHTS_n` sets.
pub(crate) fn vertex_matrices(
    src: &AccessorSource<'_>,
    prim: &Primitive,
    path: &str,
    joints: &[Mat4],
    n: usize,
    diag: &Diag,
) -> Result<Vec<Mat4>, SceneError> {
    let attribute = |s: GltfSemantic| prim.attributes.get(&Checked::Valid(s)).map(|i| i.value());
    let mut out = vec![Mat4::ZERO; n];
    let mut sets = 0u32;
    while let (Some(j), Some(w)) =
        (attribute(GltfSemantic::Joints(sets)), attribute(GltfSemantic::Weights(sets)))
    {
        let jp = format!("{path}.attributes.JOINTS_{sets}");
        let wp = format!("{path}.attributes.WEIGHTS_{sets}");
        let (ji, _) = src.floats(j, Semantic::Joints, &jp, diag)?;
        let (wi, _) = src.floats(w, Semantic::Weights, &wp, diag)?;
        if ji.count() != n || wi.count() != n {
            return Err(diag.json(
                jp,
                format!(
                    "JOINTS_{sets} has {} and WEIGHTS_{sets} {} elements, POSITION has {n}",
                    ji.count(),
                    wi.count()
                ),
            ));
        }
        for (v, m) in out.iter_mut().enumerate() {
            for k in 0..4 {
                let weight = wi.values[4 * v + k];
                if weight == 0.0 {
                    continue;
                }
                let joint = ji.values[4 * v + k] as usize;
                let jm = joints.get(joint).ok_or_else(|| {
                    diag.json(
                        &jp,
                        format!(
                            "vertex {v} uses joint {joint}, but the skin has {} joints",
                            joints.len()
                        ),
                    )
                })?;
                *m += *jm * weight;
            }
        }
        sets += 1;
    }
    if sets == 0 {
        return Err(diag.json(
            format!("{path}.attributes"),
            "the node has a skin but the primitive has no JOINTS_0/WEIGHTS_0",
        ));
    }
    Ok(out)
}
