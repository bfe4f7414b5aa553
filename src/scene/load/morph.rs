//! Morph targets (spec 3.7.2.2): each target's POSITION / NORMAL / TANGENT
//! displacements added to the base attributes, scaled by the target's weight
//! (node weights, animated or not, else the mesh's default weights, else 0).

use super::accessor::{AccessorSource, Semantic};
use super::error::{Diag, SceneError};
use glam::{Vec3, Vec4};
use gltf::json::mesh::Primitive;

/// The base attributes a morph changes, in the primitive's local space.
pub(crate) struct Morphable<'a> {
    /// POSITION.
    pub positions: &'a mut [Vec3],
    /// NORMAL, when present.
    pub normals: Option<&'a mut [Vec3]>,
    /// TANGENT, when present (displacements change `xyz`, never the handedness `w`).
    pub tangents: Option<&'a mut [Vec4]>,
}

/// Adds `sum_i weights[i] * target_i` to the attributes of `prim` (at JSON `path`).
/// Weights beyond the targets are ignored and missing ones are 0.
pub(crate) fn apply(
    src: &AccessorSource<'_>,
    prim: &Primitive,
    path: &str,
    weights: &[f32],
    quantization_declared: bool,
    attrs: Morphable<'_>,
    diag: &Diag,
) -> Result<(), SceneError> {
    let Some(targets) = prim.targets.as_ref() else { return Ok(()) };
    let Morphable { positions, mut normals, mut tangents } = attrs;
    let n = positions.len();
    let read = |index: usize, from: String| -> Result<Vec<Vec3>, SceneError> {
        let (f, quantized) = src.floats(index, Semantic::Vector3, &from, diag)?;
        if quantized && !quantization_declared {
            return Err(diag.json(
                from,
                "stores integers, which needs KHR_mesh_quantization in extensionsUsed",
            ));
        }
        if f.count() != n {
            return Err(diag.json(from, format!("has {} elements but POSITION has {n}", f.count())));
        }
        Ok(f.values.chunks_exact(3).map(Vec3::from_slice).collect())
    };
    for (t, target) in targets.iter().enumerate() {
        let w = weights.get(t).copied().unwrap_or(0.0);
        if w == 0.0 {
            continue;
        }
        if !w.is_finite() {
            return Err(
                diag.json(format!("{path}.targets[{t}]"), "morph weight is NaN or infinite")
            );
        }
        if let Some(a) = target.positions {
            for (p, d) in
                positions.iter_mut().zip(read(a.value(), format!("{path}.targets[{t}].POSITION"))?)
            {
                *p += w * d;
            }
        }
        if let (Some(a), Some(ns)) = (target.normals, normals.as_deref_mut()) {
            for (v, d) in ns.iter_mut().zip(read(a.value(), format!("{path}.targets[{t}].NORMAL"))?)
            {
                *v += w * d;
            }
        }
        if let (Some(a), Some(ts)) = (target.tangents, tangents.as_deref_mut()) {
            for (v, d) in
                ts.iter_mut().zip(read(a.value(), format!("{path}.targets[{t}].TANGENT"))?)
            {
                *v += (w * d).extend(0.0);
            }
        }
    }
    Ok(())
}
