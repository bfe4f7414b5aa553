//! Adaptive antialiasing (`render::refine`) on analytic scenes: coverage of a
//! half-plane edge against the exact area, thin objects (found, and the documented
//! limitation), a crease's coverage with its interior resolved against the pixel's
//! triangles, crops across tile boundaries, `--aa off`, and that no camera ray is
//! traced twice.

use glam::{Mat4, Vec2, Vec3};
use satrender::accel::brute::BruteForce;
use satrender::accel::{Accel, AccelStats};
use satrender::camera::{Camera, CameraModel};
use satrender::film::Film;
use satrender::raster::PixelRect;
use satrender::ray::{Hit, Ray};
use satrender::render::refine::EdgeReason;
use satrender::render::{AaMode, Background, RenderSettings, RenderStats, Renderer, TraceMode};
use satrender::scene::{Light, LightKind, Material, Mesh, Scene};
use satrender::texture::FilterKind;
use std::collections::HashSet;
use std::sync::Mutex;

const W: u32 = 12;
const H: u32 = 10;

/// Orthographic camera looking down -Z whose raster point `(px, py)` is world
/// `(px - W/2, H/2 - py)`: a world polygon's pixel coverage is its raster area.
fn camera() -> Camera {
    camera_at(5.0)
}

/// [`camera`] from height `z` (depth jumps are relative to the distance).
fn camera_at(z: f32) -> Camera {
    Camera::new(
        CameraModel::Orthographic { ymag: H as f32 / 2.0 },
        Mat4::from_translation(Vec3::new(0.0, 0.0, z)),
        W,
        H,
        0.0,
        10.0 * z + 100.0,
    )
}

fn world(p: Vec2) -> Vec3 {
    Vec3::new(p.x - W as f32 / 2.0, H as f32 / 2.0 - p.y, 0.0)
}

/// A double-sided quad from raster-space corners.
fn quad(corners: [Vec2; 4]) -> Mesh {
    Mesh {
        name: "quad".into(),
        positions: corners.map(world).to_vec(),
        normals: vec![Vec3::Z; 4],
        indices: vec![[0, 1, 2], [0, 2, 3]],
        ..Mesh::default()
    }
}

fn scene(meshes: Vec<Mesh>) -> Scene {
    let white = Material { roughness_factor: 1.0, double_sided: true, ..Material::default() };
    let sun = Light {
        name: "sun".into(),
        kind: LightKind::Directional,
        color: Vec3::ONE,
        intensity: 1.0,
        range: None,
        position: Vec3::ZERO,
        direction: -Vec3::Z,
    };
    let mut s = Scene {
        meshes,
        materials: vec![white],
        lights: vec![sun],
        source: "test".into(),
        ..Scene::default()
    };
    for m in &s.meshes {
        for p in &m.positions {
            s.bounds.grow(*p);
        }
    }
    s
}

fn settings(aa: AaMode) -> RenderSettings {
    RenderSettings { aa, background: Background::Transparent, ..RenderSettings::default() }
}

fn render_with(s: &Scene, acc: &dyn Accel, settings: &RenderSettings) -> (Film, RenderStats) {
    let r = Renderer::new(s, acc, FilterKind::Sat);
    r.render(&camera(), settings, &|_| {}).unwrap()
}

fn render_from(s: &Scene, camera: &Camera, settings: &RenderSettings) -> (Film, RenderStats) {
    let acc = BruteForce::build(&s.triangle_meshes()).unwrap();
    Renderer::new(s, &acc, FilterKind::Sat).render(camera, settings, &|_| {}).unwrap()
}

fn render(s: &Scene, settings: &RenderSettings) -> (Film, RenderStats) {
    let acc = BruteForce::build(&s.triangle_meshes()).unwrap();
    render_with(s, &acc, settings)
}

