//! The renderer: tiles, bundles, footprints, shading, into a film.
//!
//! The image (or the crop window) is cut into square tiles that rayon renders in
//! parallel on a pool of `threads` workers. Per tile: trace the bundles
//! ([`trace`], laid out by [`layout`]; shared corner grid by default), then per pixel and sample
//! shade the bundle ([`shade`]) and average the samples into a [`FilmPixel`].
//! Non-finite radiance is replaced by zero, counted and reported in [`RenderStats`].

pub mod backend;
pub mod background;
#[doc(hidden)] // Also used by `bench`, and by tests/bench.rs.
pub mod layout;
pub mod limits;
#[doc(hidden)]
pub mod pending;
pub mod profile;
#[doc(hidden)]
pub mod refine;
#[doc(hidden)]
pub mod shade;
#[doc(hidden)]
pub mod surface;
#[doc(hidden)]
pub mod trace;

pub use backend::{build_accel, Backend};
pub use background::Background;
pub use limits::{LimitError, RenderLimits};
pub use profile::StageTimes;
use refine::RefineBuffers;
pub use refine::{AaMode, MAX_AA_DEPTH};
pub use trace::TraceMode;

use crate::accel::Accel;
use crate::camera::samples::SampleLayout;
use crate::camera::Camera;
use crate::environment::Environment;
use crate::film::{Film, FilmPixel, SurfaceAccumulator};
use crate::integrator::{Emitters, IntegratorKind, Tracer};
use crate::raster::PixelRect;
use crate::ray::{Hit, Ray};
use crate::sampling::PixelSampler;
use crate::scene::{AlphaMode, Material, Scene};
use crate::shading::Lighting;
use crate::texture::{FilterKind, PreparedTexture};
use glam::Vec3;
use pending::{PendingSample, PendingSamples};
use rayon::prelude::*;
use refine::Refiner;
use shade::{SampleValue, ShadeContext, ShadeCounters};
use std::cell::RefCell;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;
use trace::TracedTile;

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
    /// The image size or effort is outside [`RenderSettings::limits`].
    #[error(transparent)]
    Limit(#[from] LimitError),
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
    /// Adaptive refinement of edge pixels ([`refine`]); only at 1 sample per pixel
    /// (supersampled renders, the reference among them, are never refined).
    pub aa: AaMode,
    /// Trace shadow rays.
    pub shadows: bool,
    /// What rays that hit nothing see.
    pub background: Background,
    /// Specular antialiasing ([`crate::shading::specular_aa`]); never applied with the
    /// nearest filter, whose supersampled renders are the unbiased reference.
    pub specular_aa: bool,
    /// Which estimator lights surfaces ([`crate::integrator`]).
    pub integrator: IntegratorKind,
    /// Most bounces of the path integrator.
    pub max_depth: u32,
    /// Shade non-metals as pure Lambertian (white furnace / cross-check reference).
    pub lambertian_dielectrics: bool,
    /// Importance-sample the environment (with MIS); false: BSDF sampling only.
    pub env_sampling: bool,
    /// Path regularisation ([`crate::integrator::regularize`]): lobes after a bounce
    /// are no narrower than the path so far.
    pub regularize: bool,
    /// Keep the AOVs in the film (false: the beauty only, 16 instead of 64 bytes a
    /// pixel; what `satrender render` does when it writes no AOV).
    pub aovs: bool,
    /// Paths advanced together per worker ([`crate::integrator::batch`]); results do
    /// not depend on it (1: one path at a time).
    pub path_batch: usize,
    /// Tile edge in pixels.
    pub tile_size: u32,
    /// Worker threads (`None`: one per core).
    pub threads: Option<usize>,
    /// Largest image and effort accepted; [`Renderer::render`] refuses anything beyond.
    pub limits: RenderLimits,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            crop: None,
            spp: 1,
            seed: 0,
            trace: TraceMode::SharedCorners,
            aa: AaMode::default(),
            shadows: true,
            background: Background::Sky,
            specular_aa: true,
            integrator: IntegratorKind::Direct,
            max_depth: crate::integrator::DEFAULT_MAX_DEPTH,
            lambertian_dielectrics: false,
            env_sampling: true,
            regularize: true,
            aovs: true,
            path_batch: crate::integrator::DEFAULT_PATH_BATCH,
            tile_size: 16,
            threads: None,
            limits: RenderLimits::default(),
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
    /// Camera rays traced (bundle rays, refinement rays and continuations).
    pub camera_rays: u64,
    /// Of `camera_rays`: rays added by adaptive refinement.
    pub refine_rays: u64,
    /// Sub-pixel lattice points adaptive refinement intersected with triangles its
    /// neighbouring points or its pixel hit instead of tracing them (not in
    /// `camera_rays`).
    pub refine_resolved: u64,
    /// Of `shadow_rays`: rays of adaptive refinement's shadow-edge test.
    pub probe_shadow_rays: u64,
    /// Pixels that adaptive refinement subdivided.
    pub refined_pixels: u64,
    /// Samples shaded for refined pixels (sub-pixel leaves and quincunx corners).
    pub refine_shades: u64,
    /// Of `refined_pixels`: how many for each [`refine::EdgeReason`] (indexed by its
    /// discriminant; a pixel counts under the first criterion that fired).
    pub edge_reasons: [u64; 6],
    /// Shadow rays traced.
    pub shadow_rays: u64,
    /// Samples whose radiance was NaN or infinite (replaced by zero).
    pub nonfinite: u64,
    /// Paths the tracer traced (one per shaded surface layer of a sample; 0 without
    /// sampled light).
    pub paths: u64,
    /// Time per stage, summed over threads (zero unless [`Renderer::set_profiling`]).
    pub times: StageTimes,
}

