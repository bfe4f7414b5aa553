//! Reading environment maps: OpenEXR through the `exr` crate (all of OpenEXR's
//! compressions, DWAA/DWAB included, via [`crate::metrics::exr_input::read_beauty`],
//! which also places the data window in the display window) and Radiance `.hdr`
//! (RGBE) through the `image` crate.

use super::{Environment, Rotation};
use glam::Vec3;
use std::path::{Path, PathBuf};

/// Largest map accepted, in texels (the tables need about 40 bytes per texel).
pub const MAX_TEXELS: u64 = 1 << 26;

/// Errors while loading an environment map.
#[derive(Debug, thiserror::Error)]
pub enum EnvironmentError {
    /// The file is missing or unreadable.
    #[error("environment map {file}: {message}")]
    Read {
        /// The file.
        file: PathBuf,
        /// Why.
        message: String,
    },
    /// The extension names no supported format.
    #[error("environment map {0}: unsupported format (expected .exr or .hdr)")]
    Format(PathBuf),
    /// The image is empty or too large.
    #[error(
        "environment map {file}: {width}x{height} is not a usable size (1 to {MAX_TEXELS} texels)"
    )]
    Size {
        /// The file.
        file: PathBuf,
        /// Width.
        width: u64,
        /// Height.
        height: u64,
    },
}

/// Loads the map at `path` with `intensity` and `rotation`.
pub fn load(
    path: &Path,
    intensity: f32,
    rotation: Rotation,
) -> Result<Environment, EnvironmentError> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let read_err = |message: String| EnvironmentError::Read { file: path.to_path_buf(), message };
    let (w, h, texels) = match ext.as_deref() {
        Some("exr") => {
            let img = crate::metrics::exr_input::read_beauty(path)
                .map_err(|e| read_err(e.to_string()))?;
            check_size(path, img.width as u64, img.height as u64)?;
            let t = img.pixels.iter().map(|p| Vec3::new(p[0], p[1], p[2])).collect();
            (img.width as u32, img.height as u32, t)
        }
        Some("hdr") => {
            let reader = image::ImageReader::open(path).map_err(|e| read_err(e.to_string()))?;
            let reader = reader.with_guessed_format().map_err(|e| read_err(e.to_string()))?;
            let (iw, ih) = reader.into_dimensions().map_err(|e| read_err(e.to_string()))?;
            check_size(path, u64::from(iw), u64::from(ih))?;
            let img = image::ImageReader::open(path)
                .map_err(|e| read_err(e.to_string()))?
                .decode()
                .map_err(|e| read_err(e.to_string()))?
                .into_rgb32f();
            let t = img.pixels().map(|p| Vec3::new(p[0], p[1], p[2])).collect();
            (img.width(), img.height(), t)
        }
        _ => return Err(EnvironmentError::Format(path.to_path_buf())),
    };
    let name = path.display().to_string();
    Ok(Environment::from_texels(name, w, h, texels, intensity, rotation))
}

fn check_size(path: &Path, w: u64, h: u64) -> Result<(), EnvironmentError> {
    if w == 0 || h == 0 || w * h > MAX_TEXELS {
        return Err(EnvironmentError::Size { file: path.to_path_buf(), width: w, height: h });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Where the shared maps are (beside the checkout), if present.
    fn shared(name: &str) -> Option<PathBuf> {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/envmaps").join(name);
        p.exists().then_some(p)
    }

    #[test]
    fn reads_a_dwab_compressed_map() {
        let Some(p) = shared("sunrise.exr") else {
            eprintln!("skipped: ../shared/envmaps/sunrise.exr not present");
            return;
        };
        let e = load(&p, 1.0, Rotation::IDENTITY).unwrap();
        assert_eq!(e.size(), (1024, 512));
        // The sun (brightest value 34,560 per the maps' README) is above the horizon.
        let (mut best, mut at) = (0.0f32, 0usize);
        for (k, t) in e.texels.iter().enumerate() {
            if t.max_element() > best {
                (best, at) = (t.max_element(), k);
            }
        }
        assert!(best > 30_000.0 && best < 35_000.0, "{best}");
        assert!(at / 1024 < 256, "sun in row {}", at / 1024);
    }

    #[test]
    fn reads_radiance_hdr_and_refuses_other_files() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.hdr");
        let img = image::Rgb32FImage::from_fn(4, 2, |x, y| image::Rgb([x as f32, y as f32, 0.5]));
        image::DynamicImage::ImageRgb32F(img).save(&p).unwrap();
        let e = load(&p, 2.0, Rotation::IDENTITY).unwrap();
        assert_eq!(e.size(), (4, 2));
        // Texel (3, 1): u in [0.75, 1), v in [0.5, 1) -> below the horizon, towards +X-ish.
        let d = super::super::uv_to_direction(glam::Vec2::new(0.8, 0.7));
        let r = e.radiance(d);
        assert!((r - Vec3::new(6.0, 2.0, 1.0)).abs().max_element() < 0.05, "{r}");
        let bad = dir.path().join("t.png");
        assert!(matches!(load(&bad, 1.0, Rotation::IDENTITY), Err(EnvironmentError::Format(_))));
        let missing = dir.path().join("none.exr");
        let msg = load(&missing, 1.0, Rotation::IDENTITY).unwrap_err().to_string();
        assert!(msg.contains("none.exr"), "{msg}");
        std::fs::write(dir.path().join("junk.hdr"), b"not an image").unwrap();
        assert!(load(&dir.path().join("junk.hdr"), 1.0, Rotation::IDENTITY).is_err());
    }
}
