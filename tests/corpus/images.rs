//! Textures: missing, empty, corrupt and wrong-format images, unsupported containers,
//! and decompression bombs (tiny files whose headers declare gigapixel images).

use super::gltf::{pad4, Gltf};
use super::png;
use super::Case;
use serde_json::{json, Value};

/// The textured quad with `tex.png` replaced by `bytes` (removed when `None`).
fn quad_with_image(bytes: Option<Vec<u8>>) -> Gltf {
    let mut g = Gltf::textured_quad();
    g.side_files.retain(|(n, _)| n != "tex.png");
    if let Some(b) = bytes {
        g.side_files.push(("tex.png".into(), b));
    }
    g
}

/// The textured quad whose image 0 lives in a new buffer view holding `bytes`.
fn quad_with_embedded_image(bytes: &[u8], mime: &str) -> Gltf {
    let mut g = quad_with_image(None);
    let off = g.bin.len();
    g.bin.extend_from_slice(bytes);
    pad4(&mut g.bin);
    g.json["buffers"][0]["byteLength"] = json!(g.bin.len());
    if let Some(v) = g.json["bufferViews"].as_array_mut() {
        v.push(json!({"buffer": 0, "byteOffset": off, "byteLength": bytes.len()}));
    }
    g.json["images"][0] = json!({"bufferView": 4, "mimeType": mime});
    g
}

/// A baseline JPEG of `w x h` grey texels, encoded by the `image` crate.
fn jpeg(w: u32, h: u32) -> Vec<u8> {
    let mut out = Vec::new();
    let data = vec![128u8; (w * h * 3) as usize];
    let enc = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 90);
    let _ = image::ImageEncoder::write_image(enc, &data, w, h, image::ExtendedColorType::Rgb8);
    out
}

/// A real JPEG whose SOF0 header is patched to declare `w x h`.
fn jpeg_bomb(w: u16, h: u16) -> Vec<u8> {
    let mut j = jpeg(8, 8);
    if let Some(p) = j.windows(2).position(|m| m == [0xFF, 0xC0]) {
        // FFC0, length(2), precision(1), height(2), width(2)
        j[p + 5..p + 7].copy_from_slice(&h.to_be_bytes());
        j[p + 7..p + 9].copy_from_slice(&w.to_be_bytes());
    }
    j
}

