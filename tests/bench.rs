//! The benchmark engine on tiny scenes with the brute-force backend: ray orders
//! cover exactly the renderer's bundles, checksums agree across strategies, and
//! disagreements are errors.

use satrender::accel::brute::BruteForce;
use satrender::accel::{Accel, AccelStats};
use satrender::bench::backend::BuiltAccel;
use satrender::bench::backend::{defaults, strategies};
use satrender::bench::checksum::{ray_key, BundleResults, MISS};
use satrender::bench::engine::{bench_built, hit_buffers, scene_camera, trace_frame};
use satrender::bench::layout::{FrameRays, RayOrder};
use satrender::bench::report::Report;
use satrender::bench::stats::Timing;
use satrender::bench::terrain::terrain_scene;
use satrender::bench::{bench_scene, Backend, BenchConfig, BenchError, Strategy};
use satrender::integrator::IntegratorKind;
use satrender::ray::{Hit, Ray};
use satrender::scene::Scene;
use satrender::texture::FilterKind;

const ORDERS: [RayOrder; 3] =
    [RayOrder::Bundles, RayOrder::CornersThenCentres, RayOrder::SharedGrid];

fn config(width: u32, height: u32) -> BenchConfig {
    BenchConfig {
        width,
        height,
        runs: 2,
        threads: vec![1, 2],
        tile: 8,
        backends: vec![Backend::Brute],
        min_run_seconds: 0.0,
        render_filters: Vec::new(),
        render_integrators: vec![IntegratorKind::Direct],
    }
}

fn brute(scene: &Scene, name: &'static str, strategies: &'static [Strategy]) -> BuiltAccel {
    let accel = BruteForce::build(&scene.triangle_meshes()).unwrap();
    let stats = accel.stats();
    BuiltAccel {
        name,
        strategies,
        accel: Box::new(accel),
        build_seconds: 0.0,
        stats,
        strategy_ties: 0.0,
    }
}

#[test]
fn every_order_holds_exactly_each_pixels_bundle() {
    let scene = terrain_scene(6);
    let (w, h) = (21, 13); // tiles of 8: partial tiles on both edges
    let camera = scene_camera(&scene, w, h);
    for order in ORDERS {
        let frame = FrameRays::new(&camera, w, h, 8, order);
        assert_eq!(frame.bundles(), (w * h) as usize);
        let mut seen = vec![0u32; (w * h) as usize];
        for tile in &frame.tiles {
            let end = tile.segments.last().unwrap().range.end;
            assert_eq!(end, tile.rays.len(), "{order:?}: segments cover the tile");
            for (p, slots) in tile.slots.iter().enumerate() {
                let x = tile.origin.0 + p as u32 % tile.size.0;
                let y = tile.origin.1 + p as u32 / tile.size.0;
                seen[(y * w + x) as usize] += 1;
                let rays: Vec<Ray> = slots.iter().map(|&s| tile.rays[s as usize]).collect();
                assert_eq!(rays, camera.bundle(x, y).to_vec(), "{order:?} pixel ({x}, {y})");
            }
        }
        assert!(seen.iter().all(|&n| n == 1), "{order:?}: every pixel exactly once");
        let expected_rays: usize = frame
            .tiles
            .iter()
            .map(|t| {
                let (tw, th) = (t.size.0 as usize, t.size.1 as usize);
                match order {
                    RayOrder::SharedGrid => (tw + 1) * (th + 1) + tw * th,
                    _ => 5 * tw * th,
                }
            })
            .sum();
        assert_eq!(frame.rays(), expected_rays, "{order:?}");
    }
}

#[test]
fn shared_grid_traces_each_corner_once_per_tile() {
    let scene = terrain_scene(6);
    let camera = scene_camera(&scene, 16, 16);
    let frame = FrameRays::new(&camera, 16, 16, 16, RayOrder::SharedGrid);
    assert_eq!(frame.tiles.len(), 1);
    // 17 x 17 corners + 16 x 16 centres instead of 5 x 256 rays.
    assert_eq!(frame.rays(), 17 * 17 + 256);
    let tile = &frame.tiles[0];
    let mut distinct: Vec<u32> = tile.slots.iter().flat_map(|s| s[1..].to_vec()).collect();
    distinct.sort_unstable();
    distinct.dedup();
    assert_eq!(distinct.len(), 17 * 17);
}

