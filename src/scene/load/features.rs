//! Core glTF features the loader does not apply, each named in one warning that says
//! what is drawn instead (extensions are handled in [`super::extensions`]).

use super::error::{Diag, SceneError};
use gltf::json::mesh::Semantic;
use gltf::json::validation::Checked;
use gltf::json::Root;

/// Warns once per ignored feature of `root`: vertex attribute sets beyond the ones
/// read. (Skins, morph targets and animations are applied: [`super::animation`].)
pub(crate) fn warn_ignored(root: &Root, diag: &mut Diag) -> Result<(), SceneError> {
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
