//! OpenEXR output through the `exr` crate: one part, beauty `R,G,B,A` plus AOVs.
//!
//! - Data window = the film's window (the `--crop` region), display window = the full
//!   image, so a render-farm manager can assemble crops.
//! - Channels and their values come from the AOV schema ([`super::aov`]).
//! - `half`: beauty and the colour-like AOVs (`Albedo`, `N`) are stored as f16 after
//!   clamping to the finite half range (+-65504); data AOVs (`Z`, `uv`,
//!   `footprint.size`, `bundle.case`, `aa.samples`) always stay f32, where half
//!   precision would destroy them.
//! - Metadata: `software`, `worldToCamera` (OpenEXR's convention: left-handed camera
//!   space with +Z the viewing direction, row-vector matrix), and the custom
//!   attributes `satrender.spp` (int), `satrender.renderTime` (seconds, float) plus
//!   any extra text attributes (filter, backend, scene).
//! - Layout: scan lines, increasing Y (what compositing readers stream fastest; tiles
//!   only pay off for random access into huge images). Compression is chosen with
//!   [`ExrCompression`]: ZIP over 16-line blocks by default (lossless), PIZ (lossless
//!   wavelet, 32-line blocks, good on noisy renders), DWAA (lossy DCT over 32-line blocks;
//!   OpenEXR's DWA compresses only channels it classifies as colour — `R`, `G`, `B`
//!   and the like — lossily and the others losslessly) or none.

use super::aov::{Channel, BEAUTY};
use super::{write_atomically, Aov, Film, FilmError};
use exr::prelude::*;
use glam::{Mat4, Vec3};
use std::path::Path;

/// What goes into the file besides the beauty.
#[derive(Clone, Debug)]
pub struct ExrOptions {
    /// AOV groups to write.
    pub aovs: Vec<Aov>,
    /// Store beauty and colour AOVs as half floats.
    pub half: bool,
    /// Samples per pixel.
    pub spp: u32,
    /// Render time in seconds.
    pub render_seconds: f64,
    /// World-to-camera in glTF's convention (camera looks down -Z).
    pub world_to_camera: Mat4,
    /// Extra `satrender.<key>` text attributes.
    pub extra: Vec<(String, String)>,
    /// Compression of the scan-line blocks.
    pub compression: ExrCompression,
}

/// Compression of the written file (OpenEXR's names).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum ExrCompression {
    /// Deflate over 16 scan lines (lossless; the default).
    #[default]
    Zip,
    /// Wavelet + Huffman over 32 scan lines (lossless).
    Piz,
    /// DCT over 32 scan lines (lossy for colour channels, default quality 45).
    Dwaa,
    /// Uncompressed.
    None,
}

impl ExrCompression {
    fn to_exr(self) -> Compression {
        match self {
            Self::Zip => Compression::ZIP16,
            Self::Piz => Compression::PIZ,
            Self::Dwaa => Compression::DWAA(None),
            Self::None => Compression::Uncompressed,
        }
    }
}

/// Software name written to the file.
pub const SOFTWARE: &str = concat!("satrender ", env!("CARGO_PKG_VERSION"));

/// Clamps to the finite half-float range (NaN becomes 0).
fn clamp_half(v: f32) -> f32 {
    if v.is_nan() {
        0.0
    } else {
        v.clamp(-65504.0, 65504.0)
    }
}

fn channel(c: &Channel, half: bool, film: &Film) -> AnyChannel<FlatSamples> {
    let values = film.pixels().map(|p| (c.get)(&p));
    let samples = if half && c.half {
        FlatSamples::F16(values.map(|v| f16::from_f32(clamp_half(v))).collect())
    } else {
        FlatSamples::F32(values.collect())
    };
    AnyChannel::new(c.name, samples)
}

/// The OpenEXR `worldToCamera` for a glTF-convention world-to-camera matrix: flip Z
/// (OpenEXR's camera space is left-handed, looking down +Z), then lay it out
/// row-vector style (`to_cols_array` of the column-vector matrix is exactly that).
pub fn exr_world_to_camera(world_to_camera: Mat4) -> [f32; 16] {
    (Mat4::from_scale(Vec3::new(1.0, 1.0, -1.0)) * world_to_camera).to_cols_array()
}

