//! KHR_texture_basisu images: KTX2 containers holding Basis Universal data (ETC1S
//! with BasisLZ, or UASTC, optionally Zstandard-supercompressed), transcoded with the
//! pure-Rust `basisu` crate to 8-bit RGBA. Only the base mip level is used: the
//! renderer builds its own summed-area tables from full-resolution texels.
//!
//! The extension requires 2D textures with top-left origin, the glTF convention
//! (KHR_texture_basisu, "KTX v2 Images with Basis Universal Supercompression"), so
//! rows come out in the order PNG rows do.

use basisu::{DecodeFlags, TargetFormat, Transcoder};

/// The KTX 2.0 file identifier (KTX 2.0 specification, section 3.1).
pub(crate) const MAGIC: [u8; 12] =
    [0xAB, b'K', b'T', b'X', b' ', b'2', b'0', 0xBB, b'\r', b'\n', 0x1A, b'\n'];

/// Whether `bytes` start like a KTX2 file.
pub(crate) fn is_ktx2(bytes: &[u8]) -> bool {
    bytes.starts_with(&MAGIC)
}

/// A transcoded base level: `width * height` RGBA8 texels, rows top to bottom.
pub(crate) struct Rgba8 {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Whether the file carries an alpha channel (else alpha is 255 throughout).
    pub has_alpha: bool,
    /// Interleaved RGBA texels.
    pub texels: Vec<u8>,
}

/// Transcodes the base level of a Basis Universal KTX2 file. `max_bytes` bounds the
/// decoded size, checked from the header before anything is transcoded. Errors are
/// messages for the caller to attach to the image's name.
pub(crate) fn decode(bytes: &[u8], max_bytes: u64) -> Result<Rgba8, String> {
    let t = Transcoder::new(bytes)
        .map_err(|e| format!("not a Basis Universal KTX2 file the transcoder reads ({e:?})"))?;
    let (width, height) = t.base_dimensions();
    if width == 0 || height == 0 {
        return Err(format!("image is {width}x{height}"));
    }
    let need = u64::from(width) * u64::from(height) * 4;
    if need > max_bytes {
        return Err(format!(
            "the {width}x{height} KTX2 image needs {need} bytes, more than the limit of \
             {max_bytes} bytes (LoadOptions::max_bytes)"
        ));
    }
    if t.is_video() || t.layer_count() > 1 || t.face_count() != 1 {
        return Err(format!(
            "KTX2 video, array or cube-map textures are not glTF textures ({} layers, {} faces)",
            t.layer_count(),
            t.face_count()
        ));
    }
    let texels = t
        .transcode(0, TargetFormat::Rgba32, DecodeFlags::NONE)
        .map_err(|e| format!("cannot transcode the KTX2 image ({e:?})"))?;
    if texels.len() as u64 != need {
        return Err(format!(
            "the transcoder gave {} bytes for a {width}x{height} RGBA image",
            texels.len()
        ));
    }
    Ok(Rgba8 { width, height, has_alpha: t.has_alpha(), texels })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An 8x8 image of four 4x4 quadrants (red, green / blue, white), written by the
    /// Basis Universal encoder as ETC1S (BasisLZ), UASTC and UASTC + Zstandard.
    const FILES: [(&str, &[u8]); 3] = [
        ("etc1s", include_bytes!("../../../tests/data/ktx2/quad_etc1s.ktx2")),
        ("uastc", include_bytes!("../../../tests/data/ktx2/quad_uastc.ktx2")),
        ("uastc_zstd", include_bytes!("../../../tests/data/ktx2/quad_uastc_zstd.ktx2")),
    ];

    fn texel(img: &Rgba8, x: usize, y: usize) -> [u8; 4] {
        let i = (y * img.width as usize + x) * 4;
        [img.texels[i], img.texels[i + 1], img.texels[i + 2], img.texels[i + 3]]
    }

    #[test]
    fn every_codec_gives_the_encoded_quadrants() {
        for (name, bytes) in FILES {
            assert!(is_ktx2(bytes), "{name}");
            let img = decode(bytes, 1 << 20).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!((img.width, img.height, img.has_alpha), (8, 8, false), "{name}");
            // The encoder's colours, within ETC1S's quantisation (the reference
            // transcoder gives 253 for the red and blue quadrants' 255, 2 for 0).
            let expect = [
                ((1, 1), [255, 0, 0, 255]),
                ((6, 1), [0, 255, 0, 255]),
                ((1, 6), [0, 0, 255, 255]),
                ((6, 6), [255, 255, 255, 255]),
            ];
            for ((x, y), want) in expect {
                let got = texel(&img, x, y);
                for c in 0..4 {
                    assert!(
                        got[c].abs_diff(want[c]) <= 3,
                        "{name} texel ({x},{y}) is {got:?}, encoded {want:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn uastc_matches_the_reference_transcoder_exactly() {
        // The reference (C++) transcoder decodes quad_uastc.ktx2 to the exact
        // quadrant colours: UASTC stores these solid blocks losslessly.
        let img = decode(FILES[1].1, 1 << 20).unwrap_or_else(|e| panic!("{e}"));
        for y in 0..8 {
            for x in 0..8 {
                let want = match (x / 4, y / 4) {
                    (0, 0) => [255, 0, 0, 255],
                    (1, 0) => [0, 255, 0, 255],
                    (0, 1) => [0, 0, 255, 255],
                    _ => [255, 255, 255, 255],
                };
                assert_eq!(texel(&img, x, y), want, "({x},{y})");
            }
        }
    }

    #[test]
    fn truncated_or_oversized_files_are_refused_with_a_message() {
        let bytes = FILES[0].1;
        for cut in [0, 12, 80, bytes.len() - 1] {
            assert!(decode(&bytes[..cut], 1 << 20).is_err(), "cut at {cut}");
        }
        let err = decode(bytes, 100).err().unwrap_or_default();
        assert!(err.contains("256 bytes") && err.contains("limit"), "{err}");
        let mut flipped = bytes.to_vec();
        for b in flipped.iter_mut().skip(200) {
            *b ^= 0x5A;
        }
        // Garbage payload: an error or some image, never a panic.
        let _ = decode(&flipped, 1 << 20);
    }
}
