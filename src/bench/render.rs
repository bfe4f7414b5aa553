//! The render section of `satrender bench`: whole renders through the renderer's own
//! entry point ([`crate::render::Renderer::render`], the settings `satrender render`
//! uses by default), per backend, texture filter and thread count.
//!
//! Rows (`"strategy": "render"`) give the full render's bundles/s from the median of
//! unprofiled timed runs (texture preparation excluded, film allocation included),
//! its ratio to the same backend's shared-corner tracing rate, and the share of each
//! stage (trace / footprint / filter / shade / film / detect, rest = other) from one extra
//! profiled render ([`crate::render::profile`]). One filter's textures are prepared
//! at a time (mip chains and tables of every filter at once would not fit in memory),
//! and its configurations are timed round-robin, as the tracing rows are.
//!
//! Rows carry their integrator. Path-integrator rows (`--integrator path` at one sample
//! per pixel, default depth, the default rig's sky becoming a sampled environment) are
//! rendered with the default filter only ([`path_filter`]). `mpaths_per_s` counts the
//! paths the tracer traced (one per shaded surface layer of a sample: a pixel, or each
//! leaf and corner of a refined one; the batched tracer of
//! [`crate::integrator::batch`]) and `mrays_per_s` camera, bounce and shadow rays.

use super::backend::{BuiltAccel, EMBREE_C};
use super::report::{Breakdown, RenderRow, Row};
use super::stats::Timing;
use super::BenchError;
use crate::camera::Camera;
use crate::integrator::IntegratorKind;
use crate::render::{RenderSettings, RenderStats, Renderer};
use crate::scene::Scene;
use crate::texture::FilterKind;
use std::time::Instant;

/// The settings of a default `satrender render` (one bundle per pixel with adaptive
/// edge refinement, shadows, the sky, specular antialiasing).
pub fn default_render_settings() -> RenderSettings {
    RenderSettings::default()
}

/// The filter path-integrator rows use: the default one when it is among `filters`,
/// else the first (`None` without filters).
pub fn path_filter(filters: &[FilterKind]) -> Option<FilterKind> {
    let default = FilterKind::default();
    filters.contains(&default).then_some(default).or_else(|| filters.first().copied())
}

/// Name of `integrator` in rows (as on the command line).
pub fn integrator_name(integrator: IntegratorKind) -> &'static str {
    match integrator {
        IntegratorKind::Direct => "direct",
        IntegratorKind::Path => "path",
    }
}

/// Name of `filter` in rows (as on the command line).
pub fn filter_name(filter: FilterKind) -> &'static str {
    match filter {
        FilterKind::Nearest => "nearest",
        FilterKind::Bilinear => "bilinear",
        FilterKind::Trilinear => "trilinear",
        FilterKind::Sat => "sat",
        FilterKind::Ewa => "ewa",
    }
}

/// Everything the render section needs from the tracing part of the run.
pub struct RenderBench<'a> {
    /// Scene name in rows.
    pub name: &'a str,
    /// The scene.
    pub scene: &'a Scene,
    /// Built backends (the raw-C baseline is skipped: it does not render).
    pub built: &'a [BuiltAccel],
    /// The camera the tracing rows used.
    pub camera: &'a Camera,
    /// One pool per thread count.
    pub pools: &'a [rayon::ThreadPool],
    /// Thread count of each pool.
    pub threads: &'a [usize],
    /// Timed runs per configuration.
    pub runs: usize,
    /// Shortest timed run (renders repeated until it is reached).
    pub min_run_seconds: f64,
    /// The tracing rows, for the ratio column.
    pub tracing: &'a [Row],
}

