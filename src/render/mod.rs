//! The renderer: tiles, bundles, footprints, shading, into a film.
//!
//! The image (or the crop window) is cut into square tiles that rayon renders in
//! parallel on a pool of `threads` workers. Per tile: trace the bundles
//! ([`crate::camera::grid`]; shared corner grid by default), then per pixel and sample
//! shade the bundle ([`shade`]) and average the samples into a [`FilmPixel`].
//! Non-finite radiance is replaced by zero, counted and reported in [`RenderStats`].

pub mod backend;
pub mod shade;
pub mod surface;

pub use backend::{build_accel, Backend};
pub use shade::{SampleAov, SampleValue, ShadeContext, ShadeCounters};

use crate::accel::Accel;
use crate::camera::grid::{PixelRect, TraceMode, TracedTile};
use crate::camera::samples::SampleLayout;
use crate::camera::Camera;
use crate::film::{Film, FilmPixel, BACKGROUND_DEPTH};
use crate::ray::{Hit, Ray};
use crate::scene::{AlphaMode, Material, Scene};
use crate::shading::Lighting;
use crate::texture::{FilterKind, PreparedTexture};
use glam::Vec3;
use rayon::prelude::*;
use std::sync::Mutex;
use std::time::Instant;

/// Errors of the render stage.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The crop window is empty or outside the image.
    #[error("crop {x0},{y0},{x1},{y1} is not a non-empty region of the {width}x{height} image")]
    BadCrop {
        /// First column.
        x0: u32,
        /// First row.
        y0: u32,
        /// One past the last column.
        x1: u32,
        /// One past the last row.
        y1: u32,
        /// Image width.
        width: u32,
        /// Image height.
        height: u32,
    },
    /// The worker pool could not start.
    #[error("could not start {threads} render threads: {message}")]
    Threads {
        /// Requested count.
        threads: usize,
        /// Why.
        message: String,
    },
    /// The accelerator could not be built.
    #[error(transparent)]
    Accel(#[from] crate::accel::AccelError),
    /// The requested backend is not compiled in.
    #[error("backend '{0}' is not available in this build")]
    Unavailable(&'static str),
}

/// How to render.
#[derive(Clone, Debug)]
pub struct RenderSettings {
    /// Region to render (`None`: the whole image); half-open pixel ranges.
    pub crop: Option<PixelRect>,
    /// Samples per pixel (jittered sub-pixel bundles above 1).
    pub spp: u32,
    /// Jitter seed.
    pub seed: u64,
    /// Bundle tracing strategy (only used at 1 sample per pixel).
    pub trace: TraceMode,
    /// Trace shadow rays.
    pub shadows: bool,
    /// Tile edge in pixels.
    pub tile_size: u32,
    /// Worker threads (`None`: one per core).
    pub threads: Option<usize>,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            crop: None,
            spp: 1,
            seed: 0,
            trace: TraceMode::SharedCorners,
            shadows: true,
            tile_size: 16,
            threads: None,
        }
    }
}

/// What a render did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RenderStats {
    /// Wall-clock seconds of tracing and shading (not scene loading or texture preparation).
    pub seconds: f64,
    /// Pixels rendered.
    pub pixels: u64,
    /// Bundles shaded (pixels x samples).
    pub bundles: u64,
    /// Camera rays traced (bundle rays plus continuations).
    pub camera_rays: u64,
    /// Shadow rays traced.
    pub shadow_rays: u64,
    /// Samples whose radiance was NaN or infinite (replaced by zero).
    pub nonfinite: u64,
}

impl RenderStats {
    /// Bundles per second.
    pub fn bundles_per_second(&self) -> f64 {
        self.bundles as f64 / self.seconds.max(1e-9)
    }

    /// All rays (camera + shadow) per second.
    pub fn rays_per_second(&self) -> f64 {
        (self.camera_rays + self.shadow_rays) as f64 / self.seconds.max(1e-9)
    }
}

/// A scene made ready to render with one filter: accelerator, prepared textures, lights.
pub struct Renderer<'a> {
    scene: &'a Scene,
    accel: &'a dyn Accel,
    textures: Vec<PreparedTexture>,
    lighting: Lighting,
    default_material: Material,
}