impl RenderStats {
    /// Bundles per second.
    pub fn bundles_per_second(&self) -> f64 {
        self.bundles as f64 / self.seconds.max(1e-9)
    }

    /// Paths per second.
    pub fn paths_per_second(&self) -> f64 {
        self.paths as f64 / self.seconds.max(1e-12)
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
    filter: FilterKind,
    env: Option<Environment>,
    emitters: Emitters,
    profile: bool,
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
        Self::with_textures(scene, accel, filter, scene.textures.clone(), true)
    }

    /// As [`Renderer::new`], preparing `textures` (the scene's, in the scene's order)
    /// instead of cloning the scene's references: a caller that moved them out of the
    /// scene (`std::mem::take(&mut scene.textures)`) frees each decoded image as soon as
    /// its table or mip chain is built, so the images and the tables never coexist
    /// (DamagedHelmet: 88 MB of images). Nothing in a render reads `scene.textures`.
    ///
    /// `specular_aa`: whether renders will use specular antialiasing
    /// ([`RenderSettings::specular_aa`]). With it, base normal maps keep LEAN mapping's
    /// slope moments, which also give their filtered normal
    /// ([`PreparedTexture::with_moments`]); without it they keep an RGB table (8 bytes
    /// a texel less) and render as before LEAN. Renders with specular antialiasing on
    /// textures prepared without moments fall back to Toksvig's widening.
    pub fn with_textures(
        scene: &'a Scene,
        accel: &'a dyn Accel,
        filter: FilterKind,
        textures: Vec<std::sync::Arc<crate::texture::Texture>>,
        specular_aa: bool,
    ) -> Self {
        let prepare = |t| PreparedTexture::with_moments(t, filter, specular_aa);
        let textures = textures.into_par_iter().map(prepare).collect();
        Self {
            scene,
            accel,
            textures,
            lighting: Lighting::for_scene(scene),
            default_material: Material::default(),
            filter,
            env: None,
            emitters: Emitters::new(scene, &Material::default()),
            profile: false,
        }
    }

    /// Times the render's stages into [`RenderStats::times`] ([`profile`]); costs a
    /// few clock reads per pixel.
    pub fn set_profiling(&mut self, on: bool) {
        self.profile = on;
    }

