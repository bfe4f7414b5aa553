//! Helpers shared by the integration tests (each test file that needs one declares
//! `mod common;`).

use std::path::PathBuf;

/// The shared Khronos sample models: `$SATRENDER_MODELS`, else `../shared/models` beside
/// the checkout (where CI has them). Panics with the folder and the fix when `probe`, a
/// path inside it (e.g. `"features/SimpleMorph"`), is missing.
pub fn models(probe: &str) -> PathBuf {
    let dir = std::env::var_os("SATRENDER_MODELS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/models"));
    assert!(
        dir.join(probe).exists(),
        "sample models not found: no {probe} in {} (set SATRENDER_MODELS to the shared models folder)",
        dir.display()
    );
    dir
}
