//! Running a benchmark on one scene: build, lay out, verify, time.
//!
//! Every configuration (backend x strategy x thread count) is first traced once
//! untimed; that pass warms caches and yields the per-pixel results whose checksum
//! must match the backend's first configuration exactly, and (within
//! [`EDGE_TIE_TOLERANCE`], or [`INSTANCED_TIE_TOLERANCE`] through instances) the reference backend's. Then the timed runs go round-robin
//! over all configurations, `runs` times (each run tracing the frame often enough to
//! last [`BenchConfig::min_run_seconds`]): on a shared, noisy machine a slow spell
//! then hits every configuration alike instead of one, so ratios measured in one run
//! stay meaningful. Only `Accel::intersect_packets` is timed: ray generation and
//! bundle assembly happen outside the timed region (they are the same for every
//! backend).

use super::backend::{self, Backend, BuiltAccel};
use super::checksum::{BundleResults, EDGE_TIE_TOLERANCE, INSTANCED_TIE_TOLERANCE};
use super::layout::{FrameRays, RayOrder, TileRays};
use super::render::RenderBench;
use super::report::{BuildRow, CrossCheck, Row, SceneReport};
use super::stats::Timing;
use super::{BenchError, Strategy};
use crate::camera::Camera;
use crate::integrator::IntegratorKind;
use crate::ray::{Hit, HitBlock, BLOCK_LANES};
use crate::scene::Scene;
use crate::texture::FilterKind;
use rayon::prelude::*;
use std::time::Instant;

/// What to measure.
#[derive(Clone, Debug)]
pub struct BenchConfig {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Timed runs per configuration.
    pub runs: usize,
    /// Thread counts (one rayon pool each).
    pub threads: Vec<usize>,
    /// Tile side in pixels (the unit of parallel work and of the shared-corner grid).
    pub tile: u32,
    /// Backends, the first one the reference for cross-backend checks.
    pub backends: Vec<Backend>,
    /// Shortest timed run: a run traces the frame as many times as it takes (at least
    /// once), so that short frames are not timed at the clock's and the scheduler's
    /// granularity. 0 traces each frame once per run.
    pub min_run_seconds: f64,
    /// Texture filters of the render rows ([`super::render`]); empty: no render rows.
    pub render_filters: Vec<FilterKind>,
    /// Integrators of the render rows: direct rows for every filter, path rows for the
    /// default filter only ([`super::render::path_filter`]).
    pub render_integrators: Vec<IntegratorKind>,
}

impl BenchConfig {
    fn validate(&self) -> Result<(), BenchError> {
        let bad = |m: &str| Err(BenchError::Config(m.to_string()));
        if self.width == 0 || self.height == 0 {
            return bad("image width and height must be at least 1");
        }
        if self.runs == 0 {
            return bad("runs must be at least 1");
        }
        if self.threads.is_empty() || self.threads.contains(&0) {
            return bad("thread counts must be at least 1");
        }
        if self.tile == 0 {
            return bad("tile size must be at least 1");
        }
        if self.backends.is_empty() {
            return bad("no backend selected");
        }
        if !(self.min_run_seconds.is_finite() && self.min_run_seconds >= 0.0) {
            return bad("the shortest run must be a finite number of seconds >= 0");
        }
        Ok(())
    }
}

/// The camera `satrender render` uses without camera flags
/// ([`crate::camera::choose::default_camera`]).
pub fn scene_camera(scene: &Scene, width: u32, height: u32) -> Camera {
    crate::camera::choose::default_camera(scene, width, height)
}

/// One tile's results: per slot, or per 16-lane block for block strategies.
#[derive(Clone, Debug)]
pub struct TileHits {
    /// Per-slot hits (strategies tracing `Ray` slices).
    pub slots: Vec<Option<Hit>>,
    /// Per-block hits ([`Strategy::traces_blocks`]); empty for other orders.
    pub blocks: Vec<HitBlock>,
    /// Which of the two the last trace filled.
    from_blocks: bool,
}

impl TileHits {
    /// Buffers for `tile`.
    pub fn new(tile: &TileRays) -> Self {
        Self {
            slots: vec![None; tile.rays.len()],
            blocks: vec![HitBlock::EMPTY; tile.blocks.len()],
            from_blocks: false,
        }
    }

    /// The hit of slot `k` from the last trace.
    pub fn get(&self, k: usize) -> Option<Hit> {
        if self.from_blocks {
            self.blocks[k / BLOCK_LANES].get(k % BLOCK_LANES)
        } else {
            self.slots[k]
        }
    }
}

