//! Images (spec 3.8.3) and samplers (3.8.4): each image (PNG, JPEG, or KTX2 through
//! `ktx2`) fetched and decoded once per colour space, all in parallel (rayon), sRGB slots converted to linear 16-bit, and
//! the decoded size checked against the limit from the image header before any
//! pixel is decompressed (a small PNG can declare gigapixels).

use super::buffers::Buffers;
use super::error::{Diag, SceneError};
use super::ktx2;
use super::materials::TextureKey;
use super::srgb;
use super::uri::{self, Resolved};
use crate::scene::{AlphaMode, Material};
use crate::texture::{
    ChannelMask, ColorSpace, MagFilter, MinFilter, Sampler, Store, TexelImage, Texels, Texture,
    WrapMode,
};
use bytemuck::Pod;
use gltf::json::texture as gt;
use gltf::json::validation::Checked;
use gltf::json::Root;
use image::{ColorType, ImageDecoder, ImageFormat, ImageReader};
use rayon::prelude::*;
use std::io::Cursor;
use std::path::PathBuf;
use std::sync::Arc;

/// What fetching and decoding one image gave.
enum Outcome {
    Decoded(TexelImage),
    /// The image file does not exist.
    Missing(PathBuf),
}

/// A readable label for `images[index]`: its name, else its URI, else the path.
fn label(root: &Root, index: usize) -> String {
    let img = &root.images[index];
    match (&img.name, &img.uri) {
        (Some(n), _) => format!("images[{index}] '{n}'"),
        (None, Some(u)) if !u.starts_with("data:") => format!("images[{index}] '{u}'"),
        _ => format!("images[{index}]"),
    }
}

fn fetch(
    root: &Root,
    buffers: &Buffers<'_>,
    index: usize,
    base: Option<uri::Base<'_>>,
    max_bytes: u64,
    diag: &Diag,
) -> Result<Result<Vec<u8>, PathBuf>, SceneError> {
    let img = &root.images[index];
    let path = format!("images[{index}]");
    match (&img.uri, img.buffer_view) {
        (Some(u), _) => match uri::resolve(u, base, &format!("{path}.uri"), max_bytes, diag)? {
            Resolved::Data { bytes, .. } => Ok(Ok(bytes)),
            Resolved::File(file) => match uri::read_file(&file, &path, max_bytes, diag) {
                Ok(bytes) => Ok(Ok(bytes)),
                Err(SceneError::Io { source, .. })
                    if source.kind() == std::io::ErrorKind::NotFound =>
                {
                    Ok(Err(file))
                }
                Err(e) => Err(e),
            },
        },
        (None, Some(view)) => {
            Ok(Ok(buffers.view(root, view.value(), &format!("{path}.bufferView"), diag)?.to_vec()))
        }
        (None, None) => Err(diag.json(path, "image has neither uri nor bufferView")),
    }
}