/// Area of the unit pixel `(x, y)` on the side `n . p >= d` (Sutherland-Hodgman clip of
/// the square, then the shoelace formula).
fn exact_coverage(x: u32, y: u32, n: Vec2, d: f32) -> f32 {
    let o = Vec2::new(x as f32, y as f32);
    let sq = [o, o + Vec2::X, o + Vec2::ONE, o + Vec2::Y];
    let mut poly = Vec::new();
    for i in 0..4 {
        let (a, b) = (sq[i], sq[(i + 1) % 4]);
        let (fa, fb) = (n.dot(a) - d, n.dot(b) - d);
        if fa >= 0.0 {
            poly.push(a);
        }
        if (fa >= 0.0) != (fb >= 0.0) {
            poly.push(a + (b - a) * (fa / (fa - fb)));
        }
    }
    let mut area = 0.0;
    for i in 0..poly.len() {
        let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
        area += p.x * q.y - q.x * p.y;
    }
    0.5 * area.abs()
}

/// The half-plane `n . p >= d` (raster space) as a quad far larger than the image.
fn half_plane(n: Vec2, d: f32) -> Mesh {
    let n = n.normalize();
    let t = Vec2::new(-n.y, n.x);
    let p0 = n * d;
    let l = 100.0;
    quad([p0 - t * l, p0 + t * l, p0 + t * l + n * l, p0 - t * l + n * l])
}

#[test]
fn half_plane_edges_get_their_exact_coverage_within_a_sixteenth() {
    let mut worst = 0.0f32;
    // Vertical, horizontal, diagonal and shallow edges at offsets that do not line up
    // with the sub-pixel lattice.
    for (angle, d) in [(0.0f32, 5.37), (90.0, 4.61), (30.0, 6.2), (45.0, 5.9), (63.0, 4.13)] {
        let n = Vec2::new(angle.to_radians().cos(), angle.to_radians().sin());
        let s = scene(vec![half_plane(n, d)]);
        let (film, stats) = render(&s, &settings(AaMode::Adaptive { depth: 2 }));
        // Sub-cells wholly on one triangle of the quad resolve their new points against it.
        assert!(stats.refine_resolved > 0, "{stats:?}");
        let (one, _) = render(&s, &settings(AaMode::Off));
        let mut edge_pixels = 0;
        for y in 0..H {
            for x in 0..W {
                let exact = exact_coverage(x, y, n, d);
                let a = film.get(x, y).unwrap().rgba.w;
                worst = worst.max((a - exact).abs());
                assert!(
                    (a - exact).abs() <= 1.0 / 16.0 + 1e-4,
                    "angle {angle} pixel {x},{y}: alpha {a} vs exact {exact}"
                );
                if exact > 0.0 && exact < 1.0 {
                    edge_pixels += 1;
                    // Without refinement a pixel is all or nothing.
                    let a1 = one.get(x, y).unwrap().rgba.w;
                    assert!(a1 == 0.0 || a1 == 1.0);
                }
            }
        }
        assert!(edge_pixels >= 8, "{edge_pixels}");
    }
    eprintln!("largest coverage error at depth 2: {worst}");
}

/// A fold along the raster line `n . p = d`: one mesh of two quads that meet there
/// with split vertices (a modelled hard edge), flat (normal +Z) on the side `n . p >= d`
/// and falling away from the camera at `slope` on the other, which the orthographic
/// camera sees undistorted.
fn fold(n: Vec2, d: f32, slope: f32) -> Mesh {
    let n = n.normalize();
    let t = Vec2::new(-n.y, n.x);
    let (p0, l) = (n * d, 100.0);
    let flat = [p0 - t * l, p0 + t * l, p0 + t * l + n * l, p0 - t * l + n * l];
    let raised = [p0 + t * l, p0 - t * l, p0 - t * l - n * l, p0 + t * l - n * l];
    let height = |p: Vec2| -slope * (d - n.dot(p)).max(0.0);
    let mut positions: Vec<Vec3> = flat.iter().map(|&p| world(p)).collect();
    positions.extend(raised.iter().map(|&p| world(p) + Vec3::Z * height(p)));
    // The falling side's normal: its height falls at `slope` along -n in raster space,
    // i.e. along (-n.x, n.y) in world space (raster y runs down, world y up).
    let away = Vec3::new(-n.x, n.y, 0.0);
    let raised_n = (Vec3::Z + slope * away).normalize();
    let mut normals = vec![Vec3::Z; 4];
    normals.extend([raised_n; 4]);
    Mesh {
        name: "fold".into(),
        positions,
        normals,
        indices: vec![[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]],
        ..Mesh::default()
    }
}