#[test]
fn shared_grid_uses_the_renderers_padded_4x4_block_layout() {
    let scene = terrain_scene(6);
    let camera = scene_camera(&scene, 6, 3);
    let frame = FrameRays::new(&camera, 6, 3, 16, RayOrder::SharedGrid);
    let tile = &frame.tiles[0];
    // Corners 7 x 4 -> 2 x 1 blocks; centres 6 x 3 -> 2 x 1 blocks; 16 slots per block.
    assert_eq!(tile.rays.len(), 2 * 16 + 2 * 16);
    assert_eq!(tile.active, 7 * 4 + 6 * 3);
    let padding = tile.rays.iter().filter(|r| **r == Ray::INACTIVE).count();
    assert_eq!(padding, tile.rays.len() - tile.active);
    // The first block holds corners (0..4, 0..4) row by row.
    assert_eq!(tile.rays[5], camera.ray(glam::Vec2::new(1.0, 1.0)));
    assert_eq!(tile.rays[16], camera.ray(glam::Vec2::new(4.0, 0.0)));
    assert_eq!(tile.rays[16 + 3], Ray::INACTIVE, "corner column 7 does not exist");
    assert_eq!(tile.rays[32], camera.ray(glam::Vec2::new(0.5, 0.5)));
}

#[test]
fn all_strategies_agree_and_hit_fraction_matches_direct_tracing() {
    let scene = terrain_scene(6);
    let (w, h) = (24, 20);
    let report = bench_scene("tiny", &scene, &config(w, h), &mut |_| {}).unwrap();
    let rows = &report.rows;
    assert_eq!(rows.len(), strategies(Backend::Brute).len() * 2);
    assert!(rows.iter().all(|r| r.checksum == rows[0].checksum), "{rows:#?}");

    // The hit fraction equals tracing every bundle ray one by one.
    let accel = BruteForce::build(&scene.triangle_meshes()).unwrap();
    let camera = scene_camera(&scene, w, h);
    let mut hits = 0;
    for y in 0..h {
        for x in 0..w {
            hits += camera.bundle(x, y).iter().filter(|r| accel.intersect(r).is_some()).count();
        }
    }
    let expected = hits as f64 / (5 * w * h) as f64;
    assert!(expected > 0.2 && expected < 1.0, "the scene has hits and misses: {expected}");
    for r in rows {
        assert_eq!(r.hit_fraction, expected, "{r:?}");
        assert_eq!((r.runs, r.frames_per_run), (2, 1));
        assert!(r.median_s > 0.0 && r.min_s <= r.median_s && r.median_s <= r.max_s);
        assert!((r.mrays_per_s / r.mbundles_per_s - r.rays_per_bundle).abs() < 1e-9);
        assert_eq!(r.ratio_to_best_embree, None, "no Embree in this run");
    }
    let shared = rows.iter().find(|r| r.strategy == "shared-corners").unwrap();
    assert!(shared.rays_per_bundle < 2.5, "{}", shared.rays_per_bundle);
}

#[test]
fn checksum_is_over_pixel_order_not_trace_order() {
    let scene = terrain_scene(6);
    let camera = scene_camera(&scene, 12, 10);
    let accel = BruteForce::build(&scene.triangle_meshes()).unwrap();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let mut results = Vec::new();
    for order in ORDERS {
        let frame = FrameRays::new(&camera, 12, 10, 4, order);
        let mut hits = hit_buffers(&frame);
        trace_frame(&accel, &frame, &mut hits, Strategy::Single, &pool);
        results.push(BundleResults::gather(&frame, &hits));
    }
    assert_eq!(results[0], results[1]);
    assert_eq!(results[0], results[2]);
    // Pixel (3, 2)'s centre ray result sits at 5 * (2 * 12 + 3).
    let direct = ray_key(&accel.intersect(&camera.bundle(3, 2)[0]));
    assert_eq!(results[0].keys[5 * 27], direct);
    let mut changed = results[0].clone();
    changed.keys[5 * 27 + 2] = if changed.keys[5 * 27 + 2] == MISS { 7 } else { MISS };
    assert_ne!(changed.checksum(), results[0].checksum());
    let d = results[0].disagreement(&changed);
    assert_eq!((d.rays, d.first_pixel), (1, Some((3, 2))));
}

