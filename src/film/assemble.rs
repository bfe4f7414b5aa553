//! A frame cut into tiles for a render farm, and the tiles put back together exactly.
//!
//! - [`farm_tile`]: tile `I` of an `NX x NY` split, a rectangle of whole cells of the
//!   renderer's own tile grid (`RenderSettings::tile_size`), so a tile task renders the
//!   same internal tiles (and ray packets) as a full render does.
//! - [`assemble`]: reads crop EXRs (OpenEXR data windows inside one display window,
//!   "Technical Introduction to OpenEXR", *Data Window*), checks that they agree on the
//!   display window, channels (names, sample types, sampling) and metadata, that they
//!   cover the display window exactly once, and writes the full frame through
//!   `film::write_atomically` (via `exr::write_layer`). Samples are copied, never converted, so every channel
//!   of the result is bit-identical to a full render.
//!
//! Headers are all read and checked before any pixel data, so a bad set of tiles fails
//! fast; pixel data is then read one tile at a time (memory: the frame plus one tile).

use crate::raster::PixelRect;
use exr::meta::attribute::ChannelDescription;
use exr::meta::header::Header;
use exr::meta::MetaData;
use exr::prelude::*;
use std::path::{Path, PathBuf};
use std::result::Result;

/// The per-tile attribute that legitimately differs between tiles: the wall-clock time
/// of each task. The assembled frame stores the sum (the frame's total render time).
pub const RENDER_TIME_ATTRIBUTE: &str = "satrender.renderTime";

/// Largest frame assembled, in pixels: what `satrender render` accepts (it refuses more),
/// so a hostile header cannot make the coverage map and frame buffers exhaust memory.
pub const MAX_FRAME_PIXELS: usize = 1 << 26;

/// Errors of splitting a frame into tiles and assembling them.
#[derive(Debug, thiserror::Error)]
pub enum AssembleError {
    /// `--tile I --tiles NX,NY` does not name a tile.
    #[error("{0}")]
    BadSplit(String),
    /// No tile files were given.
    #[error("no tiles to assemble")]
    NoTiles,
    /// A tile could not be read (missing, truncated, not an EXR).
    #[error("{file}: {message}")]
    Read {
        /// The tile.
        file: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A tile does not fit with the first one.
    #[error("{file}: {message}")]
    Mismatch {
        /// The tile.
        file: PathBuf,
        /// How it differs.
        message: String,
    },
    /// Two tiles cover the same pixels.
    #[error("{file} overlaps {other}: both cover pixels {x0},{y0} to {x1},{y1} (exclusive)")]
    Overlap {
        /// The later tile.
        file: PathBuf,
        /// The earlier tile it overlaps.
        other: PathBuf,
        /// First column of the overlap.
        x0: i64,
        /// First row.
        y0: i64,
        /// One past the last column.
        x1: i64,
        /// One past the last row.
        y1: i64,
    },
    /// Pixels of the display window that no tile covers.
    #[error(
        "{count} pixels of the {width}x{height} frame are covered by no tile (a missing tile?), \
         within {x0},{y0} to {x1},{y1} (exclusive); pass --allow-gaps to leave them transparent"
    )]
    Gap {
        /// Uncovered pixels.
        count: u64,
        /// Frame width.
        width: usize,
        /// Frame height.
        height: usize,
        /// Bounding box of the uncovered pixels: first column.
        x0: i64,
        /// First row.
        y0: i64,
        /// One past the last column.
        x1: i64,
        /// One past the last row.
        y1: i64,
    },
    /// The output could not be written.
    #[error(transparent)]
    Write(#[from] super::FilmError),
}