/// Writes `film` to `path` (temporary file + rename).
pub fn write_exr(
    film: &Film,
    path: &Path,
    options: &ExrOptions,
) -> std::result::Result<(), FilmError> {
    let w = film.window;
    if w.area() == 0 {
        return Err(FilmError::Encode {
            path: path.display().to_string(),
            message: "empty image".into(),
        });
    }
    if !film.keeps_aovs() && !options.aovs.is_empty() {
        return Err(FilmError::Encode {
            path: path.display().to_string(),
            message: "AOVs requested from a film rendered without them (RenderSettings::aovs)"
                .into(),
        });
    }
    let list: Vec<AnyChannel<FlatSamples>> = BEAUTY
        .iter()
        .chain(options.aovs.iter().flat_map(|a| a.channels()))
        .map(|c| channel(c, options.half, film))
        .collect();
    let mut attrs = LayerAttributes {
        layer_position: Vec2(w.x0 as i32, w.y0 as i32),
        software_name: Some(Text::from(SOFTWARE)),
        world_to_camera: Some(exr_world_to_camera(options.world_to_camera)),
        ..LayerAttributes::default()
    };
    attrs.other.insert(
        Text::from("satrender.spp"),
        AttributeValue::I32(options.spp.min(i32::MAX as u32) as i32),
    );
    attrs.other.insert(
        Text::from("satrender.renderTime"),
        AttributeValue::F32(options.render_seconds as f32),
    );
    for (k, v) in &options.extra {
        if let (Some(key), Some(val)) =
            (Text::new_or_none(format!("satrender.{k}")), Text::new_or_none(v))
        {
            attrs.other.insert(key, AttributeValue::Text(val));
        }
    }
    // Scan lines in increasing Y (not the crate's default 64x64 tiles).
    let encoding = Encoding {
        compression: options.compression.to_exr(),
        blocks: Blocks::ScanLines,
        line_order: LineOrder::Increasing,
    };
    let layer = Layer::new(
        (w.width() as usize, w.height() as usize),
        attrs,
        encoding,
        AnyChannels::sort(SmallVec::from_vec(list)),
    );
    let display = IntegerBounds::from_dimensions((film.width as usize, film.height as usize));
    let image = Image::new(ImageAttributes::new(display), layer);
    write_atomically(path, |tmp| {
        image.write().to_file(tmp).map_err(|e| FilmError::Encode {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::film::{FilmPixel, VisibleSurface};
    use crate::raster::PixelRect;
    use glam::Vec4;

    #[test]
    fn writes_and_reads_back_channels_and_window() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.exr");
        let mut film = Film::new(8, 6, PixelRect { x0: 2, y0: 1, x1: 5, y1: 3 });
        film.set(
            3,
            2,
            FilmPixel {
                rgba: Vec4::new(1e6, 0.5, 0.25, 1.0),
                surface: VisibleSurface { depth: 7.0, ..VisibleSurface::BACKGROUND },
                ..FilmPixel::default()
            },
        );
        let opts = ExrOptions {
            aovs: vec![Aov::Depth, Aov::Normal],
            half: true,
            spp: 4,
            render_seconds: 1.5,
            world_to_camera: Mat4::IDENTITY,
            extra: vec![("filter".into(), "sat".into())],
            compression: ExrCompression::Zip,
        };
        write_exr(&film, &path, &opts).unwrap();
        let img = read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .all_layers()
            .all_attributes()
            .from_file(&path)
            .unwrap();
        assert_eq!(img.attributes.display_window.size, Vec2(8, 6));
        let layer = &img.layer_data[0];
        assert_eq!(layer.size, Vec2(3, 2));
        assert_eq!(layer.attributes.layer_position, Vec2(2, 1));
        let names: Vec<String> =
            layer.channel_data.list.iter().map(|c| c.name.to_string()).collect();
        assert_eq!(names, ["A", "B", "G", "N.X", "N.Y", "N.Z", "R", "Z"]);
        let r = layer.channel_data.list.iter().find(|c| c.name == *"R").unwrap();
        let FlatSamples::F16(r) = &r.sample_data else { panic!("half") };
        assert_eq!(r[4].to_f32(), 65504.0, "clamped to half range");
        let z = layer.channel_data.list.iter().find(|c| c.name == *"Z").unwrap();
        let FlatSamples::F32(z) = &z.sample_data else { panic!("f32 depth") };
        assert_eq!(z[4], 7.0);
        assert!(matches!(
            layer.attributes.other.get(&Text::from("satrender.spp")),
            Some(AttributeValue::I32(4))
        ));
        // Only the final file remains.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    /// Every `--compression` writes scan-line blocks with that compression, and reads
    /// back with its channels: exact for the lossless ones, close for DWAA's colour and
    /// exact for its data channel `Z` (DWA leaves channels it does not classify as
    /// colour lossless).
    #[test]
    fn every_compression_writes_scanlines_that_read_back() {
        let dir = tempfile::tempdir().unwrap();
        let (w, h) = (37u32, 45u32);
        let mut film = Film::new(w, h, PixelRect::full(w, h));
        for y in 0..h {
            for x in 0..w {
                let v = ((x * 7 + y * 13) % 17) as f32 / 16.0;
                let p = FilmPixel {
                    rgba: Vec4::new(v, 0.5 * v + 0.25, 1.0 - v, 1.0),
                    surface: VisibleSurface {
                        depth: 1.0 + (x * h + y) as f32 * 0.37,
                        ..VisibleSurface::BACKGROUND
                    },
                    ..FilmPixel::default()
                };
                film.set(x, y, p);
            }
        }
        let cases = [
            (ExrCompression::Zip, Compression::ZIP16),
            (ExrCompression::Piz, Compression::PIZ),
            (ExrCompression::Dwaa, Compression::DWAA(None)),
            (ExrCompression::None, Compression::Uncompressed),
        ];
        for (choice, expect) in cases {
            let path = dir.path().join(format!("{choice:?}.exr"));
            let opts = ExrOptions {
                aovs: vec![Aov::Depth],
                half: false,
                spp: 1,
                render_seconds: 0.0,
                world_to_camera: Mat4::IDENTITY,
                extra: vec![],
                compression: choice,
            };
            write_exr(&film, &path, &opts).unwrap();
            let meta = MetaData::read_from_file(&path, false).unwrap();
            let header = &meta.headers[0];
            assert_eq!(header.blocks, exr::meta::BlockDescription::ScanLines, "{choice:?}");
            assert_eq!(header.line_order, LineOrder::Increasing, "{choice:?}");
            assert!(
                std::mem::discriminant(&header.compression) == std::mem::discriminant(&expect),
                "{choice:?}: {:?}",
                header.compression
            );
            let img = read()
                .no_deep_data()
                .largest_resolution_level()
                .all_channels()
                .first_valid_layer()
                .all_attributes()
                .from_file(&path)
                .unwrap();
            let channels = &img.layer_data.channel_data.list;
            let names: Vec<String> = channels.iter().map(|c| c.name.to_string()).collect();
            assert_eq!(names, ["A", "B", "G", "R", "Z"], "{choice:?}");
            let get = |name: &str| -> Vec<f32> {
                let c = channels.iter().find(|c| c.name == *name).unwrap();
                c.sample_data.values_as_f32().collect()
            };
            let lossy = choice == ExrCompression::Dwaa;
            for (name, want) in [
                ("R", film.pixels().map(|p| p.rgba.x).collect::<Vec<_>>()),
                ("Z", film.pixels().map(|p| p.surface.depth).collect()),
            ] {
                let got = get(name);
                assert_eq!(got.len(), want.len());
                let worst =
                    got.iter().zip(&want).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
                let tolerance = if lossy && name == "R" { 0.05 } else { 0.0 };
                assert!(worst <= tolerance, "{choice:?} {name}: worst error {worst}");
            }
        }
    }
}