#[test]
fn crease_pixels_get_their_exact_coverage_without_tracing_their_interior() {
    let mut worst = 0.0f32;
    for (angle, d) in [(0.0f32, 5.37), (90.0, 4.61), (30.0, 6.2), (63.0, 4.13)] {
        let n = Vec2::new(angle.to_radians().cos(), angle.to_radians().sin());
        // The sides' normals differ by 68 degrees (slope 2.5), a crease; from 200 units
        // a pixel's depth change across it is far below `DEPTH_JUMP`, as in real scenes.
        let s = scene(vec![fold(n, d, 2.5)]);
        let cam = camera_at(200.0);
        let (film, stats) = render_from(&s, &cam, &settings(AaMode::Adaptive { depth: 2 }));
        assert!(stats.edge_reasons[EdgeReason::Crease as usize] >= 8, "{:?}", stats.edge_reasons);
        assert!(stats.refine_resolved > 0, "{stats:?}");
        // Each side's colour is constant: read it from pixels away from the crease.
        let side = |flat: bool| {
            let p = (0..H)
                .flat_map(|y| (0..W).map(move |x| (x, y)))
                .find(|&(x, y)| exact_coverage(x, y, n, d) == if flat { 1.0 } else { 0.0 })
                .unwrap();
            film.get(p.0, p.1).unwrap().rgba.x
        };
        let (lit, dim) = (side(true), side(false));
        assert!(lit > 1.1 * dim, "sides {lit} and {dim} must differ");
        for y in 0..H {
            for x in 0..W {
                let px = film.get(x, y).unwrap();
                assert_eq!(px.rgba.w, 1.0, "the fold covers pixel {x},{y}");
                let exact = exact_coverage(x, y, n, d);
                let a = (px.rgba.x - dim) / (lit - dim);
                worst = worst.max((a - exact).abs());
                assert!(
                    (a - exact).abs() <= 1.0 / 16.0 + 1e-3,
                    "angle {angle} pixel {x},{y}: flat share {a} vs exact {exact}"
                );
            }
        }
    }
    eprintln!("largest crease coverage error at depth 2: {worst}");
}

#[test]
fn shadow_edges_are_resolved_to_quarter_pixels() {
    let mut worst = (0.0f32, 0.0f32);
    for (angle, d) in [(0.0f32, 5.37), (90.0, 4.61), (30.0, 6.2), (63.0, 4.13)] {
        let n = Vec2::new(angle.to_radians().cos(), angle.to_radians().sin());
        // A floor under the sun, shaded where `n . p < d` by a plane above the camera
        // (z = 6; the camera looks down from z = 5, so it sees only the floor).
        let floor = quad([
            Vec2::new(-50.0, -50.0),
            Vec2::new(60.0, -50.0),
            Vec2::new(60.0, 60.0),
            Vec2::new(-50.0, 60.0),
        ]);
        let mut blocker = half_plane(-n, -d);
        blocker.positions.iter_mut().for_each(|p| p.z = 6.0);
        let s = scene(vec![floor, blocker]);
        let (film, stats) = render(&s, &settings(AaMode::Adaptive { depth: 2 }));
        let (one, _) = render(&s, &settings(AaMode::Off));
        assert!(stats.edge_reasons[EdgeReason::Shadow as usize] >= 8, "{:?}", stats.edge_reasons);
        let value = |f: &Film, p: (u32, u32)| f.get(p.0, p.1).unwrap().rgba.x;
        let pixel_where = |lit: f32| {
            (0..H)
                .flat_map(|y| (0..W).map(move |x| (x, y)))
                .find(|&(x, y)| exact_coverage(x, y, n, d) == lit)
                .unwrap()
        };
        let (lit, dark) = (value(&film, pixel_where(1.0)), value(&film, pixel_where(0.0)));
        assert!(lit > 2.0 * dark, "lit {lit}, shadowed {dark}");
        for y in 0..H {
            for x in 0..W {
                let exact = exact_coverage(x, y, n, d);
                let share = |f: &Film| (value(f, (x, y)) - dark) / (lit - dark);
                let (a, a1) = (share(&film), share(&one));
                worst = (worst.0.max((a - exact).abs()), worst.1.max((a1 - exact).abs()));
                assert!(
                    (a - exact).abs() <= 0.25,
                    "angle {angle} pixel {x},{y}: lit share {a} vs exact {exact}"
                );
            }
        }
    }
    // One bundle decides a whole pixel: about half a pixel off somewhere.
    assert!(worst.1 > 0.4, "{worst:?}");
    eprintln!("largest lit-share error: refined {}, one bundle {}", worst.0, worst.1);
}