/// Traces `frame` into `hits` (one buffer per tile) with `strategy` on `pool`.
pub fn trace_frame(
    accel: &dyn crate::accel::Accel,
    frame: &FrameRays,
    hits: &mut [TileHits],
    strategy: Strategy,
    pool: &rayon::ThreadPool,
) {
    pool.install(|| {
        frame.tiles.par_iter().zip(hits.par_iter_mut()).for_each(|(tile, hits)| {
            hits.from_blocks = strategy.traces_blocks() && !tile.blocks.is_empty();
            if hits.from_blocks {
                accel.intersect_blocks(&tile.blocks, &mut hits.blocks);
                return;
            }
            for seg in &tile.segments {
                let r = seg.range.clone();
                let width = strategy.width(seg.kind);
                accel.intersect_packets(&tile.rays[r.clone()], &mut hits.slots[r], width);
            }
        })
    });
}

/// Hit buffers matching `frame`'s tiles.
pub fn hit_buffers(frame: &FrameRays) -> Vec<TileHits> {
    frame.tiles.iter().map(TileHits::new).collect()
}

struct Measured {
    backend: usize,
    strategy: Strategy,
    pool: usize,
    checksum: u64,
    hit_fraction: f64,
    /// Frames traced per timed run.
    frames: usize,
    /// Seconds per frame of each timed run.
    seconds: Vec<f64>,
}

/// Benchmarks `scene` (named `name` in the report) as `config` says; `log` receives
/// progress lines.
pub fn bench_scene(
    name: &str,
    scene: &Scene,
    config: &BenchConfig,
    log: &mut dyn FnMut(&str),
) -> Result<SceneReport, BenchError> {
    config.validate()?;
    let mut built: Vec<BuiltAccel> = Vec::new();
    for &b in &config.backends {
        log(&format!("{name}: building {} over {} triangles", b.name(), scene.triangle_count()));
        built.extend(backend::build_with_baseline(b, scene).map_err(|source| {
            BenchError::Build { scene: name.to_string(), backend: b.name(), source }
        })?);
    }
    bench_built(name, scene, &built, config, log)
}