/// A rayon pool of `threads` workers (`None`: rayon's default).
///
/// The workers keep the default IEEE floating-point environment: no flush-to-zero or
/// denormals-are-zero (Embree's performance advice), which bought nothing measurable
/// here and would make the BVH's image depend on whether Embree is compiled in
/// (measurements in docs/performance.md).
pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool, RenderError> {
    let n = threads.unwrap_or(0);
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .thread_name(|i| format!("satrender-{i}"))
        .build()
        .map_err(|e| RenderError::Threads { threads: n, message: e.to_string() })
}

impl<'a> Renderer<'a> {
    /// Prepares every texture of `scene` for `filter` (in parallel on the current pool).
    pub fn new(scene: &'a Scene, accel: &'a dyn Accel, filter: FilterKind) -> Self {
        let textures =
            scene.textures.par_iter().map(|t| PreparedTexture::new(t.clone(), filter)).collect();
        Self {
            scene,
            accel,
            textures,
            lighting: Lighting::for_scene(scene),
            default_material: Material::default(),
        }
    }

    /// The lights in use.
    pub fn lighting(&self) -> &Lighting {
        &self.lighting
    }

    /// Renders `camera`'s image; `progress(pixels)` is called as tiles finish.
    /// Runs on the current rayon pool (wrap in [`rayon::ThreadPool::install`]).
    pub fn render(
        &self,
        camera: &Camera,
        settings: &RenderSettings,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<(Film, RenderStats), RenderError> {
        let full = PixelRect::full(camera.width, camera.height);
        let window = settings.crop.unwrap_or(full);
        if window.area() == 0 || window.x1 > full.x1 || window.y1 > full.y1 {
            return Err(RenderError::BadCrop {
                x0: window.x0,
                y0: window.y0,
                x1: window.x1,
                y1: window.y1,
                width: camera.width,
                height: camera.height,
            });
        }
        let shadows_see_surfaces = self
            .scene
            .materials
            .iter()
            .any(|m| m.alpha_mode != AlphaMode::Opaque || !m.double_sided);
        let ctx = ShadeContext {
            scene: self.scene,
            accel: self.accel,
            textures: &self.textures,
            lighting: &self.lighting,
            shadows: settings.shadows,
            shadows_see_surfaces,
            default_material: &self.default_material,
        };
        // Tiles are aligned to the full image's tile grid, so a crop's tiles are
        // the same as the full render's where they overlap (not needed for
        // identical pixels, which never depend on tiling, but it keeps packets alike).
        let tiles = window.tiles(settings.tile_size.max(1));
        let layout = SampleLayout::new(settings.spp, settings.seed);
        let start = Instant::now();
        // Each finished tile is copied into the film under a lock (256 pixels per
        // lock; contention is negligible), so memory peaks at the film plus the tiles
        // in flight rather than twice the film.
        let shared =
            Mutex::new((Film::new(camera.width, camera.height, window), RenderStats::default()));
        tiles.par_iter().for_each(|&rect| {
            let (pixels, totals) = render_tile(&ctx, camera, rect, layout, settings.trace);
            {
                let mut guard = shared.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
                let (film, stats) = &mut *guard;
                let mut it = pixels.into_iter();
                for y in rect.y0..rect.y1 {
                    for x in rect.x0..rect.x1 {
                        if let Some(p) = it.next() {
                            film.set(x, y, p);
                        }
                    }
                }
                stats.camera_rays += totals.camera_rays;
                stats.shadow_rays += totals.counters.shadow_rays;
                stats.nonfinite += totals.nonfinite;
            }
            progress(rect.area());
        });
        let (film, mut stats) =
            shared.into_inner().unwrap_or_else(|poisoned| poisoned.into_inner());
        stats.seconds = start.elapsed().as_secs_f64();
        stats.pixels = window.area();
        stats.bundles = window.area() * layout.spp() as u64;
        Ok((film, stats))
    }
}

#[derive(Default)]
struct TileTotals {
    camera_rays: u64,
    counters: ShadeCounters,
    nonfinite: u64,
}

/// Renders one tile: its pixels in row order and its counters.
fn render_tile(
    ctx: &ShadeContext<'_>,
    camera: &Camera,
    rect: PixelRect,
    layout: SampleLayout,
    trace: TraceMode,
) -> (Vec<FilmPixel>, TileTotals) {
    let mut totals = TileTotals::default();
    let mut out = Vec::with_capacity(rect.area() as usize);
    let mut samples = Vec::with_capacity(layout.spp() as usize);
    if layout.spp() == 1 {
        let tile = TracedTile::trace(camera, ctx.accel, rect, trace);
        totals.camera_rays += tile.rays_traced();
        let spread = camera.spread(1.0);
        for y in rect.y0..rect.y1 {
            for x in rect.x0..rect.x1 {
                let (rays, hits) = tile.bundle(x, y);
                samples.clear();
                samples.push(ctx.shade(&rays, &hits, spread, &mut totals.counters));
                out.push(resolve(&mut samples, &mut totals.nonfinite));
            }
        }
    } else {
        let n = layout.spp() as usize;
        let mut rays: Vec<Ray> = Vec::with_capacity(n * 5);
        let mut hits: Vec<Option<Hit>> = vec![None; n * 5];
        for y in rect.y0..rect.y1 {
            for x in rect.x0..rect.x1 {
                rays.clear();
                let mut sizes = Vec::with_capacity(n);
                for i in 0..layout.spp() {
                    let s = layout.sample(x, y, i);
                    rays.extend_from_slice(&camera.sub_bundle(s.center, s.size));
                    sizes.push(s.size);
                }
                // All of a pixel's sample rays are close: trace them as 16-wide groups.
                ctx.accel.intersect_packets(&rays, &mut hits, crate::accel::MAX_PACKET);
                totals.camera_rays += rays.len() as u64;
                samples.clear();
                for (i, size) in sizes.iter().enumerate() {
                    let mut r = [Ray::INACTIVE; 5];
                    let mut h = [None; 5];
                    r.copy_from_slice(&rays[i * 5..i * 5 + 5]);
                    h.copy_from_slice(&hits[i * 5..i * 5 + 5]);
                    let spread = camera.spread(size.max_element());
                    samples.push(ctx.shade(&r, &h, spread, &mut totals.counters));
                }
                out.push(resolve(&mut samples, &mut totals.nonfinite));
            }
        }
    }
    totals.camera_rays += totals.counters.extra_rays;
    (out, totals)
}

/// Averages a pixel's samples; non-finite radiance channels become 0 and are counted.
fn resolve(samples: &mut [SampleValue], nonfinite: &mut u64) -> FilmPixel {
    let n = samples.len().max(1) as f32;
    let mut rgb = Vec3::ZERO;
    let mut alpha = 0.0;
    let mut hit = 0.0f32;
    let mut px = FilmPixel { depth: BACKGROUND_DEPTH, ..FilmPixel::default() };
    for s in samples.iter_mut() {
        if !s.rgb.is_finite() || !s.alpha.is_finite() {
            *nonfinite += 1;
            s.rgb = Vec3::select(s.rgb.is_finite_mask(), s.rgb, Vec3::ZERO);
            if !s.alpha.is_finite() {
                s.alpha = 0.0;
            }
        }
        rgb += s.rgb;
        alpha += s.alpha;
        if let Some(a) = s.aov.filter(|a| {
            a.albedo.is_finite() && a.normal.is_finite() && a.depth.is_finite() && a.uv.is_finite()
        }) {
            hit += 1.0;
            px.albedo += a.albedo;
            px.normal += a.normal;
            px.uv += a.uv;
            px.footprint += if a.footprint.is_finite() { a.footprint } else { 0.0 };
            px.depth = px.depth.min(a.depth);
            px.case = px.case.max(a.case);
        }
    }
    if hit > 0.0 {
        px.albedo /= hit;
        px.normal = px.normal.normalize_or_zero();
        px.uv /= hit;
        px.footprint /= hit;
    }
    px.rgba = (rgb / n).extend(alpha / n);
    px
}
