//! glTF 2.0 loading (`.gltf` with external or embedded resources, `.glb`).

use super::Scene;
use std::path::Path;

/// Options that change how a file is loaded.
#[derive(Clone, Debug)]
pub struct LoadOptions {
    /// Turn every warning into an error.
    pub strict: bool,
    /// Scene to load, by index or name; `None` is the file's default scene.
    pub scene: Option<String>,
    /// Largest accepted buffer or decoded image, in bytes.
    pub max_bytes: u64,
}

impl Default for LoadOptions {
    fn default() -> Self {
        Self { strict: false, scene: None, max_bytes: 1 << 30 }
    }
}

/// Why a scene could not be loaded. Every message names the file.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// Anything wrong with the file.
    #[error("{file}: {message}")]
    Invalid {
        /// The file.
        file: String,
        /// What is wrong.
        message: String,
    },
}

/// Loads the scene in `path`.
pub fn load(path: &Path, options: &LoadOptions) -> Result<Scene, SceneError> {
    let _ = (path, options);
    todo!("scene loading")
}

/// Loads a scene from in-memory `.glb` or `.gltf` bytes; relative URIs resolve
/// against `base` (none: only embedded resources are available). `name` is used in
/// messages.
pub fn load_from_slice(
    bytes: &[u8],
    name: &str,
    base: Option<&Path>,
    options: &LoadOptions,
) -> Result<Scene, SceneError> {
    let _ = (bytes, name, base, options);
    todo!("scene loading")
}