/// Benchmarks already built backends on `scene` (the first is the cross-check
/// reference); `config.backends` is ignored.
pub fn bench_built(
    name: &str,
    scene: &Scene,
    built: &[BuiltAccel],
    config: &BenchConfig,
    log: &mut dyn FnMut(&str),
) -> Result<SceneReport, BenchError> {
    config.validate()?;
    if built.is_empty() {
        return Err(BenchError::Config("no backend selected".into()));
    }
    let camera = scene_camera(scene, config.width, config.height);
    let triangles = scene.triangle_count();
    let mut orders: Vec<RayOrder> = Vec::new();
    for b in built {
        for s in b.strategies {
            if !orders.contains(&s.order()) {
                orders.push(s.order());
            }
        }
    }
    log(&format!("{name}: generating {}x{} bundles", config.width, config.height));
    let frames: Vec<FrameRays> = orders
        .iter()
        .map(|&o| FrameRays::new(&camera, config.width, config.height, config.tile, o))
        .collect();
    let mut hits: Vec<Vec<TileHits>> = frames.iter().map(hit_buffers).collect();
    let frame_of = |s: Strategy| orders.iter().position(|&o| o == s.order()).unwrap_or(0);

    let pools = config
        .threads
        .iter()
        .map(|&t| rayon::ThreadPoolBuilder::new().num_threads(t).build())
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| BenchError::Config(format!("cannot start thread pool: {e}")))?;

    // Untimed verification pass over every configuration.
    let mut measured: Vec<Measured> = Vec::new();
    let mut reference: Vec<(Strategy, BundleResults)> = Vec::new();
    let mut cross_checks = Vec::new();
    for (bi, b) in built.iter().enumerate() {
        for &strategy in b.strategies {
            for (pi, pool) in pools.iter().enumerate() {
                log(&format!(
                    "{name}: checking {} {} on {} thread(s)",
                    b.name,
                    strategy.name(),
                    config.threads[pi]
                ));
                let f = frame_of(strategy);
                trace_frame(b.accel.as_ref(), &frames[f], &mut hits[f], strategy, pool);
                let results = BundleResults::gather(&frames[f], &hits[f]);
                if reference.len() == bi {
                    if let Some((_, first)) = reference.first() {
                        let d = first.disagreement(&results);
                        let two_level = b.stats.instances > 0 || built[0].stats.instances > 0;
                        let tolerance =
                            if two_level { INSTANCED_TIE_TOLERANCE } else { EDGE_TIE_TOLERANCE };
                        let allowed = (tolerance * d.total as f64).floor() as usize;
                        cross_checks.push(CrossCheck {
                            backend: b.name,
                            reference: built[0].name,
                            differing_rays: d.rays,
                            total_rays: d.total,
                            allowed_rays: allowed,
                        });
                        if d.rays > allowed {
                            return Err(BenchError::BackendDisagreement {
                                scene: name.to_string(),
                                backend: b.name,
                                reference: built[0].name,
                                rays: d.rays,
                                total: d.total,
                                allowed,
                                first_pixel: d.first_pixel,
                            });
                        }
                    }
                    reference.push((strategy, results.clone()));
                } else {
                    let (ref_strategy, ref_results) = &reference[bi];
                    let d = ref_results.disagreement(&results);
                    if d.rays > (b.strategy_ties * d.total as f64).floor() as usize {
                        return Err(BenchError::ChecksumMismatch {
                            scene: name.to_string(),
                            backend: b.name,
                            strategy: strategy.name(),
                            threads: config.threads[pi],
                            reference: ref_strategy.name(),
                            rays: d.rays,
                            first_pixel: d.first_pixel,
                        });
                    }
                }
                // Calibrate frames per run on a warm pass.
                let start = Instant::now();
                trace_frame(b.accel.as_ref(), &frames[f], &mut hits[f], strategy, pool);
                let once = start.elapsed().as_secs_f64().max(1e-6);
                let frames_per_run = (config.min_run_seconds / once).ceil().clamp(1.0, 10_000.0);
                measured.push(Measured {
                    backend: bi,
                    strategy,
                    pool: pi,
                    checksum: results.checksum(),
                    hit_fraction: results.hit_fraction(),
                    frames: frames_per_run as usize,
                    seconds: Vec::with_capacity(config.runs),
                });
            }
        }
    }

    // Timed runs, round-robin over all configurations.
    for run in 0..config.runs {
        log(&format!("{name}: timed run {} of {}", run + 1, config.runs));
        for m in &mut measured {
            let f = frame_of(m.strategy);
            let start = Instant::now();
            for _ in 0..m.frames {
                trace_frame(
                    built[m.backend].accel.as_ref(),
                    &frames[f],
                    &mut hits[f],
                    m.strategy,
                    &pools[m.pool],
                );
            }
            m.seconds.push(start.elapsed().as_secs_f64() / m.frames as f64);
        }
    }

    let mut rows: Vec<Row> = measured
        .iter()
        .filter_map(|m| {
            let t = Timing::from_runs(&m.seconds)?;
            let frame = &frames[frame_of(m.strategy)];
            let secs = t.median.max(f64::MIN_POSITIVE);
            Some(Row {
                backend: built[m.backend].name,
                strategy: m.strategy.name(),
                threads: config.threads[m.pool],
                scene: name.to_string(),
                triangles,
                mbundles_per_s: frame.bundles() as f64 / secs / 1e6,
                mrays_per_s: frame.rays() as f64 / secs / 1e6,
                rays_per_bundle: frame.rays() as f64 / frame.bundles() as f64,
                hit_fraction: m.hit_fraction,
                checksum: format!("{:016x}", m.checksum),
                runs: t.runs,
                frames_per_run: m.frames,
                median_s: t.median,
                min_s: t.min,
                max_s: t.max,
                spread: t.spread(),
                ratio_to_best_embree: None,
            })
        })
        .collect();
    for &threads in &config.threads {
        let best = rows
            .iter()
            .filter(|r| r.backend == "embree" && r.threads == threads)
            .map(|r| r.mbundles_per_s)
            .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))));
        if let Some(best) = best {
            for r in rows.iter_mut().filter(|r| r.threads == threads) {
                r.ratio_to_best_embree = Some(r.mbundles_per_s / best);
            }
        }
    }
    let builds = built
        .iter()
        // The C baseline traces the Embree scene built for the wrapper.
        .filter(|b| b.name != backend::EMBREE_C)
        .map(|b| BuildRow {
            backend: b.name,
            build_s: b.build_seconds,
            memory_bytes: b.stats.memory_bytes,
        })
        .collect();
    let render_rows = RenderBench {
        name,
        scene,
        built,
        camera: &camera,
        pools: &pools,
        threads: &config.threads,
        runs: config.runs,
        min_run_seconds: config.min_run_seconds,
        tracing: &rows,
    }
    .run(&config.render_filters, &config.render_integrators, log)?;
    Ok(SceneReport {
        scene: name.to_string(),
        triangles,
        image: (config.width, config.height),
        builds,
        cross_checks,
        rows,
        render_rows,
    })
}