/// Tile `index` (row-major: `index = row * cols + column`) of a `cols x rows` split of a
/// `width x height` image whose render tiles are `grid` pixels square.
///
/// Tile boundaries fall on multiples of `grid` (column `k` of `cols` starts at cell
/// `floor(k * cells / cols)`), so tiles differ in size by at most one cell per axis and
/// every renderer tile lies inside one farm tile.
pub fn farm_tile(
    width: u32,
    height: u32,
    grid: u32,
    cols: u32,
    rows: u32,
    index: u32,
) -> Result<PixelRect, AssembleError> {
    let grid = grid.max(1);
    if cols == 0 || rows == 0 {
        return Err(AssembleError::BadSplit("--tiles needs at least 1x1 tiles".into()));
    }
    let count = u64::from(cols) * u64::from(rows);
    if u64::from(index) >= count {
        return Err(AssembleError::BadSplit(format!(
            "--tile {index} does not exist: --tiles {cols},{rows} has tiles 0 to {}",
            count - 1
        )));
    }
    let cells_x = width.div_ceil(grid);
    let cells_y = height.div_ceil(grid);
    if cols > cells_x || rows > cells_y {
        return Err(AssembleError::BadSplit(format!(
            "--tiles {cols},{rows} is finer than the {grid}-pixel render tiles of a \
             {width}x{height} image (at most {cells_x},{cells_y})"
        )));
    }
    let edge = |k: u32, parts: u32, cells: u32, side: u32| {
        let cell = u64::from(k) * u64::from(cells) / u64::from(parts);
        (cell * u64::from(grid)).min(u64::from(side)) as u32
    };
    let (col, row) = (index % cols, index / cols);
    Ok(PixelRect {
        x0: edge(col, cols, cells_x, width),
        x1: edge(col + 1, cols, cells_x, width),
        y0: edge(row, rows, cells_y, height),
        y1: edge(row + 1, rows, cells_y, height),
    })
}

/// What [`assemble`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct AssembleReport {
    /// Frame size (display window).
    pub width: usize,
    /// Frame height.
    pub height: usize,
    /// Channel names, in file order.
    pub channels: Vec<String>,
    /// Tiles read.
    pub tiles: usize,
    /// Display-window pixels no tile covered (non-zero only with `allow_gaps`).
    pub gap_pixels: u64,
}

/// A tile's header, read and checked before its pixels.
struct TileHeader {
    path: PathBuf,
    header: Header,
    /// Data window in display-window pixel coordinates, half-open.
    rect: [i64; 4],
}

fn read_error(path: &Path, message: impl std::fmt::Display) -> AssembleError {
    AssembleError::Read { file: path.to_path_buf(), message: message.to_string() }
}

fn mismatch(path: &Path, message: impl Into<String>) -> AssembleError {
    AssembleError::Mismatch { file: path.to_path_buf(), message: message.into() }
}

fn describe_exr_error(e: exr::error::Error) -> String {
    match e {
        exr::error::Error::Io(io) if io.kind() == std::io::ErrorKind::NotFound => {
            "no such file".into()
        }
        exr::error::Error::Io(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
            "truncated (the file ends before its pixel data does)".into()
        }
        exr::error::Error::Invalid(m) if m.contains("reference to missing bytes") => {
            format!("truncated or corrupt OpenEXR file ({m})")
        }
        other => format!("not a readable OpenEXR file: {other}"),
    }
}

fn read_header(path: &Path) -> Result<TileHeader, AssembleError> {
    let meta = MetaData::read_from_file(path, true)
        .map_err(|e| read_error(path, describe_exr_error(e)))?;
    let [header]: [Header; 1] = meta.headers.into_vec().try_into().map_err(|h: Vec<Header>| {
        read_error(path, format!("has {} parts; satrender tiles have exactly one", h.len()))
    })?;
    if header.deep {
        return Err(read_error(path, "deep data cannot be assembled"));
    }
    let display = header.shared_attributes.display_window;
    let pos = header.own_attributes.layer_position;
    let x0 = i64::from(pos.x()) - i64::from(display.position.x());
    let y0 = i64::from(pos.y()) - i64::from(display.position.y());
    let rect = [x0, y0, x0 + header.layer_size.x() as i64, y0 + header.layer_size.y() as i64];
    let (w, h) = (display.size.x() as i64, display.size.y() as i64);
    if display.size.x().checked_mul(display.size.y()).filter(|&n| n <= MAX_FRAME_PIXELS).is_none() {
        return Err(read_error(
            path,
            format!("display window {w}x{h} is larger than {MAX_FRAME_PIXELS} pixels"),
        ));
    }
    if rect[0] < 0 || rect[1] < 0 || rect[2] > w || rect[3] > h {
        return Err(mismatch(
            path,
            format!(
                "data window {},{} to {},{} is not inside its {w}x{h} display window",
                rect[0], rect[1], rect[2], rect[3]
            ),
        ));
    }
    Ok(TileHeader { path: path.to_path_buf(), header, rect })
}

fn window_text(b: &IntegerBounds) -> String {
    format!("{}x{} at {},{}", b.size.x(), b.size.y(), b.position.x(), b.position.y())
}