/// A backend that loses the last ray of every group wider than one.
struct DropsLastLane(BruteForce);

impl Accel for DropsLastLane {
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.0.intersect(ray)
    }
    fn occluded(&self, ray: &Ray) -> bool {
        self.0.occluded(ray)
    }
    fn intersect_packets(&self, rays: &[Ray], hits: &mut [Option<Hit>], width: usize) {
        for (r, h) in rays.chunks(width).zip(hits.chunks_mut(width)) {
            for (ray, hit) in r.iter().zip(h.iter_mut()) {
                *hit = self.0.intersect(ray);
            }
            if width > 1 {
                if let Some(last) = h.last_mut() {
                    *last = None;
                }
            }
        }
    }
    fn stats(&self) -> AccelStats {
        self.0.stats()
    }
}

#[test]
fn strategies_that_disagree_are_an_error_not_a_row() {
    let scene = terrain_scene(6);
    let accel = DropsLastLane(BruteForce::build(&scene.triangle_meshes()).unwrap());
    let built = vec![BuiltAccel {
        name: "faulty",
        strategies: &[Strategy::Single, Strategy::Bundle],
        accel: Box::new(accel),
        build_seconds: 0.0,
        stats: AccelStats::default(),
        // The edge-tie allowance Embree's strategies get does not hide a real fault.
        strategy_ties: satrender::bench::checksum::EDGE_TIE_TOLERANCE,
    }];
    let err = bench_built("tiny", &scene, &built, &config(16, 16), &mut |_| {}).unwrap_err();
    assert!(matches!(err, BenchError::ChecksumMismatch { strategy: "bundle", .. }), "{err}");
    assert!(err.to_string().contains("faulty bundle"), "{err}");
}

/// A backend that misses every ray whose direction has an odd lowest mantissa bit.
struct MissesHalf(BruteForce);

impl Accel for MissesHalf {
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        if ray.dir.x.to_bits() & 1 == 1 {
            None
        } else {
            self.0.intersect(ray)
        }
    }
    fn occluded(&self, ray: &Ray) -> bool {
        self.0.occluded(ray)
    }
    fn stats(&self) -> AccelStats {
        self.0.stats()
    }
}

#[test]
fn backends_are_cross_checked_against_the_first() {
    let scene = terrain_scene(6);
    let strategies: &'static [Strategy] = &[Strategy::Single, Strategy::SharedCorners];
    let same = vec![brute(&scene, "brute", strategies), brute(&scene, "brute2", strategies)];
    let report = bench_built("tiny", &scene, &same, &config(16, 12), &mut |_| {}).unwrap();
    assert_eq!(report.cross_checks.len(), 1);
    assert_eq!(report.cross_checks[0].differing_rays, 0);
    assert_eq!(report.cross_checks[0].total_rays, 5 * 16 * 12);

    let bad = vec![
        brute(&scene, "brute", strategies),
        BuiltAccel {
            name: "halfblind",
            strategies,
            accel: Box::new(MissesHalf(BruteForce::build(&scene.triangle_meshes()).unwrap())),
            build_seconds: 0.0,
            stats: AccelStats::default(),
            strategy_ties: 0.0,
        },
    ];
    let err = bench_built("tiny", &scene, &bad, &config(16, 12), &mut |_| {}).unwrap_err();
    assert!(matches!(err, BenchError::BackendDisagreement { backend: "halfblind", .. }), "{err}");
}

#[test]
fn json_report_has_the_documented_row_fields() {
    let scene = terrain_scene(6);
    let report = bench_scene("tiny", &scene, &config(8, 8), &mut |_| {}).unwrap();
    let report = Report::new("test machine".into(), "satrender bench".into(), vec![report]);
    let json = serde_json::to_value(&report).unwrap();
    let row = &json["rows"][0];
    for field in [
        "backend",
        "strategy",
        "threads",
        "scene",
        "triangles",
        "mbundles_per_s",
        "mrays_per_s",
        "hit_fraction",
        "checksum",
        "runs",
        "median_s",
    ] {
        assert!(!row[field].is_null(), "missing {field}: {row}");
    }
    assert_eq!(row["triangles"], 72);
    let table = report.table();
    assert!(table.contains("shared-corners") && table.contains("72 triangles"), "{table}");
}

