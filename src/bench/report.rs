//! Benchmark results: rows, the stdout table and the JSON report.

use serde::Serialize;
use std::fmt::Write;

/// One measured (scene, backend, strategy, thread count).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Row {
    /// Backend name.
    pub backend: &'static str,
    /// Strategy name.
    pub strategy: &'static str,
    /// Threads in the rayon pool.
    pub threads: usize,
    /// Scene name.
    pub scene: String,
    /// Triangles in the scene.
    pub triangles: usize,
    /// Million pixel bundles (5 logical rays each) per second, from the median run.
    pub mbundles_per_s: f64,
    /// Million rays actually traced per second (shared corners trace ~2.1 per bundle).
    pub mrays_per_s: f64,
    /// Rays traced per bundle by this strategy.
    pub rays_per_bundle: f64,
    /// Fraction of bundle rays that hit geometry.
    pub hit_fraction: f64,
    /// Hit checksum over per-pixel bundle results, hex (identical for every thread
    /// count, and for every strategy of one backend but Embree's, whose single-ray and
    /// packet kernels may split an edge tie differently: `BuiltAccel::strategy_ties`).
    pub checksum: String,
    /// Timed runs.
    pub runs: usize,
    /// Frames traced per timed run (the times are per frame).
    pub frames_per_run: usize,
    /// Median over runs of the seconds per frame.
    pub median_s: f64,
    /// Fastest run, seconds.
    pub min_s: f64,
    /// Slowest run, seconds.
    pub max_s: f64,
    /// `(max - min) / median`.
    pub spread: f64,
    /// `mbundles_per_s` over the best Embree row of the same scene and thread count
    /// (`null` when Embree was not run).
    pub ratio_to_best_embree: Option<f64>,
}

/// One full-render measurement (`"strategy": "render"`): a backend rendering the
/// scene with one texture filter on one thread count ([`super::render`]).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RenderRow {
    /// Backend name.
    pub backend: &'static str,
    /// Always `"render"`.
    pub strategy: &'static str,
    /// Texture filter.
    pub filter: &'static str,
    /// Integrator (`direct`, or `path`: then a bundle is one pixel's camera path and
    /// the rays include bounces).
    pub integrator: &'static str,
    /// Threads in the rayon pool.
    pub threads: usize,
    /// Scene name.
    pub scene: String,
    /// Million bundles (pixels at one sample) rendered per second, median run.
    pub mbundles_per_s: f64,
    /// Million rays (camera incl. refinement and bounces, + shadow) per second.
    pub mrays_per_s: f64,
    /// Rays traced per bundle (camera incl. refinement and bounces, + shadow).
    pub rays_per_bundle: f64,
    /// Million paths traced per second (one per shaded surface layer of a sample, so
    /// refined pixels count each leaf; 0 without sampled light).
    pub mpaths_per_s: f64,
    /// Timed runs.
    pub runs: usize,
    /// Median seconds per render (tracing and shading; texture preparation excluded).
    pub median_s: f64,
    /// `(max - min) / median`.
    pub spread: f64,
    /// `mbundles_per_s` over the same backend's shared-corner tracing rate at the same
    /// thread count (the issue-14 goal is >= 1/3).
    pub ratio_to_tracing: Option<f64>,
    /// Throughput of the profiled render the breakdown comes from (clock reads cost).
    pub profiled_mbundles_per_s: f64,
    /// Where the profiled render's time went.
    pub breakdown: Breakdown,
}

/// Fractions of a render's thread time (threads x wall seconds) per stage.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Breakdown {
    /// Tracing the primary bundles.
    pub trace: f64,
    /// UV footprints.
    pub footprint: f64,
    /// Material evaluation (texture filtering).
    pub filter: f64,
    /// Lighting and shadow rays.
    pub shade: f64,
    /// Copying tiles into the film.
    pub film: f64,
    /// Adaptive antialiasing's edge tests, light-mask probes, lattice and grouping
    /// (its rays count as trace, its shading as footprint, filter and shade).
    pub detect: f64,
    /// Everything else (and idle threads at the end of the render).
    pub other: f64,
}