#[test]
fn thin_objects_hit_by_a_bundle_ray_are_found_and_others_are_a_documented_limitation() {
    // A bar 0.1 px wide through the pixel centres of column 4: the centre rays hit it,
    // the corners do not, so the column is refined and gets about its true coverage.
    let bar = |x: f32, w: f32| {
        quad([
            Vec2::new(x - w / 2.0, -1.0),
            Vec2::new(x + w / 2.0, -1.0),
            Vec2::new(x + w / 2.0, H as f32 + 1.0),
            Vec2::new(x - w / 2.0, H as f32 + 1.0),
        ])
    };
    let s = scene(vec![bar(4.5, 0.1)]);
    let (film, _) = render(&s, &settings(AaMode::default()));
    for y in 0..H {
        let p = film.get(4, y).unwrap();
        assert!((p.rgba.w - 0.1).abs() <= 1.0 / 16.0, "row {y}: {}", p.rgba.w);
        assert!(p.samples > 1.0);
    }
    // Limitation (refine.rs module doc): a bar between the centre and the corners,
    // at x = 4.25, is hit by none of the pixel's five rays, so nothing disagrees and
    // the bar is not seen at all (image-space detection; Genetti et al. 1998 would
    // need a beam query).
    let s = scene(vec![bar(4.25, 0.1)]);
    let (film, stats) = render(&s, &settings(AaMode::default()));
    assert!(film.pixels().all(|p| p.rgba.w == 0.0));
    assert_eq!(stats.refined_pixels, 0);
}

/// A scene with silhouettes, overlaps and a shadow: a tilted quad over a floor.
fn busy() -> Scene {
    let floor = quad([
        Vec2::new(-1.0, 6.3),
        Vec2::new(13.0, 5.7),
        Vec2::new(13.0, 11.0),
        Vec2::new(-1.0, 11.0),
    ]);
    let mut card =
        quad([Vec2::new(2.3, 1.2), Vec2::new(9.6, 2.7), Vec2::new(8.1, 8.4), Vec2::new(3.2, 7.7)]);
    for p in &mut card.positions {
        p.z = 1.0 + 0.1 * p.x;
    }
    let mut s = scene(vec![floor, card]);
    s.lights[0].direction = Vec3::new(0.4, -0.3, -1.0).normalize();
    s
}

#[test]
fn crops_of_refined_renders_equal_the_full_frame_across_tiles() {
    let s = busy();
    let full_settings = RenderSettings { tile_size: 4, ..settings(AaMode::default()) };
    let (full, stats) = render(&s, &full_settings);
    assert!(stats.refined_pixels > 10, "{}", stats.refined_pixels);
    // Shadow-edge pixels on the floor resolve their interior against its triangles.
    assert!(stats.refine_resolved > 0, "{stats:?}");
    // Another tile size and a crop whose edges cut tiles and refined pixels.
    let crop = PixelRect { x0: 3, y0: 2, x1: 10, y1: 9 };
    let part_settings = RenderSettings { tile_size: 3, crop: Some(crop), ..full_settings };
    let (part, _) = render(&s, &part_settings);
    let mut refined = 0;
    for y in crop.y0..crop.y1 {
        for x in crop.x0..crop.x1 {
            assert_eq!(part.get(x, y), full.get(x, y), "pixel {x},{y}");
            refined += (full.get(x, y).unwrap().samples > 1.0) as u32;
        }
    }
    assert!(refined > 5, "{refined}");
}