/// Decodes `bytes`; the result keeps the file's channel count and bit depth, with
/// sRGB colour channels converted to linear 16-bit.
fn decode(
    bytes: &[u8],
    color_space: ColorSpace,
    what: &str,
    max_bytes: u64,
    diag: &Diag,
) -> Result<TexelImage, SceneError> {
    let bad = |m: String| diag.invalid(format!("{what}: {m}"));
    if ktx2::is_ktx2(bytes) {
        let img = ktx2::decode(bytes, max_bytes)
            .map_err(|m| bad(format!("KTX2 image (KHR_texture_basisu): {m}")))?;
        let channels = if img.has_alpha { 4 } else { 3 };
        let data: Store<u8> = if img.has_alpha {
            img.texels.into()
        } else {
            let mut rgb = Store::zeroed(img.texels.len() / 4 * 3);
            for (o, t) in rgb.chunks_exact_mut(3).zip(img.texels.chunks_exact(4)) {
                o.copy_from_slice(&t[..3]);
            }
            rgb
        };
        let texels = eight(data, usize::from(channels), color_space == ColorSpace::Srgb);
        return Ok(TexelImage { width: img.width, height: img.height, channels, texels });
    }
    let mut reader = ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| bad(format!("cannot read image: {e}")))?;
    match reader.format() {
        Some(ImageFormat::Png | ImageFormat::Jpeg) => {}
        other => {
            return Err(bad(format!(
                "{} images are not supported (only PNG, JPEG and KTX2 with Basis Universal)",
                other.map_or_else(|| "an unknown format".to_owned(), |f| format!("{f:?}"))
            )))
        }
    }
    // Limits are applied after our own size check, so an oversized image gets the
    // loader's message rather than the decoder's.
    reader.no_limits();
    let mut decoder = reader.into_decoder().map_err(|e| bad(format!("cannot decode: {e}")))?;
    let (w, h) = decoder.dimensions();
    let ct = decoder.color_type();
    let channels = u64::from(ct.channel_count());
    let stored_bytes_per_channel =
        match (color_space, ct.bytes_per_pixel() as u64 / channels.max(1)) {
            (ColorSpace::Srgb, 1) => 2,
            (_, b) => b,
        };
    let texels = u64::from(w).saturating_mul(u64::from(h));
    let decoded = texels.saturating_mul(u64::from(ct.bytes_per_pixel()));
    let stored = texels.saturating_mul(channels * stored_bytes_per_channel);
    let need = decoded.max(stored);
    if need > max_bytes {
        return Err(diag.too_large(
            format!("{what} ({w}x{h}, {} channels)", channels),
            need,
            max_bytes,
        ));
    }
    if w == 0 || h == 0 {
        return Err(bad(format!("image is {w}x{h}")));
    }
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(max_bytes);
    decoder.set_limits(limits).map_err(|e| bad(format!("cannot decode: {e}")))?;
    let srgb = color_space == ColorSpace::Srgb;
    let c = usize::from(ct.channel_count());
    let cannot = |e: String| bad(format!("cannot decode: {e}"));
    let texels = match ct {
        ColorType::L8 | ColorType::La8 | ColorType::Rgb8 | ColorType::Rgba8 => {
            eight(read_texels(decoder).map_err(cannot)?, c, srgb)
        }
        ColorType::L16 | ColorType::La16 | ColorType::Rgb16 | ColorType::Rgba16 => {
            sixteen(read_texels(decoder).map_err(cannot)?, c, srgb)
        }
        // PNG and JPEG decode to 8- or 16-bit integer texels only; anything else would
        // be a decoder this loader does not know, and it says so.
        other => return Err(bad(format!("decodes to {other:?} texels, which are not supported"))),
    };
    Ok(TexelImage { width: w, height: h, channels: ct.channel_count(), texels })
}

/// All of a decoder's texels, decoded straight into a [`Store`] (mapped when large, so
/// that the image's memory goes back to the system when it is dropped). 16-bit data
/// comes in native byte order (`ImageDecoder::read_image`).
fn read_texels<T: Pod>(decoder: impl ImageDecoder) -> Result<Store<T>, String> {
    let size = std::mem::size_of::<T>();
    let bytes = decoder.total_bytes();
    let len = usize::try_from(bytes / size as u64).map_err(|_| format!("{bytes} bytes"))?;
    if len as u64 * size as u64 != bytes {
        // `read_image` panics on a buffer of another size: refuse instead.
        return Err(format!("{bytes} bytes are not whole {size}-byte texel channels"));
    }
    let mut store = Store::<T>::zeroed(len);
    decoder.read_image(bytemuck::cast_slice_mut(&mut store[..])).map_err(|e| e.to_string())?;
    Ok(store)
}

fn eight(data: Store<u8>, channels: usize, srgb: bool) -> Texels {
    if srgb {
        Texels::U16(srgb::decode_u8(&data, channels))
    } else {
        Texels::U8(data)
    }
}

fn sixteen(data: Store<u16>, channels: usize, srgb: bool) -> Texels {
    if srgb {
        Texels::U16(srgb::decode_u16(&data, channels))
    } else {
        Texels::U16(data)
    }
}