impl Breakdown {
    /// The breakdown of a profiled render on `threads` threads.
    pub fn of(stats: &crate::render::RenderStats, threads: usize) -> Self {
        let total = (stats.seconds * threads as f64 * 1e9).max(1.0);
        let t = &stats.times;
        let f = |ns: u64| ns as f64 / total;
        Self {
            trace: f(t.trace_ns),
            footprint: f(t.footprint_ns),
            filter: f(t.filter_ns),
            shade: f(t.shade_ns),
            film: f(t.film_ns),
            detect: f(t.detect_ns),
            other: (1.0 - f(t.total_ns())).max(0.0),
        }
    }
}

/// Build facts of one backend on one scene.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct BuildRow {
    /// Backend name.
    pub backend: &'static str,
    /// Wall-clock build seconds.
    pub build_s: f64,
    /// Bytes held by the structure, as the backend reports them.
    pub memory_bytes: usize,
}

/// How a backend's results compare with the reference backend's.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct CrossCheck {
    /// The backend checked.
    pub backend: &'static str,
    /// The backend it was compared with.
    pub reference: &'static str,
    /// Rays whose hit triangle differs (edge and vertex ties).
    pub differing_rays: usize,
    /// Rays compared.
    pub total_rays: usize,
    /// Most differing rays accepted.
    pub allowed_rays: usize,
}

/// Everything measured on one scene.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct SceneReport {
    /// Scene name.
    pub scene: String,
    /// Triangles.
    pub triangles: usize,
    /// Image width and height.
    pub image: (u32, u32),
    /// Builds per backend.
    pub builds: Vec<BuildRow>,
    /// Cross-backend agreement.
    pub cross_checks: Vec<CrossCheck>,
    /// Measured rows.
    pub rows: Vec<Row>,
    /// Full-render rows (empty without render filters).
    pub render_rows: Vec<RenderRow>,
}

/// The whole run, as written by `--json`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Report {
    /// CPU model and logical CPU count.
    pub machine: String,
    /// The command line that produced it.
    pub command: String,
    /// Per-scene results.
    pub scenes: Vec<SceneReport>,
    /// All rows of all scenes (the machine-readable table).
    pub rows: Vec<Row>,
    /// All full-render rows of all scenes.
    pub render_rows: Vec<RenderRow>,
}

impl Report {
    /// The report over `scenes`.
    pub fn new(machine: String, command: String, scenes: Vec<SceneReport>) -> Self {
        let rows = scenes.iter().flat_map(|s| s.rows.iter().cloned()).collect();
        let render_rows = scenes.iter().flat_map(|s| s.render_rows.iter().cloned()).collect();
        Self { machine, command, scenes, rows, render_rows }
    }

