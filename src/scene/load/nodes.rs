//! The node hierarchy (spec 3.5): the chosen scene's trees walked from their roots,
//! each node's local transform (matrix, or translation * rotation * scale) composed
//! into a world transform.

use super::animation::Pose;
use super::error::{Diag, SceneError};
use glam::{Mat4, Quat, Vec3};
use gltf::json::Root;

/// A node reached from the scene's roots, with its world transform.
pub(crate) struct Placed {
    /// Index into `nodes`.
    pub node: usize,
    /// Local-to-world transform.
    pub world: Mat4,
}

/// Picks the scene to load: `selector` by index or name, else the default scene,
/// else scene 0 (with no scenes at all, every parentless node). Returns the root node
/// indices, each with the JSON path that names it.
pub(crate) fn scene_roots(
    root: &Root,
    selector: Option<&str>,
    diag: &Diag,
) -> Result<Vec<(usize, String)>, SceneError> {
    let chosen = match selector {
        Some(s) => {
            let by_index = s.parse::<usize>().ok().filter(|&i| i < root.scenes.len());
            let by_name = || root.scenes.iter().position(|sc| sc.name.as_deref() == Some(s));
            match by_index.or_else(by_name) {
                Some(i) => Some(i),
                None => {
                    let names: Vec<String> = root
                        .scenes
                        .iter()
                        .enumerate()
                        .map(|(i, sc)| format!("{i} '{}'", sc.name.as_deref().unwrap_or("")))
                        .collect();
                    return Err(diag.invalid(format!(
                        "no scene with index or name '{s}'; the file has: {}",
                        if names.is_empty() { "no scenes".to_owned() } else { names.join(", ") }
                    )));
                }
            }
        }
        None => match root.scene {
            Some(i) if i.value() < root.scenes.len() => Some(i.value()),
            Some(i) => {
                return Err(diag.json(
                    "scene",
                    format!("scene {} does not exist ({} scenes)", i.value(), root.scenes.len()),
                ))
            }
            None => (!root.scenes.is_empty()).then_some(0),
        },
    };
    match chosen {
        Some(i) => Ok(root.scenes[i]
            .nodes
            .iter()
            .enumerate()
            .map(|(k, n)| (n.value(), format!("scenes[{i}].nodes[{k}]")))
            .collect()),
        // No scenes at all: every node that is nobody's child is a root.
        None => {
            let mut is_child = vec![false; root.nodes.len()];
            for node in &root.nodes {
                for c in node.children.iter().flatten() {
                    if let Some(flag) = is_child.get_mut(c.value()) {
                        *flag = true;
                    }
                }
            }
            Ok((0..root.nodes.len())
                .filter(|&i| !is_child[i])
                .map(|i| (i, format!("nodes[{i}]")))
                .collect())
        }
    }
}

/// The node's local transform (spec 3.5.3), with animated TRS from `pose` replacing
/// the file's (spec 3.11: animated nodes have no matrix). A non-finite matrix or TRS
/// is an error.
fn local_transform(
    root: &Root,
    index: usize,
    pose: &Pose,
    diag: &Diag,
) -> Result<Mat4, SceneError> {
    let node = &root.nodes[index];
    let animated = pose.node(index);
    let has_trs = animated
        .is_some_and(|a| a.translation.is_some() || a.rotation.is_some() || a.scale.is_some());
    let m = match node.matrix {
        Some(m) if !has_trs => Mat4::from_cols_array(&m),
        _ => {
            let t = animated
                .and_then(|a| a.translation)
                .unwrap_or(Vec3::from_array(node.translation.unwrap_or([0.0; 3])));
            let r = animated
                .and_then(|a| a.rotation)
                .unwrap_or(node.rotation.map_or(Quat::IDENTITY, |q| Quat::from_array(q.0)));
            // Exporters write slightly denormalised quaternions; a zero one is identity.
            let r = if r.length_squared() > 0.0 { r.normalize() } else { Quat::IDENTITY };
            let s = animated
                .and_then(|a| a.scale)
                .unwrap_or(Vec3::from_array(node.scale.unwrap_or([1.0; 3])));
            Mat4::from_scale_rotation_translation(s, r, t)
        }
    };
    if !m.is_finite() {
        return Err(diag.json(format!("nodes[{index}]"), "transform has NaN or infinite values"));
    }
    Ok(m)
}

/// Every node under `roots` in depth-first order with its world transform. A node
/// reached twice (a cycle, or a node with two parents: spec 3.5.2 requires disjoint
/// strict trees) is an error, which also bounds the walk on any input.
pub(crate) fn walk(
    root: &Root,
    roots: &[(usize, String)],
    pose: &Pose,
    diag: &Diag,
) -> Result<Vec<Placed>, SceneError> {
    let mut seen = vec![false; root.nodes.len()];
    let mut out = Vec::new();
    let mut stack: Vec<(usize, Mat4, String)> = Vec::new();
    for (r, from) in roots.iter().rev() {
        stack.push((*r, Mat4::IDENTITY, from.clone()));
    }
    while let Some((index, parent, from)) = stack.pop() {
        if index >= root.nodes.len() {
            return Err(diag
                .json(from, format!("node {index} does not exist ({} nodes)", root.nodes.len())));
        }
        if std::mem::replace(&mut seen[index], true) {
            return Err(diag.json(
                from,
                format!("node {index} is reached twice (a cycle or a second parent); glTF node trees must be disjoint"),
            ));
        }
        let world = parent * local_transform(root, index, pose, diag)?;
        if !world.is_finite() {
            return Err(diag.json(
                format!("nodes[{index}]"),
                "world transform overflows (NaN or infinite after composing the parents)",
            ));
        }
        out.push(Placed { node: index, world });
        if let Some(children) = &root.nodes[index].children {
            for (k, c) in children.iter().enumerate().rev() {
                stack.push((c.value(), world, format!("nodes[{index}].children[{k}]")));
            }
        }
    }
    Ok(out)
}

/// World transforms of every node of the file (not only the chosen scene's), walking
/// each tree from its parentless root; `None` for a node no tree reaches (part of a
/// cycle). Skins need them: joints may sit outside the rendered scene's trees.
pub(crate) fn all_worlds(
    root: &Root,
    pose: &Pose,
    diag: &Diag,
) -> Result<Vec<Option<Mat4>>, SceneError> {
    let n = root.nodes.len();
    let mut is_child = vec![false; n];
    for node in &root.nodes {
        for c in node.children.iter().flatten() {
            if let Some(flag) = is_child.get_mut(c.value()) {
                *flag = true;
            }
        }
    }
    let mut out = vec![None; n];
    let mut stack: Vec<(usize, Mat4)> =
        (0..n).rev().filter(|&i| !is_child[i]).map(|i| (i, Mat4::IDENTITY)).collect();
    while let Some((index, parent)) = stack.pop() {
        // A node with two parents keeps the first (such files are refused when the
        // node is in the rendered scene); this also bounds the walk.
        if index >= n || out[index].is_some() {
            continue;
        }
        let world = parent * local_transform(root, index, pose, diag)?;
        out[index] = Some(world);
        for c in root.nodes[index].children.iter().flatten().rev() {
            stack.push((c.value(), world));
        }
    }
    Ok(out)
}
