//! The film: beauty and AOV buffers, OpenEXR output and PNG preview.
//!
//! A [`Film`] covers a window (the whole image, or the `--crop` region) of a
//! `width x height` image. [`exr`] writes it as one OpenEXR part whose data window is
//! that region and whose display window is the full image; [`preview`] writes a
//! tone-mapped sRGB PNG. Both write a temporary file next to the target and rename it,
//! so a failed write never leaves a partial image behind.

pub mod aov;
pub mod assemble;
pub mod exr;
pub mod preview;

pub use aov::{Aov, SurfaceAccumulator, UnknownAov, VisibleSurface, BACKGROUND_DEPTH};

use crate::raster::PixelRect;
use glam::Vec4;
use std::path::{Path, PathBuf};

/// Everything stored for one pixel: the beauty and the AOVs of [`aov`]'s schema.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilmPixel {
    /// Beauty: linear RGB premultiplied by alpha, and alpha (coverage; 1 on an opaque
    /// background).
    pub rgba: Vec4,
    /// The visible surface, combined over the pixel's samples
    /// ([`aov::SurfaceAccumulator`]).
    pub surface: VisibleSurface,
    /// Sub-pixel bundles shaded for the pixel (the `aa.samples` AOV).
    pub samples: f32,
}

impl Default for FilmPixel {
    fn default() -> Self {
        Self { rgba: Vec4::ZERO, surface: VisibleSurface::BACKGROUND, samples: 0.0 }
    }
}

/// A window of rendered pixels, stored channel group by channel group: the beauty
/// always (16 bytes a pixel), the AOVs (visible surface and sample count, 48 bytes
/// more) only when the film keeps them, so a render that writes no AOVs does not hold
/// them (a 1920x1080 film: 33 MB instead of 133).
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    /// Full image width (display window).
    pub width: u32,
    /// Full image height (display window).
    pub height: u32,
    /// The rendered region (data window).
    pub window: PixelRect,
    rgba: Vec<Vec4>,
    /// Empty when the film keeps no AOVs.
    samples: Vec<f32>,
    /// Empty when the film keeps no AOVs.
    surfaces: Vec<VisibleSurface>,
}

impl Film {
    /// A film for `window` of a `width x height` image, filled with background, keeping
    /// every AOV.
    pub fn new(width: u32, height: u32, window: PixelRect) -> Self {
        Self::with_aovs(width, height, window, true)
    }

    /// As [`Film::new`]; `aovs: false` keeps the beauty only (the AOVs then read as
    /// background with 0 samples).
    pub fn with_aovs(width: u32, height: u32, window: PixelRect, aovs: bool) -> Self {
        let n = window.area() as usize;
        let p = FilmPixel::default();
        let m = if aovs { n } else { 0 };
        Self {
            width,
            height,
            window,
            rgba: vec![p.rgba; n],
            samples: vec![p.samples; m],
            surfaces: vec![p.surface; m],
        }
    }

    /// Whether the film keeps the AOVs.
    pub fn keeps_aovs(&self) -> bool {
        !self.surfaces.is_empty() || self.rgba.is_empty()
    }

    fn pixel(&self, i: usize) -> FilmPixel {
        let p = FilmPixel::default();
        FilmPixel {
            rgba: self.rgba[i],
            surface: self.surfaces.get(i).copied().unwrap_or(p.surface),
            samples: self.samples.get(i).copied().unwrap_or(p.samples),
        }
    }

    fn index(&self, x: u32, y: u32) -> Option<usize> {
        let w = self.window;
        (x >= w.x0 && x < w.x1 && y >= w.y0 && y < w.y1)
            .then(|| ((y - w.y0) * w.width() + (x - w.x0)) as usize)
    }

    /// The pixel at absolute image coordinates, if inside the window.
    pub fn get(&self, x: u32, y: u32) -> Option<FilmPixel> {
        self.index(x, y).map(|i| self.pixel(i))
    }

    /// Stores a pixel at absolute image coordinates (ignored outside the window; the
    /// AOVs are dropped when the film keeps none).
    pub fn set(&mut self, x: u32, y: u32, p: FilmPixel) {
        if let Some(i) = self.index(x, y) {
            self.rgba[i] = p.rgba;
            if let (Some(s), Some(n)) = (self.surfaces.get_mut(i), self.samples.get_mut(i)) {
                *s = p.surface;
                *n = p.samples;
            }
        }
    }