    /// The human-readable table.
    pub fn table(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "machine: {}", self.machine);
        for s in &self.scenes {
            let _ = writeln!(
                out,
                "\nscene {} — {} triangles, {}x{} pixels",
                s.scene,
                group_thousands(s.triangles),
                s.image.0,
                s.image.1
            );
            for b in &s.builds {
                let _ = writeln!(
                    out,
                    "  build {:<8} {:>8.3} s  {:>8.1} MiB",
                    b.backend,
                    b.build_s,
                    b.memory_bytes as f64 / (1024.0 * 1024.0)
                );
            }
            for c in &s.cross_checks {
                let _ = writeln!(
                    out,
                    "  {} vs {}: {} of {} rays hit a different triangle (edge ties; at most {} allowed)",
                    c.backend, c.reference, c.differing_rays, c.total_rays, c.allowed_rays
                );
            }
            let _ = writeln!(
                out,
                "  {:<8} {:<19} {:>3} {:>10} {:>8} {:>7} {:>6} {:>10} {:>7} {:>6}  checksum",
                "backend",
                "strategy",
                "thr",
                "Mbundle/s",
                "Mray/s",
                "ray/px",
                "hit%",
                "median ms",
                "spread",
                "ratio"
            );
            for r in &s.rows {
                let ratio = r.ratio_to_best_embree.map_or("-".to_string(), |v| format!("{v:.2}"));
                let _ = writeln!(
                    out,
                    "  {:<8} {:<19} {:>3} {:>10.3} {:>8.2} {:>7.2} {:>6.1} {:>10.2} {:>6.1}% {:>6}  {}",
                    r.backend,
                    r.strategy,
                    r.threads,
                    r.mbundles_per_s,
                    r.mrays_per_s,
                    r.rays_per_bundle,
                    100.0 * r.hit_fraction,
                    1e3 * r.median_s,
                    100.0 * r.spread,
                    ratio,
                    r.checksum
                );
            }
            for line in s.shared_corner_ratios() {
                let _ = writeln!(out, "  {line}");
            }
            if !s.render_rows.is_empty() {
                let _ = writeln!(
                    out,
                    "  render (default settings; Mpath/s: paths traced, one per shaded layer and leaf; Mray/s: camera + bounce + shadow; shares of thread time from one profiled render)\n  {:<8} {:<9} {:<6} {:>3} {:>10} {:>8} {:>7} {:>8} {:>10} {:>7} {:>8} {:>6} {:>10} {:>7} {:>6} {:>6} {:>6} {:>6}",
                    "backend", "filter", "integr", "thr", "Mbundle/s", "Mpath/s", "ray/px", "Mray/s", "median ms", "spread", "vs trace",
                    "trace", "footprint", "filter", "shade", "film", "detect", "other"
                );
                for r in &s.render_rows {
                    let ratio = r.ratio_to_tracing.map_or("-".to_string(), |v| format!("{v:.2}"));
                    let b = r.breakdown;
                    let pct = |v: f64| format!("{:.1}%", 100.0 * v);
                    let _ = writeln!(
                        out,
                        "  {:<8} {:<9} {:<6} {:>3} {:>10.3} {:>8.3} {:>7.2} {:>8.3} {:>10.2} {:>6.1}% {:>8} {:>6} {:>10} {:>7} {:>6} {:>6} {:>6} {:>6}",
                        r.backend,
                        r.filter,
                        r.integrator,
                        r.threads,
                        r.mbundles_per_s,
                        r.mpaths_per_s,
                        r.rays_per_bundle,
                        r.mrays_per_s,
                        1e3 * r.median_s,
                        100.0 * r.spread,
                        ratio,
                        pct(b.trace),
                        pct(b.footprint),
                        pct(b.filter),
                        pct(b.shade),
                        pct(b.film),
                        pct(b.detect),
                        pct(b.other)
                    );
                }
            }
        }
        out
    }
}

impl SceneReport {
    /// Shared-corner throughput ratios per thread count: the wrapper over the raw-C
    /// baseline, the BVH over the wrapper (the issue-14 targets are >= 0.9 and >= 0.8).
    pub fn shared_corner_ratios(&self) -> Vec<String> {
        let rate = |backend: &str, threads: usize| {
            self.rows
                .iter()
                .find(|r| {
                    r.backend == backend && r.strategy == "shared-corners" && r.threads == threads
                })
                .map(|r| r.mbundles_per_s)
        };
        let mut threads: Vec<usize> = self.rows.iter().map(|r| r.threads).collect();
        threads.sort_unstable();
        threads.dedup();
        let mut lines = Vec::new();
        for t in threads {
            let (c, e, b) = (rate("embree-c", t), rate("embree", t), rate("bvh", t));
            if let (Some(c), Some(e)) = (c, e) {
                lines.push(format!(
                    "shared corners, {t} thread(s): embree / embree-c = {:.2}",
                    e / c
                ));
            }
            if let (Some(e), Some(b)) = (e, b) {
                lines.push(format!("shared corners, {t} thread(s): bvh / embree = {:.2}", b / e));
            }
        }
        lines
    }
}

fn group_thousands(n: usize) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// CPU model (from `/proc/cpuinfo` where there is one) and logical CPU count.
pub fn machine_description() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string());
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{model}, {cpus} logical CPUs")
}