/// The sampler of `samplers[index]` (default sampler for `None`).
fn sampler(root: &Root, index: Option<usize>, diag: &Diag) -> Result<Sampler, SceneError> {
    let Some(i) = index else { return Ok(Sampler::default()) };
    let s = &root.samplers[i];
    let path = format!("samplers[{i}]");
    let wrap = |w: &Checked<gt::WrappingMode>, field: &str| match w {
        Checked::Valid(gt::WrappingMode::Repeat) => Ok(WrapMode::Repeat),
        Checked::Valid(gt::WrappingMode::MirroredRepeat) => Ok(WrapMode::MirroredRepeat),
        Checked::Valid(gt::WrappingMode::ClampToEdge) => Ok(WrapMode::ClampToEdge),
        Checked::Invalid => Err(diag.json(format!("{path}.{field}"), "not a valid wrap mode")),
    };
    let mag_filter = match s.mag_filter {
        None => None,
        Some(Checked::Valid(gt::MagFilter::Nearest)) => Some(MagFilter::Nearest),
        Some(Checked::Valid(gt::MagFilter::Linear)) => Some(MagFilter::Linear),
        Some(Checked::Invalid) => {
            return Err(diag.json(format!("{path}.magFilter"), "not a valid filter"))
        }
    };
    let min_filter = match s.min_filter {
        None => None,
        Some(Checked::Valid(f)) => Some(match f {
            gt::MinFilter::Nearest => MinFilter::Nearest,
            gt::MinFilter::Linear => MinFilter::Linear,
            gt::MinFilter::NearestMipmapNearest => MinFilter::NearestMipmapNearest,
            gt::MinFilter::LinearMipmapNearest => MinFilter::LinearMipmapNearest,
            gt::MinFilter::NearestMipmapLinear => MinFilter::NearestMipmapLinear,
            gt::MinFilter::LinearMipmapLinear => MinFilter::LinearMipmapLinear,
        }),
        Some(Checked::Invalid) => {
            return Err(diag.json(format!("{path}.minFilter"), "not a valid filter"))
        }
    };
    Ok(Sampler {
        wrap_s: wrap(&s.wrap_s, "wrapS")?,
        wrap_t: wrap(&s.wrap_t, "wrapT")?,
        mag_filter,
        min_filter,
    })
}

/// The values each texture key is read for by `materials` (whose texture references
/// still index `keys`), as shading reads them (`shading::material::evaluate`, spec
/// 3.9): base colour RGB, and A unless the material is OPAQUE (alpha is then ignored,
/// 3.9.4); G and B of metallic-roughness; RGB of normal and emissive maps; R of
/// occlusion.
fn channels_read(materials: &[Material], keys: usize) -> Vec<ChannelMask> {
    let mut used = vec![ChannelMask::NONE; keys];
    let mut mark = |t: &Option<crate::scene::TextureRef>, m: ChannelMask| {
        if let Some(u) = t.as_ref().and_then(|t| used.get_mut(t.texture)) {
            *u = u.union(m);
        }
    };
    for m in materials {
        let alpha =
            if m.alpha_mode == AlphaMode::Opaque { ChannelMask::NONE } else { ChannelMask::A };
        mark(&m.base_color_texture, ChannelMask::RGB.union(alpha));
        mark(&m.metallic_roughness_texture, ChannelMask::METAL_ROUGH);
        // Read as a normal map: its slope moments give the filtered normal and feed
        // LEAN mapping (texture::moments, shading::specular_aa).
        mark(&m.normal_texture, ChannelMask::NORMAL_MAP);
        mark(&m.occlusion_texture, ChannelMask::R);
        mark(&m.emissive_texture, ChannelMask::RGB);
        // Extensions: KHR_materials_specular strength A, colour RGB; the
        // specular-glossiness texture RGB + A; clearcoat R, its roughness G, its
        // normal map RGB; sheen colour RGB, sheen roughness A; transmission R.
        mark(&m.specular.texture, ChannelMask::A);
        mark(&m.specular.color_texture, ChannelMask::RGB);
        if let Some(sg) = &m.specular_glossiness {
            mark(&sg.texture, ChannelMask::ALL);
        }
        if let Some(c) = &m.clearcoat {
            mark(&c.texture, ChannelMask::R);
            mark(&c.roughness_texture, ChannelMask::G);
            mark(&c.normal_texture, ChannelMask::RGB);
        }
        if let Some(s) = &m.sheen {
            mark(&s.color_texture, ChannelMask::RGB);
            mark(&s.roughness_texture, ChannelMask::A);
        }
        // KHR_materials_transmission: R.
        if let Some(t) = &m.transmission {
            mark(&t.texture, ChannelMask::R);
        }
    }
    used
}