    /// Sets the environment light and adapts the lights to the integrator:
    /// - with a map, the map replaces the default rig (its sun and flat sky) and the
    ///   flat ambient term; a file's own lights stay;
    /// - without one, under [`IntegratorKind::Path`] the default rig's flat sky becomes
    ///   a constant environment of the same radiance, sampled and shadowed (contact
    ///   shadows), while [`IntegratorKind::Direct`] keeps the noise-free flat ambient.
    pub fn set_environment(&mut self, env: Option<Environment>, integrator: IntegratorKind) {
        match env {
            Some(env) => {
                if self.lighting.is_default {
                    self.lighting.lights.clear();
                }
                self.lighting.ambient = Vec3::ZERO;
                self.lighting.background = env.mean_radiance();
                self.env = Some(env);
            }
            None if integrator == IntegratorKind::Path && self.lighting.is_default => {
                self.env = Some(Environment::uniform(self.lighting.ambient));
                self.lighting.ambient = Vec3::ZERO;
            }
            None => self.env = None,
        }
    }

    /// The environment light, if any.
    pub fn environment(&self) -> Option<&Environment> {
        self.env.as_ref()
    }

    /// Emissive triangles (area lights).
    pub fn emitters(&self) -> &Emitters {
        &self.emitters
    }

    /// The lights in use.
    pub fn lighting(&self) -> &Lighting {
        &self.lighting
    }