#[test]
fn bad_settings_are_errors() {
    let scene = terrain_scene(6);
    for c in [
        BenchConfig { width: 0, ..config(8, 8) },
        BenchConfig { runs: 0, ..config(8, 8) },
        BenchConfig { threads: vec![0], ..config(8, 8) },
        BenchConfig { backends: vec![], ..config(8, 8) },
        BenchConfig { min_run_seconds: f64::NAN, ..config(8, 8) },
    ] {
        let err = bench_scene("tiny", &scene, &c, &mut |_| {}).unwrap_err();
        assert!(matches!(err, BenchError::Config(_)), "{err}");
    }
}

#[test]
fn timing_median_and_spread() {
    let t = Timing::from_runs(&[3.0, 1.0, 2.0]).unwrap();
    assert_eq!((t.median, t.min, t.max, t.runs), (2.0, 1.0, 3.0, 3));
    assert_eq!(t.spread(), 1.0);
    assert_eq!(Timing::from_runs(&[4.0, 1.0, 2.0, 3.0]).unwrap().median, 2.5);
    assert!(Timing::from_runs(&[]).is_none());
    assert!(Timing::from_runs(&[1.0, f64::NAN]).is_none());
}

#[test]
fn real_backends_agree_with_brute_force_and_across_their_strategies() {
    // 21 quads per side: no grid line through the camera's central plane x = 0.
    let scene = terrain_scene(21);
    let mut backends = vec![Backend::Brute];
    backends.extend(defaults());
    assert!(backends.contains(&Backend::Bvh));
    let c = BenchConfig { backends, ..config(64, 36) };
    let report = bench_scene("small", &scene, &c, &mut |_| {}).unwrap();
    // Embree brings its raw-C baseline along (one more cross-checked row set).
    let c_rows = usize::from(cfg!(feature = "embree"));
    assert_eq!(report.cross_checks.len(), c.backends.len() - 1 + c_rows);
    for check in &report.cross_checks {
        assert_eq!(check.reference, "brute");
        assert!(check.differing_rays <= check.allowed_rays, "{check:?}");
    }
    for b in &c.backends {
        let rows: Vec<_> = report.rows.iter().filter(|r| r.backend == b.name()).collect();
        assert_eq!(rows.len(), strategies(*b).len() * 2);
        assert!(rows.iter().all(|r| r.checksum == rows[0].checksum), "{rows:#?}");
    }
    #[cfg(feature = "embree")]
    {
        let best = report
            .rows
            .iter()
            .filter(|r| r.backend == "embree" && r.threads == 1)
            .map(|r| r.ratio_to_best_embree.unwrap())
            .fold(0.0f64, f64::max);
        assert_eq!(best, 1.0, "the best Embree row is the ratio's reference");
        // The raw-C baseline traces the same blocks: same hits on this tie-free scene.
        let embree = report.rows.iter().find(|r| r.backend == "embree").unwrap();
        let c_rows: Vec<_> = report.rows.iter().filter(|r| r.backend == "embree-c").collect();
        assert_eq!(c_rows.len(), 2);
        assert!(c_rows.iter().all(|r| r.strategy == "shared-corners"));
        assert!(c_rows.iter().all(|r| r.checksum == embree.checksum), "{c_rows:#?}");
        assert_eq!(report.shared_corner_ratios().len(), 4, "{:?}", report.shared_corner_ratios());
    }
}

#[test]
fn bench_quick_command_prints_a_table_and_writes_json() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("bench.json");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_satrender"))
        .args(["bench", "--quick", "--json"])
        .arg(&json)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(table.contains("scene default") && table.contains("shared-corners"), "{table}");
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let rows = report["rows"].as_array().unwrap();
    let per_scene: usize = defaults().iter().map(|&b| strategies(b).len() * 2).sum::<usize>()
        + 2 * usize::from(cfg!(feature = "embree"));
    // default, terrain, and the instanced field (traced two-level: no raw-C rows).
    let embree_c = 2 * usize::from(cfg!(feature = "embree"));
    assert_eq!(rows.len(), 3 * per_scene - embree_c);
    assert!(rows.iter().any(|r| r["triangles"].as_u64().unwrap() > 150_000));
    let instanced: Vec<_> =
        rows.iter().filter(|r| r["scene"].as_str().unwrap().starts_with("instanced-")).collect();
    for b in defaults() {
        assert!(instanced.iter().any(|r| r["backend"] == b.name()), "{b:?}: no instancing row");
    }
}

