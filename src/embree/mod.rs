//! Safe wrapper over Debian's Embree 3 or 4 (the only module with FFI `unsafe`).

/// An error reported by Embree or by the wrapper's own checks.
#[derive(Debug, thiserror::Error)]
#[error("embree error {code}: {message}")]
pub struct EmbreeError {
    /// Embree's `RTCError` code (0 for wrapper-side checks).
    pub code: u32,
    /// Message.
    pub message: String,
}