fn base64(bytes: &[u8]) -> String {
    use base64::Engine;
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

const TOO_BIG: &str = "too large|too big|limit|exceed|dimension|memory|size";
const BAD_IMAGE: &str =
    "decod|format|corrupt|invalid|truncat|signature|crc|checksum|eof|unexpected|empty|unsupported";
/// A patched JPEG may be refused for its size or for its now-inconsistent data.
const TOO_BIG_OR_BAD: &str =
    "too large|too big|limit|exceed|dimension|memory|size|decod|format|corrupt|invalid|unexpected";

/// The image cases.
pub fn cases() -> Vec<Case> {
    let good = png::checker_rgba(16, 16);
    let set_uri = |uri: &str| {
        let mut g = quad_with_image(None);
        g.json["images"][0] = json!({ "uri": uri });
        g
    };
    let mut ktx2 = b"\xABKTX 20\xBB\r\n\x1A\n".to_vec();
    ktx2.extend_from_slice(&[0u8; 68]);
    vec![
        Case::warning(
            "missing_image",
            "tex.png does not exist: a warning naming it, the slot falls back to its factor",
            quad_with_image(None).gltf_files("missing_image"),
            &["missing|not found|no such file|cannot|could not|failed"],
        )
        .naming("tex.png"),
        Case::error(
            "empty_image",
            "tex.png has zero bytes",
            quad_with_image(Some(Vec::new())).gltf_files("empty_image"),
            &[BAD_IMAGE],
        )
        .naming("tex.png"),
        Case::error(
            "corrupt_png",
            "a PNG signature followed by 200 bytes of noise",
            quad_with_image(Some({
                let mut b = png::SIGNATURE.to_vec();
                b.extend((0..200u32).map(|i| (i.wrapping_mul(2654435761) >> 13) as u8));
                b
            }))
            .gltf_files("corrupt_png"),
            &[BAD_IMAGE],
        )
        .naming("tex.png"),
        Case::error(
            "truncated_png",
            "a valid 16x16 PNG cut in the middle of its IDAT chunk",
            quad_with_image(Some(good[..good.len() / 2].to_vec())).gltf_files("truncated_png"),
            &[BAD_IMAGE],
        )
        .naming("tex.png"),
        Case::error(
            "png_bad_crc",
            "a valid PNG whose IHDR CRC is wrong",
            quad_with_image(Some({
                let mut b = good.clone();
                b[29] ^= 0xFF; // last CRC byte of IHDR (8 + 4 + 4 + 13)
                b
            }))
            .gltf_files("png_crc"),
            &[BAD_IMAGE],
        )
        .naming("tex.png")
        .tolerated(),
        Case::error(
            "text_named_png",
            "tex.png is a text file",
            quad_with_image(Some(b"this is not an image\n".to_vec())).gltf_files("text_png"),
            &[BAD_IMAGE],
        )
        .naming("tex.png"),
        Case::clean(
            "jpeg_named_png",
            "tex.png holds a JPEG (decoding by content is fine, refusing is fine)",
            quad_with_image(Some(jpeg(8, 8))).gltf_files("jpeg_as_png"),
        )
        .tolerating(&[BAD_IMAGE]),
        Case::error(
            "ktx2_image_uri",
            "image 0 is tex.ktx2, a KTX2 header over zeros (no Basis Universal data)",
            {
                let mut g = set_uri("tex.ktx2");
                g.side_files.push(("tex.ktx2".into(), ktx2.clone()));
                g.gltf_files("ktx2_uri")
            },
            &["ktx|unsupported|format"],
        )
        .naming("tex.ktx2"),
        Case::error(
            "ktx2_image_mime",
            "image 0 is a buffer view with mimeType image/ktx2",
            quad_with_embedded_image(&ktx2, "image/ktx2").glb_files("ktx2_mime"),
            &["ktx|unsupported|format|mime"],
        ),
        Case::error(
            "png_bomb_100000",
            "a 57-byte PNG whose header says 100000 x 100000 RGBA (40 GB decoded)",
            quad_with_image(Some(png::bomb(100_000, 100_000))).gltf_files("png_bomb"),
            &[TOO_BIG],
        )
        .naming("tex.png")
        .within(30),
        Case::error(
            "png_bomb_wide",
            "a PNG header of 2147483647 x 1 (the largest width PNG allows)",
            quad_with_image(Some(png::bomb(i32::MAX as u32, 1))).gltf_files("png_wide"),
            &[TOO_BIG],
        )
        .naming("tex.png")
        .within(30),
        Case::error(
            "png_bomb_embedded",
            "the 100000 x 100000 PNG bomb inside the GLB's BIN chunk",
            quad_with_embedded_image(&png::bomb(100_000, 100_000), "image/png")
                .glb_files("png_bomb_glb"),
            &[TOO_BIG],
        )
        .within(30),
        Case::error(
            "png_bomb_data_uri",
            "the 100000 x 100000 PNG bomb in a data: URI",
            {
                let mut g = quad_with_image(None);
                let uri = format!("data:image/png;base64,{}", base64(&png::bomb(100_000, 100_000)));
                g.json["images"][0] = json!({ "uri": uri });
                g.gltf_files("png_bomb_data")
            },
            &[TOO_BIG],
        )
        .within(30),
        Case::error(
            "jpeg_bomb",
            "an 8x8 JPEG whose SOF0 header is patched to 65500 x 65500",
            quad_with_image(Some(jpeg_bomb(65_500, 65_500))).gltf_files("jpeg_bomb"),
            &[TOO_BIG_OR_BAD],
        )
        .naming("tex.png")
        .within(30),
        Case::error(
            "png_zero_width",
            "a PNG header of 0 x 4",
            quad_with_image(Some(png::png(&png::ihdr(0, 4, 8, 6), &[0, 0, 0, 0])))
                .gltf_files("png_w0"),
            &[BAD_IMAGE],
        )
        .naming("tex.png"),
        Case::error(
            "png_bad_bit_depth",
            "a PNG header with bit depth 3",
            quad_with_image(Some(png::png(&png::ihdr(2, 2, 3, 6), &[0; 6])))
                .gltf_files("png_depth3"),
            &[BAD_IMAGE],
        )
        .naming("tex.png"),
        Case::error(
            "image_view_past_buffer",
            "images[0] uses a buffer view that ends 1 MiB past its buffer",
            {
                let mut g = quad_with_embedded_image(&good, "image/png");
                g.json["bufferViews"][4]["byteLength"] = json!(1 << 20);
                g.glb_files("image_view_past")
            },
            &["buffer|view|length|range|bounds"],
        ),
        Case::error(
            "image_data_uri_bad_base64",
            "images[0].uri is a data: URI with invalid base64",
            {
                let mut g = quad_with_image(None);
                g.json["images"][0] = json!({"uri": "data:image/png;base64,!!!*"});
                g.gltf_files("image_bad_base64")
            },
            &["base64|data|uri|invalid|decode"],
        ),
        Case::error(
            "texture_source_missing",
            "textures[0].source is 7; there is one image",
            {
                let mut g = Gltf::textured_quad();
                g.json["textures"][0]["source"] = json!(7);
                g.glb_files("texture_source")
            },
            &["image|source|index|texture|range"],
        ),
        Case::error(
            "material_texture_missing",
            "the base colour texture index is 5; there is one texture",
            {
                let mut g = Gltf::textured_quad();
                g.json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["index"] =
                    json!(5);
                g.glb_files("material_texture")
            },
            &["texture|index|range"],
        ),
        Case::error(
            "texcoord_set_missing",
            "the base colour texture reads TEXCOORD_3, which no primitive has",
            {
                let mut g = Gltf::textured_quad();
                g.json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"] =
                    json!(3);
                g.glb_files("texcoord3")
            },
            &["texcoord|tex_coord|uv|coordinate"],
        )
        .error_or_warning(),
        Case::clean(
            "grey16_png",
            "a valid 16-bit single-channel 3x3 PNG (unusual but supported format)",
            quad_with_image(Some(png::png(&png::ihdr(3, 3, 16, 0), &{
                let mut raw = Vec::new();
                for y in 0..3u16 {
                    raw.push(0);
                    for x in 0..3u16 {
                        raw.extend_from_slice(&((x + 3 * y) * 7000).to_be_bytes());
                    }
                }
                raw
            })))
            .gltf_files("grey16"),
        ),
        Case::error(
            "image_uri_non_utf8_escape",
            "images[0].uri is tex%FF%FE.png (percent escapes that are not UTF-8)",
            {
                let mut g = quad_with_image(Some(good.clone()));
                g.json["images"][0] = json!({"uri": "tex%FF%FE.png"});
                g.gltf_files("image_uri_latin1")
            },
            &["utf|percent|escape|uri|invalid|missing|not found|no such file"],
        )
        .error_or_warning(),
        Case::error(
            "image_both_uri_and_view",
            "images[0] has both a uri and a bufferView (spec: exactly one)",
            {
                let mut g = quad_with_embedded_image(&good, "image/png");
                g.json["images"][0]["uri"] = Value::from("tex.png");
                g.side_files.push(("tex.png".into(), good.clone()));
                g.glb_files("image_both")
            },
            &["uri|view|image"],
        )
        .tolerated(),
    ]
}