fn channel_text(c: &ChannelDescription) -> String {
    let ty = match c.sample_type {
        SampleType::F16 => "half",
        SampleType::F32 => "float",
        SampleType::U32 => "uint",
    };
    if c.sampling == Vec2(1, 1) {
        format!("{} ({ty})", c.name)
    } else {
        format!("{} ({ty}, sampling {}x{})", c.name, c.sampling.x(), c.sampling.y())
    }
}

/// How `b`'s channels differ from `a`'s (named `first`): missing, extra or retyped ones.
fn channel_difference(a: &Header, b: &Header, first: &str) -> String {
    let (la, lb) = (&a.channels.list, &b.channels.list);
    let find = |l: &[ChannelDescription], n: &Text| l.iter().find(|c| c.name == *n).cloned();
    let list = |v: Vec<String>| v.join(", ");
    let missing: Vec<String> =
        la.iter().filter(|c| find(lb, &c.name).is_none()).map(|c| c.name.to_string()).collect();
    let extra: Vec<String> =
        lb.iter().filter(|c| find(la, &c.name).is_none()).map(|c| c.name.to_string()).collect();
    let mut parts = Vec::new();
    if !missing.is_empty() {
        parts.push(format!("lacks channels {} that {first} has", list(missing)));
    }
    if !extra.is_empty() {
        parts.push(format!("has channels {} that {first} lacks", list(extra)));
    }
    let retyped: Vec<(String, String)> = lb
        .iter()
        .filter_map(|c| {
            find(la, &c.name).filter(|o| o != c).map(|o| (channel_text(c), channel_text(&o)))
        })
        .collect();
    if let Some((now, was)) = retyped.first() {
        let more = match retyped.len() {
            1 => String::new(),
            n => format!(" (and {} more channels)", n - 1),
        };
        parts.push(format!("has {now} where {first} has {was}{more}"));
    }
    if parts.is_empty() {
        parts.push(format!("channels differ from {first}'s"));
    }
    format!("{} (different --aov or --half?)", parts.join("; "))
}

/// An attribute value for a message: text quoted, numbers plain, the rest as `Debug`.
fn attribute_text(value: &AttributeValue) -> String {
    match value {
        AttributeValue::Text(t) => format!("\"{t}\""),
        AttributeValue::I32(i) => i.to_string(),
        AttributeValue::F32(f) => f.to_string(),
        AttributeValue::F64(f) => f.to_string(),
        other => format!("{other:?}"),
    }
}

/// Names the first difference of the pretty `Debug` forms of two headers (the standard
/// attributes have no other enumeration): the field of the first differing line.
fn first_difference(a: &impl std::fmt::Debug, b: &impl std::fmt::Debug) -> Option<String> {
    let (a, b) = (format!("{a:#?}"), format!("{b:#?}"));
    let (la, lb): (Vec<&str>, Vec<&str>) = (a.lines().collect(), b.lines().collect());
    let at = (0..la.len().max(lb.len())).find(|&i| la.get(i) != lb.get(i))?;
    let clean =
        |l: Option<&&str>| l.map_or("nothing", |l| l.trim().trim_end_matches(',')).to_string();
    // The nearest line at or above that starts a field (`name: value`).
    let field = la[..=at.min(la.len().saturating_sub(1))].iter().rev().find_map(|l| {
        let (name, _) = l.trim().split_once(": ")?;
        name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_').then_some(name)
    });
    Some(match field {
        Some(f) => {
            format!("'{f}' differs ({} instead of {})", clean(lb.get(at)), clean(la.get(at)))
        }
        None => format!("{} instead of {}", clean(lb.get(at)), clean(la.get(at))),
    })
}

