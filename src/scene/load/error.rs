//! The loader's error type and its warning collector.

/// Why a scene could not be loaded. Every message names the file; errors tied to a
/// place in the glTF JSON also name its path (for example `meshes[0].primitives[1].indices`).
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// Anything wrong with the file that has no more specific variant.
    #[error("{file}: {message}")]
    Invalid {
        /// The file.
        file: String,
        /// What is wrong.
        message: String,
    },
    /// A problem at a known place in the glTF JSON.
    #[error("{file}: {path}: {message}")]
    Json {
        /// The file.
        file: String,
        /// JSON path of the offending property, e.g. `accessors[3].byteOffset`.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A file the scene needs (the scene itself, a `.bin` buffer or an image) could not be read.
    #[error("{file}: cannot read {what} '{path}': {source}")]
    Io {
        /// The scene file.
        file: String,
        /// What was being read (`scene`, `buffers[0]`, ...).
        what: String,
        /// The path that failed.
        path: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file requires a glTF extension this loader does not implement.
    #[error(
        "{file}: extensionsRequired lists {extension}, which satrender does not support{advice}"
    )]
    UnsupportedExtension {
        /// The file.
        file: String,
        /// Extension name.
        extension: String,
        /// Extra advice, starting with "; " when present.
        advice: String,
    },
    /// A buffer or image is larger than [`LoadOptions::max_bytes`](super::LoadOptions::max_bytes).
    #[error("{file}: {what} needs {bytes} bytes, more than the limit of {limit} bytes (LoadOptions::max_bytes)")]
    TooLarge {
        /// The file.
        file: String,
        /// What is too large, with its JSON path.
        what: String,
        /// Bytes it would need.
        bytes: u64,
        /// The configured limit.
        limit: u64,
    },
    /// The node graph instances more triangles than
    /// [`LoadOptions::max_triangles`](super::LoadOptions::max_triangles).
    #[error("{file}: the scene instances about {triangles} triangles, more than the limit of {limit} (LoadOptions::max_triangles): too many to render")]
    TooManyTriangles {
        /// The file.
        file: String,
        /// Upper bound of the instanced triangles, from accessor counts.
        triangles: u64,
        /// The configured limit.
        limit: u64,
    },
    /// A warning raised while loading with [`LoadOptions::strict`](super::LoadOptions::strict).
    #[error("{file}: {message} (a warning, turned into an error by the strict option)")]
    Strict {
        /// The file.
        file: String,
        /// The warning.
        message: String,
    },
}

/// Builds errors and collects warnings for one file being loaded.
#[derive(Clone, Debug)]
pub(crate) struct Diag {
    /// The file name used in every message.
    pub file: String,
    /// Turn warnings into errors.
    pub strict: bool,
    /// Warnings so far, each already naming the file.
    pub warnings: Vec<String>,
}

impl Diag {
    pub fn new(file: &str, strict: bool) -> Self {
        Self { file: file.to_owned(), strict, warnings: Vec::new() }
    }

    /// An error without a JSON path.
    pub fn invalid(&self, message: impl Into<String>) -> SceneError {
        SceneError::Invalid { file: self.file.clone(), message: message.into() }
    }

    /// An error at a JSON path.
    pub fn json(&self, path: impl Into<String>, message: impl Into<String>) -> SceneError {
        SceneError::Json { file: self.file.clone(), path: path.into(), message: message.into() }
    }

    /// An error for a scene over the triangle limit.
    pub fn too_many_triangles(&self, triangles: u64, limit: u64) -> SceneError {
        SceneError::TooManyTriangles { file: self.file.clone(), triangles, limit }
    }

    /// An error for something over the size limit.
    pub fn too_large(&self, what: impl Into<String>, bytes: u64, limit: u64) -> SceneError {
        SceneError::TooLarge { file: self.file.clone(), what: what.into(), bytes, limit }
    }

    /// Records a warning, or fails when loading strictly.
    pub fn warn(&mut self, message: impl Into<String>) -> Result<(), SceneError> {
        let message = message.into();
        if self.strict {
            return Err(SceneError::Strict { file: self.file.clone(), message });
        }
        self.warnings.push(format!("{}: {message}", self.file));
        Ok(())
    }
}
