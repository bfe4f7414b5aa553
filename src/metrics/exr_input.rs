//! Reading the beauty channels of an OpenEXR file.
//!
//! OpenEXR separates the *display window* (the image's extent) from each layer's
//! *data window* (the pixels actually stored, possibly smaller, offset or larger).
//! The result covers the display window: stored pixels are placed at their offset,
//! pixels outside the data window are transparent black (OpenEXR technical
//! introduction, "Data Window"), and stored pixels outside the display window are
//! dropped.

use super::{LinearImage, MetricsError};
use exr::prelude::{AnyChannel, FlatSamples, ReadChannels, ReadLayers};
use std::path::Path;

/// The beauty channel names, in output order.
const BEAUTY: [&str; 4] = ["R", "G", "B", "A"];

/// Reads `R`, `G`, `B` and (if present) `A` of the first layer that has `R`, `G` and
/// `B`, preferring an unnamed layer.
pub fn read_beauty(path: &Path) -> Result<LinearImage, MetricsError> {
    if !path.exists() {
        return Err(MetricsError::NotFound(path.to_path_buf()));
    }
    let image = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .from_file(path)
        .map_err(|e| MetricsError::Read { file: path.to_path_buf(), message: e.to_string() })?;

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

    let display = image.attributes.display_window;
    let (width, height) = (display.size.x(), display.size.y());
    let (data_w, data_h) = (layer.size.x(), layer.size.y());
    let offset_x = i64::from(layer.attributes.layer_position.x()) - i64::from(display.position.x());
    let offset_y = i64::from(layer.attributes.layer_position.y()) - i64::from(display.position.y());

    let count = width.checked_mul(height).ok_or_else(|| MetricsError::Read {
        file: path.to_path_buf(),
        message: format!("display window {width}x{height} is too large"),
    })?;
    let mut pixels = vec![[0.0f32; 4]; count];
    let mut has_alpha = false;
    for (c, name) in BEAUTY.iter().enumerate() {
        let Some(channel) = layer.channel_data.list.iter().find(|ch| ch.name.eq(name)) else {
            continue;
        };
        has_alpha |= c == 3;
        check_samples(path, channel, data_w, data_h)?;
        for (i, value) in channel.sample_data.values_as_f32().enumerate() {
            let x = offset_x + (i % data_w) as i64;
            let y = offset_y + (i / data_w) as i64;
            if (0..width as i64).contains(&x) && (0..height as i64).contains(&y) {
                pixels[y as usize * width + x as usize][c] = value;
            }
        }
    }
    if !has_alpha {
        // Opaque where data exists; outside the data window stays transparent black.
        for y in 0..data_h as i64 {
            for x in 0..data_w as i64 {
                let (dx, dy) = (offset_x + x, offset_y + y);
                if (0..width as i64).contains(&dx) && (0..height as i64).contains(&dy) {
                    pixels[dy as usize * width + dx as usize][3] = 1.0;
                }
            }
        }
    }
    let clip = |offset: i64, len: usize, full: usize| {
        (offset.clamp(0, full as i64)..(offset + len as i64).clamp(0, full as i64)).count()
    };
    let stored = clip(offset_x, data_w, width) * clip(offset_y, data_h, height);
    let mut image =
        LinearImage::from_pixels(&path.display().to_string(), width, height, pixels, has_alpha)
            .ok_or_else(|| MetricsError::Empty(path.display().to_string()))?;
    image.stored_pixels = stored;
    Ok(image)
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