/// Decodes every texture of `keys` (in parallel, each image once per colour space).
/// Returns one entry per key: the texture, or `None` when its image file is missing
/// (a warning naming it is recorded and the slot falls back to its factor).
/// `materials` reference the keys by index; they decide [`Texture::channels_used`].
pub(crate) fn load_textures(
    root: &Root,
    buffers: &Buffers<'_>,
    keys: &[TextureKey],
    materials: &[Material],
    base: Option<uri::Base<'_>>,
    max_bytes: u64,
    diag: &mut Diag,
) -> Result<Vec<Option<Arc<Texture>>>, SceneError> {
    let mut jobs: Vec<(usize, ColorSpace)> = Vec::new();
    for k in keys {
        let job = (k.image, k.color_space());
        if !jobs.contains(&job) {
            jobs.push(job);
        }
    }
    let shared: &Diag = diag;
    let outcomes: Vec<Result<Outcome, SceneError>> = jobs
        .par_iter()
        .map(|&(image, cs)| {
            let what = label(root, image);
            Ok(match fetch(root, buffers, image, base, max_bytes, shared)? {
                Ok(bytes) => Outcome::Decoded(decode(&bytes, cs, &what, max_bytes, shared)?),
                Err(path) => Outcome::Missing(path),
            })
        })
        .collect();
    let mut decoded: Vec<Option<TexelImage>> = Vec::with_capacity(jobs.len());
    for (&(image, _), outcome) in jobs.iter().zip(outcomes) {
        match outcome? {
            Outcome::Decoded(img) => decoded.push(Some(img)),
            Outcome::Missing(path) => {
                diag.warn(format!(
                    "{} is missing ({} not found); texture slots using it fall back to their factors",
                    label(root, image),
                    path.display()
                ))?;
                decoded.push(None);
            }
        }
    }
    // Hand each decoded image to the textures that use it: moved into the last, cloned
    // for the others (two samplers on one image).
    let mut uses = vec![0usize; jobs.len()];
    let job_of: Vec<usize> = keys
        .iter()
        .map(|k| jobs.iter().position(|&j| j == (k.image, k.color_space())).unwrap_or(0))
        .collect();
    for &j in &job_of {
        uses[j] += 1;
    }
    let used = channels_read(materials, keys.len());
    let mut out = Vec::with_capacity(keys.len());
    for ((k, &j), &channels_used) in keys.iter().zip(&job_of).zip(&used) {
        uses[j] -= 1;
        let image = if uses[j] == 0 { decoded[j].take() } else { decoded[j].clone() };
        let texture = match image {
            Some(image) => Some(Arc::new(Texture {
                name: root.images[k.image]
                    .name
                    .clone()
                    .or_else(|| {
                        root.images[k.image].uri.clone().filter(|u| !u.starts_with("data:"))
                    })
                    .unwrap_or_else(|| format!("images[{}]", k.image)),
                image,
                sampler: sampler(root, k.sampler, diag)?,
                source_color_space: k.color_space(),
                channels_used,
            })),
            None => None,
        };
        out.push(texture);
    }
    Ok(out)
}