#[test]
fn render_rows_measure_each_filter_with_a_stage_breakdown() {
    let scene = terrain_scene(6);
    let filters =
        vec![satrender::texture::FilterKind::Nearest, satrender::texture::FilterKind::Sat];
    let c = BenchConfig {
        backends: vec![Backend::Bvh],
        threads: vec![1],
        render_filters: filters,
        ..config(24, 16)
    };
    let report = bench_scene("small", &scene, &c, &mut |_| {}).unwrap();
    let rows = &report.render_rows;
    assert_eq!(rows.len(), 2, "{rows:#?}");
    assert_eq!((rows[0].filter, rows[1].filter), ("nearest", "sat"));
    assert!(rows.iter().all(|r| r.integrator == "direct"), "{rows:#?}");
    for r in rows {
        assert_eq!((r.backend, r.strategy, r.threads), ("bvh", "render", 1));
        assert!(r.mbundles_per_s > 0.0 && r.profiled_mbundles_per_s > 0.0, "{r:?}");
        // One camera ray per shared-corner slot is at least (w+1)(h+1)+wh over wh.
        assert!(r.rays_per_bundle >= 2.0, "{r:?}");
        assert!(r.ratio_to_tracing.is_some_and(|v| v > 0.0), "{r:?}");
        let b = r.breakdown;
        let parts = [b.trace, b.footprint, b.filter, b.shade, b.film, b.detect, b.other];
        assert!(parts.iter().all(|p| (0.0..=1.0).contains(p)), "{b:?}");
        // The default render refines edges: their tests are timed too.
        assert!(b.trace > 0.0 && b.shade > 0.0 && b.detect > 0.0, "{b:?}");
        assert!(parts.iter().sum::<f64>() >= 0.999, "{b:?}");
    }
    let table = Report::new("m".into(), "c".into(), vec![report]).table();
    assert!(table.contains("render (default settings"), "{table}");
}

#[test]
fn path_render_rows_measure_paths_with_their_bounces() {
    // The terrain has no lights: the default rig's sky lights it, which the path
    // integrator samples as an environment (shadow rays) and bounces through.
    let scene = terrain_scene(6);
    let c = BenchConfig {
        backends: vec![Backend::Bvh],
        threads: vec![1],
        render_filters: vec![FilterKind::Nearest, FilterKind::Sat],
        render_integrators: vec![IntegratorKind::Direct, IntegratorKind::Path],
        ..config(24, 16)
    };
    let report = bench_scene("small", &scene, &c, &mut |_| {}).unwrap();
    let rows = &report.render_rows;
    let names: Vec<_> = rows.iter().map(|r| (r.filter, r.integrator)).collect();
    // Path rows only for the default filter, after its direct row.
    assert_eq!(names, [("nearest", "direct"), ("sat", "direct"), ("sat", "path")], "{rows:#?}");
    let (direct, path) = (&rows[1], &rows[2]);
    assert!(path.mbundles_per_s > 0.0 && path.mrays_per_s > 0.0, "{path:?}");
    // Paths: none under the direct shader of the default rig (no sampled light); under
    // `path` at least one bounce ray each, and fewer paths than rays.
    assert_eq!(direct.mpaths_per_s, 0.0, "{direct:?}");
    assert!(path.mpaths_per_s > 0.0 && path.mpaths_per_s < path.mrays_per_s, "{path:?}");
    // Sky samples and bounces: more rays per pixel than the direct shader's.
    assert!(path.rays_per_bundle > direct.rays_per_bundle + 0.5, "{direct:?} {path:?}");
    let table = Report::new("m".into(), "c".into(), vec![report]).table();
    assert!(table.contains(" path "), "{table}");
}