    /// All pixels of the window, row by row.
    pub fn pixels(&self) -> impl ExactSizeIterator<Item = FilmPixel> + '_ {
        (0..self.rgba.len()).map(|i| self.pixel(i))
    }
}

/// Errors while writing images.
#[derive(Debug, thiserror::Error)]
pub enum FilmError {
    /// File system trouble.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The encoder refused.
    #[error("{path}: {message}")]
    Encode {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
}

/// Checks that `path` can be written: its directory exists and is a directory, and
/// `path` is not itself a directory. Called before rendering so a long render does
/// not end in a failed write.
pub fn check_output_path(path: &Path) -> Result<(), FilmError> {
    let io = |source| FilmError::Io { path: path.display().to_string(), source };
    if path.file_name().is_none() || path.is_dir() {
        return Err(io(std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file path")));
    }
    let dir = parent_dir(path);
    match std::fs::metadata(&dir) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            return Err(io(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("{} is not a directory", dir.display()),
            )))
        }
        Err(e) => return Err(FilmError::Io { path: dir.display().to_string(), source: e }),
    }
    if std::fs::metadata(&dir).is_ok_and(|m| m.permissions().readonly()) {
        return Err(io(std::io::Error::new(
            std::io::ErrorKind::PermissionDenied,
            "directory is read-only",
        )));
    }
    Ok(())
}

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Writes through `write` into a temporary file beside `path`, then renames it over
/// `path`; on any failure the temporary file is removed and `path` is untouched.
pub(crate) fn write_atomically(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), FilmError>,
) -> Result<(), FilmError> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = path.extension().map(|e| e.to_string_lossy().into_owned()).unwrap_or_default();
    // Keep the extension last: encoders pick formats from it.
    let tmp = parent_dir(path).join(format!(".{name}.partial-{}.{ext}", std::process::id()));
    pending_files().push(tmp.clone());
    let result = write(&tmp).and_then(|()| {
        std::fs::rename(&tmp, path)
            .map_err(|source| FilmError::Io { path: path.display().to_string(), source })
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    pending_files().retain(|p| p != &tmp);
    result
}

/// Temporary files being written right now, so an interrupt can remove them.
static PENDING_FILES: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

fn pending_files() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    PENDING_FILES.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Removes every temporary output file still being written. Called from the CLI's
/// SIGINT/SIGTERM handler before it exits, so an interrupted write leaves neither a
/// partial image nor a stray temporary file (the previous output is untouched: it is
/// only ever replaced by a rename).
pub fn remove_pending_files() {
    for p in pending_files().drain(..) {
        let _ = std::fs::remove_file(p);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_indexing() {
        let mut f = Film::new(10, 8, PixelRect { x0: 2, y0: 3, x1: 5, y1: 7 });
        assert_eq!(f.pixels().len(), 12);
        assert!(f.get(1, 3).is_none());
        let mut p = FilmPixel { samples: 2.0, rgba: Vec4::ONE, ..FilmPixel::default() };
        p.surface.depth = 3.0;
        f.set(4, 6, p);
        assert_eq!(f.get(4, 6), Some(p));
        assert_eq!(f.pixels().nth(11), Some(p));
        assert!(f.keeps_aovs());
        // Without AOVs: the beauty is kept, the AOVs read as background.
        let mut lean = Film::with_aovs(10, 8, PixelRect { x0: 2, y0: 3, x1: 5, y1: 7 }, false);
        assert!(!lean.keeps_aovs());
        lean.set(4, 6, p);
        assert_eq!(lean.get(4, 6), Some(FilmPixel { rgba: p.rgba, ..FilmPixel::default() }));
    }

    #[test]
    fn output_checks() {
        let dir = tempfile::tempdir().unwrap();
        assert!(check_output_path(&dir.path().join("a.exr")).is_ok());
        assert!(check_output_path(&dir.path().join("missing/a.exr")).is_err());
        assert!(check_output_path(dir.path()).is_err());
    }
}
