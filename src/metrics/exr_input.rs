//! Reading the beauty channels of an OpenEXR file.
//!
//! OpenEXR separates the *display window* (the image's extent) from each layer's
//! *data window* (the pixels actually stored, possibly smaller, offset or larger).
//! The result covers the display window: stored pixels are placed at their offset,
//! pixels outside the data window are transparent black (OpenEXR technical
//! introduction, "Data Window"), and stored pixels outside the display window are
//! dropped.

use super::{LinearImage, MetricsError};
use exr::prelude::{AnyChannel, AnyChannels, FlatSamples, Layer, ReadChannels, ReadLayers};
use std::path::Path;

type AnyImage = exr::prelude::Image<exr::prelude::Layers<AnyChannels<FlatSamples>>>;

/// The beauty channel names, in output order.
const BEAUTY: [&str; 4] = ["R", "G", "B", "A"];

/// Reads `R`, `G`, `B` and (if present) `A` of the first layer that has `R`, `G` and
/// `B`, preferring an unnamed layer.
pub fn read_beauty(path: &Path) -> Result<LinearImage, MetricsError> {
    let image = open(path)?;

    let has = |layer: &exr::prelude::Layer<exr::prelude::AnyChannels<FlatSamples>>, name: &str| {
        layer.channel_data.list.iter().any(|c| c.name.eq(name))
    };
    let rgb = |l: &_| BEAUTY[..3].iter().all(|n| has(l, n));
    let layer = image
        .layer_data
        .iter()
        .filter(|l| rgb(l))
        .min_by_key(|l| l.attributes.layer_name.is_some())
        .ok_or_else(|| {
            let found: Vec<String> = image
                .layer_data
                .iter()
                .flat_map(|l| {
                    let prefix = l.attributes.layer_name.as_ref().map(|n| format!("{n}."));
                    l.channel_data
                        .list
                        .iter()
                        .map(move |c| format!("{}{}", prefix.clone().unwrap_or_default(), c.name))
                })
                .collect();
            // Name the first beauty channel that no layer has, else R (no layer has all three).
            let channel = BEAUTY[..3]
                .iter()
                .copied()
                .find(|n| !image.layer_data.iter().any(|l| has(l, n)))
                .unwrap_or("R");
            MetricsError::MissingChannel {
                file: path.to_path_buf(),
                channel,
                found: if found.is_empty() { "none".into() } else { found.join(", ") },
            }
        })?;

    let place = Placement::new(path, &image, layer)?;
    let (width, height) = (place.width, place.height);
    let mut pixels = vec![[0.0f32; 4]; width * height];
    let mut has_alpha = false;
    for (c, name) in BEAUTY.iter().enumerate() {
        let Some(channel) = layer.channel_data.list.iter().find(|ch| ch.name.eq(name)) else {
            continue;
        };
        has_alpha |= c == 3;
        check_samples(path, channel, place.data_w, place.data_h)?;
        for (i, value) in channel.sample_data.values_as_f32().enumerate() {
            if let Some(at) = place.index(i) {
                pixels[at][c] = value;
            }
        }
    }
    if !has_alpha {
        // Opaque where data exists; outside the data window stays transparent black.
        for i in 0..place.data_w * place.data_h {
            if let Some(at) = place.index(i) {
                pixels[at][3] = 1.0;
            }
        }
    }
    let clip = |offset: i64, len: usize, full: usize| {
        (offset.clamp(0, full as i64)..(offset + len as i64).clamp(0, full as i64)).count()
    };
    let stored =
        clip(place.offset_x, place.data_w, width) * clip(place.offset_y, place.data_h, height);
    let mut image =
        LinearImage::from_pixels(&path.display().to_string(), width, height, pixels, has_alpha)
            .ok_or_else(|| MetricsError::Empty(path.display().to_string()))?;
    image.stored_pixels = stored;
    Ok(image)
}

/// Where a layer's stored samples land in its image's display window.
struct Placement {
    width: usize,
    height: usize,
    data_w: usize,
    data_h: usize,
    offset_x: i64,
    offset_y: i64,
}

impl Placement {
    fn new(
        path: &Path,
        image: &AnyImage,
        layer: &Layer<AnyChannels<FlatSamples>>,
    ) -> Result<Self, MetricsError> {
        let display = image.attributes.display_window;
        let (width, height) = (display.size.x(), display.size.y());
        if width.checked_mul(height).is_none() {
            return Err(MetricsError::Read {
                file: path.to_path_buf(),
                message: format!("display window {width}x{height} is too large"),
            });
        }
        let origin = |layer: i32, display: i32| i64::from(layer) - i64::from(display);
        Ok(Self {
            width,
            height,
            data_w: layer.size.x(),
            data_h: layer.size.y(),
            offset_x: origin(layer.attributes.layer_position.x(), display.position.x()),
            offset_y: origin(layer.attributes.layer_position.y(), display.position.y()),
        })
    }

    /// Display-window index of stored sample `i`, `None` outside the display window.
    fn index(&self, i: usize) -> Option<usize> {
        let x = self.offset_x + (i % self.data_w.max(1)) as i64;
        let y = self.offset_y + (i / self.data_w.max(1)) as i64;
        ((0..self.width as i64).contains(&x) && (0..self.height as i64).contains(&y))
            .then(|| y as usize * self.width + x as usize)
    }
}

/// Reads every layer of `path`.
fn open(path: &Path) -> Result<AnyImage, MetricsError> {
    if !path.exists() {
        return Err(MetricsError::NotFound(path.to_path_buf()));
    }
    exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .from_file(path)
        .map_err(|e| MetricsError::Read { file: path.to_path_buf(), message: e.to_string() })
}

/// Channels read by [`read_channels`]: display width, height, and one row-major plane
/// per requested name.
pub type ChannelPlanes = (usize, usize, Vec<Vec<f32>>);

/// Reads the channels `names` of `path` (from the first layer that has them all) over
/// its display window, row-major; pixels outside the data window get `fill`. `None`
/// when no layer has all of them.
pub fn read_channels(
    path: &Path,
    names: &[&str],
    fill: f32,
) -> Result<Option<ChannelPlanes>, MetricsError> {
    let image = open(path)?;
    let has_all = |l: &Layer<AnyChannels<FlatSamples>>| {
        names.iter().all(|n| l.channel_data.list.iter().any(|c| c.name.eq(n)))
    };
    let Some(layer) = image.layer_data.iter().find(|l| has_all(l)) else { return Ok(None) };
    let place = Placement::new(path, &image, layer)?;
    let mut out = Vec::with_capacity(names.len());
    for name in names {
        let Some(channel) = layer.channel_data.list.iter().find(|ch| ch.name.eq(name)) else {
            return Ok(None);
        };
        check_samples(path, channel, place.data_w, place.data_h)?;
        let mut values = vec![fill; place.width * place.height];
        for (i, value) in channel.sample_data.values_as_f32().enumerate() {
            if let Some(at) = place.index(i) {
                values[at] = value;
            }
        }
        out.push(values);
    }
    Ok(Some((place.width, place.height, out)))
}

/// Rejects channels whose sample count does not fill the data window.
fn check_samples(
    path: &Path,
    channel: &AnyChannel<FlatSamples>,
    width: usize,
    height: usize,
) -> Result<(), MetricsError> {
    let samples = channel.sample_data.len();
    if channel.sampling.x() != 1 || channel.sampling.y() != 1 || samples != width * height {
        return Err(MetricsError::BadChannel {
            file: path.to_path_buf(),
            channel: channel.name.to_string(),
            samples,
            width,
            height,
        });
    }
    Ok(())
}