/// Checks that `tile` agrees with `first` on everything but its data window and
/// render time.
fn check_agrees(first: &TileHeader, tile: &TileHeader) -> Result<(), AssembleError> {
    let (a, b) = (&first.header, &tile.header);
    let name = first.path.display();
    let (da, db) = (a.shared_attributes.display_window, b.shared_attributes.display_window);
    if da != db {
        return Err(mismatch(
            &tile.path,
            format!(
                "display window {} differs from {name}'s {}: tiles of different frames?",
                window_text(&db),
                window_text(&da)
            ),
        ));
    }
    if a.channels != b.channels {
        return Err(mismatch(&tile.path, channel_difference(a, b, &name.to_string())));
    }
    // Custom attributes: compared by name (OpenEXR attribute names are unique).
    let others = |h: &Header| {
        let mut all: Vec<(String, String)> = h
            .shared_attributes
            .other
            .iter()
            .chain(h.own_attributes.other.iter())
            .filter(|(k, _)| !(*k).eq(RENDER_TIME_ATTRIBUTE))
            .map(|(k, v)| (k.to_string(), attribute_text(v)))
            .collect();
        all.sort();
        all
    };
    let (oa, ob) = (others(a), others(b));
    for (key, value) in &oa {
        match ob.iter().find(|(k, _)| k == key) {
            None => {
                return Err(mismatch(
                    &tile.path,
                    format!("has no '{key}' attribute; {name} has {value}"),
                ))
            }
            Some((_, v)) if v != value => {
                return Err(mismatch(
                    &tile.path,
                    format!("attribute '{key}' is {v}, {name} has {value}"),
                ))
            }
            Some(_) => {}
        }
    }
    if let Some((key, value)) = ob.iter().find(|(k, _)| !oa.iter().any(|(ka, _)| ka == k)) {
        return Err(mismatch(
            &tile.path,
            format!("has attribute '{key}' ({value}) that {name} lacks"),
        ));
    }
    // Standard attributes (software, worldToCamera, pixel aspect, ...).
    let standard = |h: &Header| {
        let (mut own, mut shared) = (h.own_attributes.clone(), h.shared_attributes.clone());
        own.layer_position = Vec2(0, 0);
        own.other.clear();
        shared.other.clear();
        (own, shared)
    };
    if let Some(diff) = first_difference(&standard(a), &standard(b)) {
        return Err(mismatch(&tile.path, format!("header differs from {name}'s: {diff}")));
    }
    Ok(())
}

/// Reads `tiles`, checks them and writes the assembled frame to `output` atomically.
///
/// Errors name the tile at fault; on any error nothing is written. With `allow_gaps`,
/// pixels no tile covers are 0 in every channel (so alpha 0: transparent).
pub fn assemble(
    tiles: &[PathBuf],
    output: &Path,
    allow_gaps: bool,
) -> Result<AssembleReport, AssembleError> {
    let headers = tiles.iter().map(|p| read_header(p)).collect::<Result<Vec<_>, _>>()?;
    let first = headers.first().ok_or(AssembleError::NoTiles)?;
    for tile in &headers[1..] {
        check_agrees(first, tile)?;
    }
    let display = first.header.shared_attributes.display_window;
    let (width, height) = (display.size.x(), display.size.y());
    let gap_pixels = check_coverage(&headers, width, height, allow_gaps)?;

    let count = width * height;
    let mut frame: Vec<FlatSamples> = first
        .header
        .channels
        .list
        .iter()
        .map(|c| match c.sample_type {
            SampleType::F16 => FlatSamples::F16(vec![f16::ZERO; count]),
            SampleType::F32 => FlatSamples::F32(vec![0.0; count]),
            SampleType::U32 => FlatSamples::U32(vec![0; count]),
        })
        .collect();
    let mut render_seconds = 0.0f64;
    for tile in &headers {
        let layer = read_pixels(tile)?;
        if let Some(AttributeValue::F32(s)) =
            layer.attributes.other.get(&Text::from(RENDER_TIME_ATTRIBUTE))
        {
            render_seconds += f64::from(*s);
        }
        for (out, channel) in frame.iter_mut().zip(&layer.channel_data.list) {
            copy_rows(out, &channel.sample_data, tile.rect, width).ok_or_else(|| {
                mismatch(&tile.path, format!("channel {} has the wrong sample type", channel.name))
            })?;
        }
    }

    let header = &first.header;
    let mut attributes = header.own_attributes.clone();
    attributes.layer_position = display.position;
    if attributes.other.contains_key(&Text::from(RENDER_TIME_ATTRIBUTE)) {
        attributes
            .other
            .insert(Text::from(RENDER_TIME_ATTRIBUTE), AttributeValue::F32(render_seconds as f32));
    }
    let channels: Vec<AnyChannel<FlatSamples>> = header
        .channels
        .list
        .iter()
        .zip(frame)
        .map(|(c, samples)| AnyChannel {
            name: c.name.clone(),
            sample_data: samples,
            quantize_linearly: c.quantize_linearly,
            sampling: c.sampling,
        })
        .collect();
    let names = channels.iter().map(|c| c.name.to_string()).collect();
    let encoding = Encoding {
        compression: header.compression,
        blocks: match header.blocks {
            exr::meta::BlockDescription::ScanLines => Blocks::ScanLines,
            exr::meta::BlockDescription::Tiles(t) => Blocks::Tiles(t.tile_size),
        },
        line_order: header.line_order,
    };
    let layer = Layer::new(
        (width, height),
        attributes,
        encoding,
        AnyChannels { list: SmallVec::from_vec(channels) },
    );
    super::exr::write_layer(output, header.shared_attributes.clone(), layer)?;
    Ok(AssembleReport { width, height, channels: names, tiles: headers.len(), gap_pixels })
}

