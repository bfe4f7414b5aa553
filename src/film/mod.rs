//! The film: beauty and AOV buffers, OpenEXR output and PNG preview.