#[test]
fn aa_off_is_the_unrefined_renderer_bit_for_bit() {
    let s = busy();
    let (off, so) = render(&s, &settings(AaMode::Off));
    // The five-rays-per-pixel path does not know refinement at all.
    let per_pixel = RenderSettings { trace: TraceMode::PerPixel, ..settings(AaMode::Off) };
    let (five, _) = render(&s, &per_pixel);
    assert_eq!(off, five);
    assert_eq!((so.refine_rays, so.refined_pixels), (0, 0));
    // With refinement, every pixel it leaves alone is the unrefined pixel exactly.
    let (aa, sa) = render(&s, &settings(AaMode::default()));
    assert!(sa.refined_pixels > 0);
    let mut kept = 0;
    for (a, o) in aa.pixels().zip(off.pixels()) {
        if a.samples == 1.0 {
            assert_eq!(a, o);
            kept += 1;
        }
    }
    assert_eq!(kept as u64, (W * H) as u64 - sa.refined_pixels);
}

/// A backend that records every camera ray it traces.
struct Counting {
    inner: BruteForce,
    rays: Mutex<Vec<[u32; 8]>>,
}

impl Counting {
    fn record(&self, r: &Ray) {
        if r.tnear <= r.tfar {
            let k = [r.org.x, r.org.y, r.org.z, r.dir.x, r.dir.y, r.dir.z, r.tnear, r.tfar];
            self.rays.lock().unwrap().push(k.map(f32::to_bits));
        }
    }
}

impl Accel for Counting {
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.record(ray);
        self.inner.intersect(ray)
    }
    fn occluded(&self, ray: &Ray) -> bool {
        self.inner.occluded(ray)
    }
    fn intersect_packets(&self, rays: &[Ray], hits: &mut [Option<Hit>], width: usize) {
        rays.iter().for_each(|r| self.record(r));
        self.inner.intersect_packets(rays, hits, width);
    }
    fn stats(&self) -> AccelStats {
        self.inner.stats()
    }
}

#[test]
fn no_camera_ray_is_traced_twice() {
    let s = busy();
    let acc = Counting {
        inner: BruteForce::build(&s.triangle_meshes()).unwrap(),
        rays: Mutex::new(Vec::new()),
    };
    // One tile: every shared corner and sub-pixel edge is inside it.
    let one_tile = RenderSettings { tile_size: 64, ..settings(AaMode::Adaptive { depth: 3 }) };
    let (_, stats) = render_with(&s, &acc, &one_tile);
    let rays = acc.rays.into_inner().unwrap();
    let distinct: HashSet<_> = rays.iter().collect();
    assert!(stats.refine_rays > 100, "{}", stats.refine_rays);
    assert_eq!(distinct.len(), rays.len(), "rays traced more than once");
    assert_eq!(rays.len() as u64, stats.camera_rays);
    // Base grid: (W+1)(H+1) corners and W H centres.
    assert_eq!(stats.camera_rays, ((W + 1) * (H + 1) + W * H) as u64 + stats.refine_rays);
}

#[test]
fn refined_pixels_of_sampled_light_follow_the_seed() {
    // Under the path integrator every leaf draws from a sample sequence; it must come
    // from `--seed` like the unrefined pixels' (and stay a function of position only,
    // which the crop test above checks).
    // A uniform sky, sampled and shadowed: noisy wherever the card occludes it.
    let s = busy();
    let acc = BruteForce::build(&s.triangle_meshes()).unwrap();
    let path = satrender::integrator::IntegratorKind::Path;
    let mut r = Renderer::new(&s, &acc, FilterKind::Sat);
    r.set_environment(Some(satrender::environment::Environment::uniform(Vec3::ONE)), path);
    let run = |seed| {
        let settings = RenderSettings { seed, integrator: path, ..settings(AaMode::default()) };
        r.render(&camera(), &settings, &|_| {}).unwrap()
    };
    let (a, stats) = run(1);
    let (b, _) = run(2);
    let (a2, _) = run(1);
    assert!(stats.refined_pixels > 10, "{}", stats.refined_pixels);
    let refined: Vec<(u32, u32)> = (0..H)
        .flat_map(|y| (0..W).map(move |x| (x, y)))
        .filter(|&(x, y)| a.get(x, y).unwrap().samples > 1.0)
        .collect();
    let differ = refined.iter().filter(|&&(x, y)| a.get(x, y) != b.get(x, y)).count();
    assert!(differ * 2 > refined.len(), "{differ} of {} refined pixels differ", refined.len());
    assert!(refined.iter().all(|&(x, y)| a.get(x, y) == a2.get(x, y)), "not deterministic");
}
