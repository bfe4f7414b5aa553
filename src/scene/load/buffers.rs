//! Buffers (spec 3.6.1) and buffer views (spec 3.6.2): every byte range checked
//! against what is really there before anything reads it.

use super::error::{Diag, SceneError};
use super::uri::{self, Resolved};
use gltf::json::Root;
use std::borrow::Cow;

/// The loaded bytes of every buffer of a document.
pub(crate) struct Buffers<'a> {
    data: Vec<Cow<'a, [u8]>>,
}

impl<'a> Buffers<'a> {
    /// Loads every buffer: the GLB `BIN` chunk for a buffer without `uri`, a data URI,
    /// or a file next to the scene.
    pub fn load(
        root: &Root,
        bin: Option<&'a [u8]>,
        base: Option<uri::Base<'_>>,
        max_bytes: u64,
        diag: &Diag,
    ) -> Result<Self, SceneError> {
        let mut data = Vec::with_capacity(root.buffers.len());
        for (i, buffer) in root.buffers.iter().enumerate() {
            let path = format!("buffers[{i}]");
            let declared = buffer.byte_length.0;
            if declared > max_bytes {
                return Err(diag.too_large(path, declared, max_bytes));
            }
            let bytes: Cow<'a, [u8]> = match &buffer.uri {
                None => match (i, bin) {
                    (0, Some(bin)) => Cow::Borrowed(bin),
                    _ => {
                        return Err(diag.json(
                            &path,
                            "buffer has no uri and is not the GLB's BIN chunk (missing buffer)",
                        ))
                    }
                },
                Some(u) => match uri::resolve(u, base, &format!("{path}.uri"), max_bytes, diag)? {
                    Resolved::Data { bytes, .. } => Cow::Owned(bytes),
                    Resolved::File(file) => {
                        Cow::Owned(uri::read_file(&file, &path, max_bytes, diag)?)
                    }
                },
            };
            if (bytes.len() as u64) < declared {
                return Err(diag.json(
                    format!("{path}.byteLength"),
                    format!("declares {declared} bytes but only {} are there", bytes.len()),
                ));
            }
            data.push(bytes);
        }
        Ok(Self { data })
    }

    /// The bytes of `bufferViews[view]`, found at JSON path `from` (for messages).
    pub fn view(
        &self,
        root: &Root,
        view: usize,
        from: &str,
        diag: &Diag,
    ) -> Result<&[u8], SceneError> {
        let v = root.buffer_views.get(view).ok_or_else(|| {
            diag.json(
                from,
                format!(
                    "bufferView {view} does not exist ({} buffer views)",
                    root.buffer_views.len()
                ),
            )
        })?;
        let path = format!("bufferViews[{view}]");
        let b = v.buffer.value();
        let buffer = self.data.get(b).ok_or_else(|| {
            diag.json(
                format!("{path}.buffer"),
                format!("buffer {b} does not exist ({} buffers)", self.data.len()),
            )
        })?;
        let offset = v.byte_offset.map_or(0, |o| o.0);
        let end = offset.checked_add(v.byte_length.0);
        match end {
            Some(end) if end <= buffer.len() as u64 => Ok(&buffer[offset as usize..end as usize]),
            _ => Err(diag.json(
                path,
                format!(
                    "byteOffset {offset} + byteLength {} runs past the end of buffer {b} ({} bytes)",
                    v.byte_length.0,
                    buffer.len()
                ),
            )),
        }
    }
}