/// Marks which tile covers each pixel: overlaps are errors, gaps too unless allowed.
/// Returns the number of uncovered pixels.
fn check_coverage(
    tiles: &[TileHeader],
    width: usize,
    height: usize,
    allow_gaps: bool,
) -> Result<u64, AssembleError> {
    // owner[pixel] = 1 + index of the tile covering it (0: none).
    let mut owner = vec![0u32; width * height];
    for (i, tile) in tiles.iter().enumerate() {
        let [x0, y0, x1, y1] = tile.rect;
        for y in y0..y1 {
            let row = &mut owner[y as usize * width..][x0 as usize..x1 as usize];
            if let Some(&o) = row.iter().find(|&&o| o != 0) {
                let other = &tiles[o as usize - 1];
                let [ox0, oy0, ox1, oy1] = other.rect;
                return Err(AssembleError::Overlap {
                    file: tile.path.clone(),
                    other: other.path.clone(),
                    x0: x0.max(ox0),
                    y0: y0.max(oy0),
                    x1: x1.min(ox1),
                    y1: y1.min(oy1),
                });
            }
            row.fill(i as u32 + 1);
        }
    }
    let mut count = 0u64;
    let mut bounds = [i64::MAX, i64::MAX, i64::MIN, i64::MIN];
    for (i, _) in owner.iter().enumerate().filter(|(_, &o)| o == 0) {
        let (x, y) = ((i % width) as i64, (i / width) as i64);
        count += 1;
        bounds = [bounds[0].min(x), bounds[1].min(y), bounds[2].max(x + 1), bounds[3].max(y + 1)];
    }
    if count > 0 && !allow_gaps {
        let [x0, y0, x1, y1] = bounds;
        return Err(AssembleError::Gap { count, width, height, x0, y0, x1, y1 });
    }
    Ok(count)
}

/// Reads a tile's pixels and checks they are what its header promised.
fn read_pixels(tile: &TileHeader) -> Result<Layer<AnyChannels<FlatSamples>>, AssembleError> {
    let path = &tile.path;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .pedantic()
        .from_file(path)
        .map_err(|e| read_error(path, describe_exr_error(e)))?;
    let layer = image.layer_data;
    let area = tile.header.layer_size.area();
    let names_match = layer.channel_data.list.len() == tile.header.channels.list.len()
        && layer
            .channel_data
            .list
            .iter()
            .zip(&tile.header.channels.list)
            .all(|(c, d)| c.name == d.name);
    if !names_match || layer.size != tile.header.layer_size {
        return Err(read_error(path, "pixel data does not match its header"));
    }
    if let Some(c) = layer.channel_data.list.iter().find(|c| c.sample_data.len() != area) {
        return Err(read_error(
            path,
            format!("channel {} has {} samples, expected {area}", c.name, c.sample_data.len()),
        ));
    }
    Ok(layer)
}