    /// Renders `camera`'s image; `progress(pixels)` is called as tiles finish.
    /// Runs on the current rayon pool (wrap in [`rayon::ThreadPool::install`]).
    /// Refuses ([`RenderError::Limit`]) an image or effort beyond `settings.limits`
    /// before allocating anything.
    pub fn render(
        &self,
        camera: &Camera,
        settings: &RenderSettings,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<(Film, RenderStats), RenderError> {
        settings.limits.check(camera.width, camera.height, settings)?;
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
        let has_alpha = self.scene.materials.iter().any(|m| m.alpha_mode != AlphaMode::Opaque);
        // Sampled light needs the tracer: always for `path`, for `direct` when an
        // environment is loaded (else `direct` stays the deterministic punctual shader).
        let use_tracer = settings.integrator == IntegratorKind::Path || self.env.is_some();
        let tracer = use_tracer.then(|| Tracer {
            scene: self.scene,
            accel: self.accel,
            textures: &self.textures,
            lights: &self.lighting.lights,
            env: self.env.as_ref(),
            emitters: &self.emitters,
            kind: settings.integrator,
            max_depth: settings.max_depth,
            shadows: settings.shadows,
            has_alpha,
            default_material: &self.default_material,
            env_sampling: settings.env_sampling,
            regularize: settings.regularize,
            lambertian: settings.lambertian_dielectrics,
            batch: settings.path_batch,
        });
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
            background: settings.background,
            specular_aa: settings.specular_aa && self.filter != FilterKind::Nearest,
            env: self.env.as_ref(),
            tracer: tracer.as_ref(),
            profile: self.profile,
        };
        // Tiles are aligned to the full image's tile grid, so a crop's tiles are
        // the same as the full render's where they overlap (not needed for
        // identical pixels, which never depend on tiling, but it keeps packets alike).
        // Supersampling at one ray per sample: a point-sampling filter without
        // specular antialiasing reads only the centre hit's UV, so corner hits change
        // no pixel of the beauty; they feed only the footprint AOVs (so not when AOVs
        // are kept) and the sampled-light integrator's ray cones (so not with a tracer).
        let centres_only = settings.spp > 1
            && !settings.aovs
            && !ctx.specular_aa
            && ctx.tracer.is_none()
            && matches!(self.filter, FilterKind::Nearest | FilterKind::Bilinear);
        let tiles = window.tiles(settings.tile_size.max(1));
        let layout = SampleLayout::new(settings.spp, settings.seed);
        let start = Instant::now();
        // Each finished tile is copied into the film under a lock (256 pixels per
        // lock; contention is negligible), so memory peaks at the film plus the tiles
        // in flight rather than twice the film.
        let shared = Mutex::new((
            Film::with_aovs(camera.width, camera.height, window, settings.aovs),
            RenderStats::default(),
        ));
        // Workers take tiles in raster order from one counter, so at any moment they
        // render neighbouring tiles, which read the same texels and geometry: a split
        // into halves (rayon's `par_iter`) had each thread stream its own half of every
        // texture through the shared cache.
        let next_tile = AtomicUsize::new(0);
        let workers = rayon::current_num_threads().min(tiles.len());
        (0..workers).into_par_iter().for_each(|_| loop {
            let i = next_tile.fetch_add(1, Ordering::Relaxed);
            let Some(&rect) = tiles.get(i) else { break };
            let (pixels, mut totals) = with_tile_samples(|b| {
                render_tile(&ctx, camera, rect, layout, settings, centres_only, b)
            });
            {
                let clock = profile::start(ctx.profile);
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
                stats.refine_rays += totals.refine_rays;
                stats.refine_resolved += totals.refine_resolved;
                stats.refined_pixels += totals.refined_pixels;
                stats.refine_shades += totals.refine_shades;
                for (s, t) in stats.edge_reasons.iter_mut().zip(totals.edge_reasons) {
                    *s += t;
                }
                stats.probe_shadow_rays += totals.probe_shadow_rays;
                stats.shadow_rays += totals.counters.shadow_rays;
                stats.nonfinite += totals.nonfinite;
                stats.paths += totals.paths;
                profile::lap(clock, &mut totals.counters.times.film_ns);
                stats.times.add(&totals.counters.times);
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
    refine_rays: u64,
    refine_resolved: u64,
    probe_shadow_rays: u64,
    refined_pixels: u64,
    refine_shades: u64,
    edge_reasons: [u64; 6],
    counters: ShadeCounters,
    nonfinite: u64,
    paths: u64,
}

/// A worker's buffers for a tile's samples, reused from tile to tile.
#[derive(Default)]
struct TileSamples {
    /// The samples' terms and paths.
    pending: PendingSamples,
    /// Every sample of the tile with its weight, pixel by pixel.
    samples: Vec<(PendingSample, f32)>,
    /// Per pixel (row order): its first sample, sample count and bundle count.
    pixels: Vec<(usize, usize, u32)>,
    /// One pixel's resolved samples.
    values: Vec<(SampleValue, f32)>,
    /// The adaptive refiner's lattice.
    refine: RefineBuffers,
}

impl TileSamples {
    fn clear(&mut self) {
        self.pending.clear();
        self.samples.clear();
        self.pixels.clear();
    }

    /// Ends a pixel whose samples are the last `n` pushed, from `bundles` bundles.
    fn end_pixel(&mut self, n: usize, bundles: u32) {
        self.pixels.push((self.samples.len() - n, n, bundles));
    }
}

thread_local! {
    /// Each render worker's tile sample buffers.
    static TILE_SAMPLES: RefCell<TileSamples> = RefCell::new(TileSamples::default());
}

/// Runs `f` with this worker's tile buffers (a fresh set if they are in use further
/// up the stack, which rendering never does today).
fn with_tile_samples<R>(f: impl FnOnce(&mut TileSamples) -> R) -> R {
    with_worker_buffer(&TILE_SAMPLES, f)
}

/// Runs `f` with the worker-thread buffer in `key`, or with a fresh default one when
/// it is already borrowed further up the stack (nested use must not panic). The one
/// mechanism behind the per-worker buffers that rendering reuses from call to call.
pub(crate) fn with_worker_buffer<T: Default, R>(
    key: &'static std::thread::LocalKey<RefCell<T>>,
    f: impl FnOnce(&mut T) -> R,
) -> R {
    key.with(|cell| match cell.try_borrow_mut() {
        Ok(mut b) => f(&mut b),
        Err(_) => f(&mut T::default()),
    })
}

/// Most samples a supersampled tile shades (queueing their paths) before it traces
/// them and resolves its pixels so far: 4096 keeps a worker's buffers at a few MB
/// whatever `--spp` is (holding a whole 16x16 tile at 1024 spp took ~64 MB per worker),
/// while a batch still holds many more paths than the tracer's packets need. Results
/// do not depend on it (paths are independent of their batch).
const FLUSH_SAMPLES: usize = 4096;

/// Renders one tile with the worker's buffers `b`: its pixels in row order and its
/// counters. Every sample of the tile is shaded first (its paths queued), then the
/// tile's paths are traced together ([`crate::integrator::batch`]), then the pixels
/// are resolved; supersampled tiles do so every [`FLUSH_SAMPLES`] samples.
fn render_tile(
    ctx: &ShadeContext<'_>,
    camera: &Camera,
    rect: PixelRect,
    layout: SampleLayout,
    settings: &RenderSettings,
    centres_only: bool,
    b: &mut TileSamples,
) -> (Vec<FilmPixel>, TileTotals) {
    let mut totals = TileTotals::default();
    let mut out = Vec::with_capacity(rect.area() as usize);
    b.clear();
    if layout.spp() == 1 {
        let clock = profile::start(ctx.profile);
        let tile = TracedTile::trace(camera, ctx.accel, rect, settings.trace);
        profile::lap(clock, &mut totals.counters.times.trace_ns);
        totals.camera_rays += tile.rays_traced();
        let spread = camera.spread(1.0);
        let depth = match settings.aa {
            AaMode::Adaptive { depth } => depth,
            AaMode::Off => 0,
        };
        let mut refiner = (depth > 0).then(|| {
            let buffers = std::mem::take(&mut b.refine);
            Refiner::new(ctx, camera, rect, depth, settings.seed, buffers)
        });
        let mut edges = Vec::new();
        for y in rect.y0..rect.y1 {
            for x in rect.x0..rect.x1 {
                let (rays, hits) = tile.bundle(x, y);
                if let Some(r) = refiner.as_mut() {
                    let clock = profile::start(ctx.profile);
                    r.seed(x, y, &rays, &hits);
                    let reason = r.edge_reason(x, y);
                    profile::lap(clock, &mut totals.counters.times.detect_ns);
                    if let Some(reason) = reason {
                        totals.edge_reasons[reason as usize] += 1;
                        edges.push((x, y));
                        // Filled in below, once the tile's refinement rays are traced.
                        b.end_pixel(0, 0);
                        continue;
                    }
                }
                let mut sampler = PixelSampler::new(settings.seed, x, y);
                let counters = &mut totals.counters;
                let v = ctx.shade(&rays, &hits, spread, &mut sampler, counters, &mut b.pending);
                b.samples.push((v, 1.0));
                b.end_pixel(1, 1);
            }
        }
        if let Some(r) = refiner.as_mut() {
            let refined = r.refine(&edges, &mut totals.counters, &mut b.pending, &mut b.samples);
            for (&(x, y), range) in edges.iter().zip(refined) {
                let i = ((y - rect.y0) * rect.width() + (x - rect.x0)) as usize;
                b.pixels[i] = range;
            }
            totals.refine_rays = r.rays_traced();
            totals.refine_resolved = r.rays_resolved();
            totals.probe_shadow_rays = r.probe_shadow_rays();
            totals.counters.shadow_rays += r.probe_shadow_rays();
            totals.refined_pixels = edges.len() as u64;
            totals.refine_shades = r.shades();
            totals.camera_rays += r.rays_traced();
        }
        if let Some(r) = refiner {
            b.refine = r.into_buffers();
        }
    } else {
        let n = layout.spp() as usize;
        let mut rays: Vec<Ray> = Vec::with_capacity(n * 5);
        let mut hits: Vec<Option<Hit>> = vec![None; n * 5];
        // Per-pixel buffers, allocated once per tile.
        let mut sizes = Vec::with_capacity(n);
        let mut centres: Vec<Ray> = Vec::with_capacity(n);
        let mut centre_hits: Vec<Option<Hit>> = Vec::with_capacity(n);
        for y in rect.y0..rect.y1 {
            for x in rect.x0..rect.x1 {
                rays.clear();
                sizes.clear();
                for i in 0..layout.spp() {
                    let s = layout.sample(x, y, i);
                    rays.extend_from_slice(&camera.sub_bundle(s.center, s.size));
                    sizes.push(s.size);
                }
                if centres_only {
                    // One ray per sample: only the centres are traced (16-wide groups);
                    // the corners keep their rays, unhit, for the tangent-plane footprint.
                    centres.clear();
                    centres.extend(rays.iter().step_by(5).copied());
                    centre_hits.clear();
                    centre_hits.resize(centres.len(), None);
                    ctx.accel.intersect_packets(
                        &centres,
                        &mut centre_hits,
                        crate::accel::MAX_PACKET,
                    );
                    hits.fill(None);
                    for (i, h) in centre_hits.iter().enumerate() {
                        hits[5 * i] = *h;
                    }
                    totals.camera_rays += centres.len() as u64;
                } else {
                    // All of a pixel's sample rays are close: trace them as 16-wide groups.
                    ctx.accel.intersect_packets(&rays, &mut hits, crate::accel::MAX_PACKET);
                    totals.camera_rays += rays.len() as u64;
                }
                let mut sampler = PixelSampler::new(settings.seed, x, y);
                for (i, size) in sizes.iter().enumerate() {
                    sampler.start(i as u32);
                    let mut r = [Ray::INACTIVE; 5];
                    let mut h = [None; 5];
                    r.copy_from_slice(&rays[i * 5..i * 5 + 5]);
                    h.copy_from_slice(&hits[i * 5..i * 5 + 5]);
                    let spread = camera.spread(size.max_element());
                    let counters = &mut totals.counters;
                    let v = ctx.shade(&r, &h, spread, &mut sampler, counters, &mut b.pending);
                    b.samples.push((v, 1.0));
                }
                b.end_pixel(n, layout.spp());
                if b.samples.len() >= FLUSH_SAMPLES {
                    flush_tile(ctx, b, &mut out, &mut totals);
                }
            }
        }
    }
    flush_tile(ctx, b, &mut out, &mut totals);
    totals.camera_rays += totals.counters.extra_rays;
    (out, totals)
}

/// Traces the paths the samples in `b` queued, resolves `b`'s pixels into `out` (in
/// order) and empties `b` for the pixels that follow.
fn flush_tile(
    ctx: &ShadeContext<'_>,
    b: &mut TileSamples,
    out: &mut Vec<FilmPixel>,
    totals: &mut TileTotals,
) {
    if let Some(tracer) = ctx.tracer {
        let clock = profile::start(ctx.profile);
        let pc = b.pending.run(tracer);
        profile::lap(clock, &mut totals.counters.times.shade_ns);
        totals.counters.shadow_rays += pc.shadow_rays;
        totals.counters.extra_rays += pc.bounce_rays;
        totals.paths += b.pending.paths() as u64;
    }
    for &(first, len, bundles) in &b.pixels {
        b.values.clear();
        let pending = &b.pending;
        b.values.extend(b.samples[first..first + len].iter().map(|(s, w)| (pending.value(s), *w)));
        out.push(resolve(&mut b.values, bundles, &mut totals.nonfinite));
    }
    b.clear();
}

/// Combines a pixel's samples `(value, weight)` (weights: equal for `--spp N`, the
/// sub-pixels' areas for refined pixels), which come from `bundles` sub-pixel bundles
/// (the `aa.samples` AOV); non-finite radiance channels become 0 and are counted.
fn resolve(samples: &mut [(SampleValue, f32)], bundles: u32, nonfinite: &mut u64) -> FilmPixel {
    let mut weight = 0.0;
    let mut rgb = Vec3::ZERO;
    let mut alpha = 0.0;
    let mut surface = SurfaceAccumulator::default();
    for (s, w) in samples.iter_mut() {
        if !s.rgb.is_finite() || !s.alpha.is_finite() {
            *nonfinite += 1;
            s.rgb = Vec3::select(s.rgb.is_finite_mask(), s.rgb, Vec3::ZERO);
            if !s.alpha.is_finite() {
                s.alpha = 0.0;
            }
        }
        weight += *w;
        rgb += *w * s.rgb;
        alpha += *w * s.alpha;
        if let Some(v) = &s.surface {
            surface.add(v, *w);
        }
    }
    let weight = if weight > 0.0 { weight } else { 1.0 };
    FilmPixel {
        rgba: (rgb / weight).extend(alpha / weight),
        surface: surface.finish(),
        samples: bundles as f32,
    }
}