impl RenderBench<'_> {
    /// Measures every backend x thread count for each filter under the direct
    /// integrator (when `integrators` has it) and for [`path_filter`] under the path
    /// integrator (when it has that).
    pub fn run(
        &self,
        filters: &[FilterKind],
        integrators: &[IntegratorKind],
        log: &mut dyn FnMut(&str),
    ) -> Result<Vec<RenderRow>, BenchError> {
        let renderable: Vec<&BuiltAccel> =
            self.built.iter().filter(|b| b.name != EMBREE_C).collect();
        let mut rows = Vec::new();
        let path_with =
            path_filter(filters).filter(|_| integrators.contains(&IntegratorKind::Path));
        for &filter in filters {
            // Direct first: switching a renderer to the path integrator turns the default
            // rig's flat sky into an environment, for good.
            let mut kinds = Vec::new();
            if integrators.contains(&IntegratorKind::Direct) {
                kinds.push(IntegratorKind::Direct);
            }
            if path_with == Some(filter) {
                kinds.push(IntegratorKind::Path);
            }
            if kinds.is_empty() {
                continue;
            }
            log(&format!(
                "{}: preparing textures for render rows ({})",
                self.name,
                filter_name(filter)
            ));
            let prep_pool = &self.pools[self.pools.len() - 1];
            let mut renderers: Vec<Renderer<'_>> = prep_pool.install(|| {
                renderable
                    .iter()
                    .map(|b| Renderer::new(self.scene, b.accel.as_ref(), filter))
                    .collect()
            });
            for integrator in kinds {
                let settings = RenderSettings { integrator, ..default_render_settings() };
                for r in &mut renderers {
                    r.set_profiling(false);
                    if integrator == IntegratorKind::Path {
                        r.set_environment(None, integrator);
                    }
                }
                rows.extend(self.measure(&mut renderers, &renderable, filter, &settings, log)?);
            }
        }
        Ok(rows)
    }

    /// The rows of one filter and integrator: every renderer x thread count.
    fn measure(
        &self,
        renderers: &mut [Renderer<'_>],
        renderable: &[&BuiltAccel],
        filter: FilterKind,
        settings: &RenderSettings,
        log: &mut dyn FnMut(&str),
    ) -> Result<Vec<RenderRow>, BenchError> {
        let label = format!("{}, {}", filter_name(filter), integrator_name(settings.integrator));
        let mut rows = Vec::new();
        {
            // (renderer, pool, renders per run, seconds per render, stats)
            let mut configs = Vec::new();
            for (ri, renderer) in renderers.iter().enumerate() {
                for (pi, pool) in self.pools.iter().enumerate() {
                    let start = Instant::now();
                    let stats = self.render_once(renderer, settings, pool)?;
                    let once = start.elapsed().as_secs_f64().max(1e-6);
                    let per_run = (self.min_run_seconds / once).ceil().clamp(1.0, 1000.0) as usize;
                    configs.push((ri, pi, per_run, Vec::with_capacity(self.runs), stats));
                }
            }
            for run in 0..self.runs {
                log(&format!("{}: render run {} of {} ({label})", self.name, run + 1, self.runs));
                for (ri, pi, per_run, seconds, _) in &mut configs {
                    let pool = &self.pools[*pi];
                    let mut total = 0.0;
                    for _ in 0..*per_run {
                        total += self.render_once(&renderers[*ri], settings, pool)?.seconds;
                    }
                    seconds.push(total / *per_run as f64);
                }
            }
            for r in renderers.iter_mut() {
                r.set_profiling(true);
            }
            for (ri, pi, _, seconds, stats) in &configs {
                let (threads, pool) = (&self.threads[*pi], &self.pools[*pi]);
                let profiled = self.render_once(&renderers[*ri], settings, pool)?;
                let Some(t) = Timing::from_runs(seconds) else { continue };
                let backend = renderable[*ri].name;
                let secs = t.median.max(f64::MIN_POSITIVE);
                let mbundles = stats.bundles as f64 / secs / 1e6;
                let tracing = self
                    .tracing
                    .iter()
                    .find(|r| {
                        r.backend == backend
                            && r.strategy == "shared-corners"
                            && r.threads == *threads
                    })
                    .map(|r| r.mbundles_per_s);
                rows.push(RenderRow {
                    backend,
                    strategy: "render",
                    filter: filter_name(filter),
                    integrator: integrator_name(settings.integrator),
                    threads: *threads,
                    scene: self.name.to_string(),
                    mbundles_per_s: mbundles,
                    mrays_per_s: (stats.camera_rays + stats.shadow_rays) as f64 / secs / 1e6,
                    rays_per_bundle: (stats.camera_rays + stats.shadow_rays) as f64
                        / stats.bundles.max(1) as f64,
                    mpaths_per_s: stats.paths as f64 / secs / 1e6,
                    runs: t.runs,
                    median_s: t.median,
                    spread: t.spread(),
                    ratio_to_tracing: tracing.map(|tr| mbundles / tr),
                    profiled_mbundles_per_s: profiled.bundles_per_second() / 1e6,
                    breakdown: Breakdown::of(&profiled, *threads),
                });
            }
        }
        Ok(rows)
    }

    fn render_once(
        &self,
        renderer: &Renderer<'_>,
        settings: &RenderSettings,
        pool: &rayon::ThreadPool,
    ) -> Result<RenderStats, BenchError> {
        let (_, stats) = pool
            .install(|| renderer.render(self.camera, settings, &|_| {}))
            .map_err(|e| BenchError::Config(format!("{}: render failed: {e}", self.name)))?;
        Ok(stats)
    }
}