/// Copies a tile's samples (row-major over `rect`) into the frame (row-major,
/// `width` wide). `None` if the sample types differ.
fn copy_rows(
    out: &mut FlatSamples,
    tile: &FlatSamples,
    rect: [i64; 4],
    width: usize,
) -> Option<()> {
    fn copy<T: Copy>(out: &mut [T], tile: &[T], rect: [i64; 4], width: usize) {
        let [x0, y0, x1, _] = rect;
        let w = (x1 - x0) as usize;
        for (r, row) in tile.chunks_exact(w).enumerate() {
            let start = (y0 as usize + r) * width + x0 as usize;
            out[start..start + w].copy_from_slice(row);
        }
    }
    match (out, tile) {
        (FlatSamples::F16(o), FlatSamples::F16(t)) => copy(o, t, rect, width),
        (FlatSamples::F32(o), FlatSamples::F32(t)) => copy(o, t, rect, width),
        (FlatSamples::U32(o), FlatSamples::U32(t)) => copy(o, t, rect, width),
        _ => return None,
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn farm_tiles_partition_the_image_on_the_render_grid() {
        for (w, h, cols, rows) in
            [(100, 60, 3, 2), (1920, 1080, 2, 2), (17, 16, 2, 1), (5, 3, 1, 1)]
        {
            let mut covered = vec![0u8; (w * h) as usize];
            for i in 0..cols * rows {
                let t = farm_tile(w, h, 16, cols, rows, i).unwrap();
                assert!(t.area() > 0, "{w}x{h} {cols}x{rows} tile {i} is empty");
                assert_eq!(t.x0 % 16, 0);
                assert_eq!(t.y0 % 16, 0);
                assert!(t.x1.is_multiple_of(16) || t.x1 == w, "{t:?}");
                assert!(t.y1.is_multiple_of(16) || t.y1 == h, "{t:?}");
                for y in t.y0..t.y1 {
                    for x in t.x0..t.x1 {
                        covered[(y * w + x) as usize] += 1;
                    }
                }
            }
            assert!(covered.iter().all(|&c| c == 1), "{w}x{h} {cols}x{rows}");
        }
        // 100 px = 7 cells of 16: columns of 2, 2 and 3 cells, row-major indices.
        assert_eq!(
            farm_tile(100, 60, 16, 3, 2, 4).unwrap(),
            PixelRect { x0: 32, y0: 32, x1: 64, y1: 60 }
        );
        assert_eq!(
            farm_tile(100, 60, 16, 3, 2, 2).unwrap(),
            PixelRect { x0: 64, y0: 0, x1: 100, y1: 32 }
        );
        assert!(farm_tile(100, 60, 16, 3, 2, 6).is_err());
        assert!(farm_tile(100, 60, 16, 8, 1, 0).is_err(), "more columns than render tiles");
        assert!(farm_tile(100, 60, 16, 0, 2, 0).is_err());
    }

    fn write_tile(path: &Path, window: PixelRect, world_to_camera: glam::Mat4, seconds: f64) {
        let mut film = super::super::Film::new(8, 4, window);
        for y in window.y0..window.y1 {
            for x in window.x0..window.x1 {
                let v = (y * 8 + x) as f32;
                let p = super::super::FilmPixel {
                    rgba: glam::Vec4::new(v, v + 0.5, -v, 1.0),
                    surface: super::super::VisibleSurface {
                        depth: v * 3.0,
                        ..super::super::VisibleSurface::BACKGROUND
                    },
                    ..Default::default()
                };
                film.set(x, y, p);
            }
        }
        let options = super::super::exr::ExrOptions {
            aovs: vec![super::super::Aov::Depth],
            half: false,
            spp: 1,
            render_seconds: seconds,
            world_to_camera,
            extra: vec![("filter".into(), "sat".into())],
            compression: Default::default(),
        };
        super::super::exr::write_exr(&film, path, &options).unwrap();
    }

    #[test]
    fn assembles_exactly_and_names_the_differing_header_field() {
        let dir = tempfile::tempdir().unwrap();
        let left = PixelRect { x0: 0, y0: 0, x1: 4, y1: 4 };
        let right = PixelRect { x0: 4, y0: 0, x1: 8, y1: 4 };
        let (a, b, c) =
            (dir.path().join("a.exr"), dir.path().join("b.exr"), dir.path().join("c.exr"));
        write_tile(&a, left, glam::Mat4::IDENTITY, 1.5);
        write_tile(&b, right, glam::Mat4::IDENTITY, 2.0);
        write_tile(&c, right, glam::Mat4::from_translation(glam::Vec3::X), 2.0);
        let out = dir.path().join("frame.exr");
        let report = assemble(&[b.clone(), a.clone()], &out, false).unwrap();
        assert_eq!((report.width, report.height, report.gap_pixels), (8, 4, 0));
        let img = crate::film::exr::read_all(&out).unwrap();
        let z = img.layer_data.channel_data.list.iter().find(|ch| ch.name == *"Z").unwrap();
        let z: Vec<f32> = z.sample_data.values_as_f32().collect();
        assert_eq!(z, (0..32).map(|i| i as f32 * 3.0).collect::<Vec<_>>());
        assert_eq!(
            img.layer_data.attributes.other.get(&Text::from(RENDER_TIME_ATTRIBUTE)),
            Some(&AttributeValue::F32(3.5)),
            "sum of the tiles' render times"
        );
        let err = assemble(&[a, c], &dir.path().join("bad.exr"), false).unwrap_err().to_string();
        assert!(err.contains("c.exr") && err.contains("world_to_camera"), "{err}");
        assert!(!dir.path().join("bad.exr").exists());
    }
}
