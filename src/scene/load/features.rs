//! Core glTF features the loader does not apply, each named in one warning that says
//! what is drawn instead (extensions are handled in [`super::extensions`]).

use super::error::{Diag, SceneError};
use gltf::json::mesh::Semantic;
use gltf::json::validation::Checked;
use gltf::json::Root;

/// Warns once per ignored feature of `root`: skins, morph targets, animations, and
/// vertex attribute sets beyond the ones read.
pub(crate) fn warn_ignored(root: &Root, diag: &mut Diag) -> Result<(), SceneError> {
    if !root.skins.is_empty() {
        diag.warn(format!(
            "{} skins are ignored: skinned meshes are drawn in their bind pose",
            root.skins.len()
        ))?;
    }
    let morphed = root
        .meshes
        .iter()
        .flat_map(|m| &m.primitives)
        .filter(|p| p.targets.as_ref().is_some_and(|t| !t.is_empty()))
        .count();
    if morphed > 0 {
        diag.warn(format!(
            "{morphed} primitives have morph targets, which are ignored: they are drawn with weights 0 (the base shape)"
        ))?;
    }
    if !root.animations.is_empty() {
        diag.warn(format!(
            "{} animations are ignored: the scene is drawn in the pose its nodes define",
            root.animations.len()
        ))?;
    }
    let extra_sets = root
        .meshes
        .iter()
        .flat_map(|m| &m.primitives)
        .flat_map(|p| p.attributes.keys())
        .filter(|s| matches!(s, Checked::Valid(Semantic::Colors(n)) if *n > 0))
        .count();
    if extra_sets > 0 {
        diag.warn(format!(
            "{extra_sets} COLOR_1+ attributes are ignored: only COLOR_0 multiplies the base colour"
        ))?;
    }
    Ok(())
}
