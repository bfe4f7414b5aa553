//! Render pipeline tests on programmatically built scenes (brute-force backend):
//! shared-corner vs five-ray bundles, crops, analytic lighting, shadows, alpha.

use glam::{Mat4, Vec3, Vec4};
use satrender::accel::brute::BruteForce;
use satrender::camera::{Camera, CameraModel};
use satrender::film::{Film, BACKGROUND_DEPTH};
use satrender::raster::PixelRect;
use satrender::render::{
    AaMode, LimitError, RenderError, RenderLimits, RenderSettings, RenderStats, Renderer, TraceMode,
};
use satrender::scene::{AlphaMode, Light, LightKind, Material, Mesh, Scene};
use satrender::texture::FilterKind;

fn quad(name: &str, corners: [Vec3; 4], material: usize) -> Mesh {
    let n = (corners[1] - corners[0]).cross(corners[2] - corners[0]).normalize();
    Mesh {
        name: name.into(),
        positions: corners.to_vec(),
        normals: vec![n; 4],
        indices: vec![[0, 1, 2], [0, 2, 3]],
        material,
        ..Mesh::default()
    }
}

fn floor(y: f32, half: f32, material: usize) -> Mesh {
    quad(
        "floor",
        [
            Vec3::new(-half, y, half),
            Vec3::new(half, y, half),
            Vec3::new(half, y, -half),
            Vec3::new(-half, y, -half),
        ],
        material,
    )
}

fn white() -> Material {
    Material { metallic_factor: 0.0, roughness_factor: 1.0, ..Material::default() }
}

fn sun(dir: Vec3, lux: f32) -> Light {
    Light {
        name: "sun".into(),
        kind: LightKind::Directional,
        color: Vec3::ONE,
        intensity: lux,
        range: None,
        position: Vec3::ZERO,
        direction: dir.normalize(),
    }
}

fn scene(meshes: Vec<Mesh>, materials: Vec<Material>, lights: Vec<Light>) -> Scene {
    let mut s = Scene { meshes, materials, lights, source: "test".into(), ..Scene::default() };
    for m in &s.meshes {
        for p in &m.positions {
            s.bounds.grow(*p);
        }
    }
    s
}

/// A box on a floor, a tilted quad and a sphere-ish fan: silhouettes, shadows, misses.
fn busy_scene() -> Scene {
    let mut meshes = vec![floor(0.0, 5.0, 0)];
    let c = Vec3::new(0.3, 0.0, -0.5);
    meshes.push(quad(
        "tilted",
        [
            c + Vec3::new(-0.5, 0.2, 0.4),
            c + Vec3::new(0.6, 0.3, 0.1),
            c + Vec3::new(0.4, 1.2, -0.3),
            c + Vec3::new(-0.6, 1.0, 0.0),
        ],
        1,
    ));
    let metal = Material {
        base_color_factor: Vec4::new(0.9, 0.6, 0.3, 1.0),
        metallic_factor: 1.0,
        roughness_factor: 0.3,
        double_sided: true,
        ..Material::default()
    };
    scene(meshes, vec![white(), metal], vec![sun(Vec3::new(-0.3, -1.0, -0.4), 3.0)])
}

fn camera(w: u32, h: u32) -> Camera {
    let eye = Vec3::new(0.5, 1.6, 3.0);
    let view = glam::camera::rh::view::look_at_mat4(eye, Vec3::new(0.0, 0.4, -0.5), Vec3::Y);
    Camera::new(
        CameraModel::Perspective { tan_half_fov_y: 0.45 },
        view.inverse(),
        w,
        h,
        0.01,
        f32::INFINITY,
    )
}

fn render(scene: &Scene, cam: &Camera, settings: &RenderSettings) -> (Film, RenderStats) {
    let acc = BruteForce::build(&scene.triangle_meshes()).unwrap();
    let r = Renderer::new(scene, &acc, FilterKind::Sat);
    r.render(cam, settings, &|_| {}).unwrap()
}

#[test]
fn shared_corner_grid_equals_five_rays_per_pixel() {
    let s = busy_scene();
    let cam = camera(61, 37);
    // Unrefined, so the ray counts are those of the two trace modes alone (refinement is
    // tested in tests/antialias.rs).
    let shared = RenderSettings {
        trace: TraceMode::SharedCorners,
        tile_size: 16,
        aa: AaMode::Off,
        ..RenderSettings::default()
    };
    let per_pixel = RenderSettings {
        trace: TraceMode::PerPixel,
        tile_size: 7,
        aa: AaMode::Off,
        ..RenderSettings::default()
    };
    let (a, sa) = render(&s, &cam, &shared);
    let (b, sb) = render(&s, &cam, &per_pixel);
    assert_eq!(a, b, "images differ");
    // Shared corners trace fewer rays: 2 per pixel plus tile edges versus 5.
    assert!(sa.camera_rays < sb.camera_rays / 2, "{} vs {}", sa.camera_rays, sb.camera_rays);
    // The image is not trivial: sky, floor in light and shadow, the tilted quad.
    let covered = a.pixels().filter(|p| p.surface.depth < BACKGROUND_DEPTH).count();
    assert!(covered > 1000 && covered < 61 * 37, "{covered}");
}

#[test]
fn the_image_and_its_counts_do_not_depend_on_the_thread_count() {
    // Workers take tiles from a shared counter: each tile once, whichever thread and
    // in whatever order; small tiles so that every worker gets several.
    let s = busy_scene();
    let cam = camera(53, 31);
    let settings = RenderSettings { tile_size: 5, aovs: true, ..RenderSettings::default() };
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| render(&s, &cam, &settings))
    };
    let (one, s1) = on(1);
    for threads in [2, 3, 8] {
        let (film, stats) = on(threads);
        assert_eq!(film, one, "{threads} threads");
        assert_eq!(
            (stats.camera_rays, stats.shadow_rays, stats.refined_pixels, stats.refine_shades),
            (s1.camera_rays, s1.shadow_rays, s1.refined_pixels, s1.refine_shades),
            "{threads} threads"
        );
    }
    assert!(s1.refined_pixels > 0, "the scene has edges to refine");
}

#[test]
fn crop_equals_the_full_renders_region() {
    let s = busy_scene();
    let cam = camera(50, 40);
    let (full, _) = render(&s, &cam, &RenderSettings::default());
    let crop = PixelRect { x0: 13, y0: 7, x1: 41, y1: 33 };
    let (part, stats) =
        render(&s, &cam, &RenderSettings { crop: Some(crop), ..RenderSettings::default() });
    assert_eq!(part.window, crop);
    assert_eq!(stats.pixels, crop.area());
    for y in crop.y0..crop.y1 {
        for x in crop.x0..crop.x1 {
            assert_eq!(part.get(x, y), full.get(x, y), "pixel {x},{y}");
        }
    }
    // Same with jittered samples: jitter depends on the pixel, not the tile.
    let spp = RenderSettings { spp: 4, seed: 7, ..RenderSettings::default() };
    let (full4, _) = render(&s, &cam, &spp);
    let (part4, _) = render(&s, &cam, &RenderSettings { crop: Some(crop), ..spp.clone() });
    assert_eq!(part4.get(20, 20), full4.get(20, 20));
    assert_ne!(full4.get(20, 20), full.get(20, 20));
}

#[test]
fn crop_outside_the_image_is_an_error() {
    let s = busy_scene();
    let cam = camera(20, 10);
    let acc = BruteForce::build(&s.triangle_meshes()).unwrap();
    let r = Renderer::new(&s, &acc, FilterKind::Sat);
    let crop = PixelRect { x0: 0, y0: 0, x1: 21, y1: 5 };
    let err =
        r.render(&cam, &RenderSettings { crop: Some(crop), ..RenderSettings::default() }, &|_| {});
    assert!(err.is_err());
}

/// The library refuses images and efforts beyond `RenderSettings::limits` (typed error,
/// nothing allocated), not only the command line.
#[test]
fn renders_beyond_the_limits_are_refused_by_the_library() {
    let s = busy_scene();
    let acc = BruteForce::build(&s.triangle_meshes()).unwrap();
    let r = Renderer::new(&s, &acc, FilterKind::Sat);
    let refused = |cam: &Camera, settings: &RenderSettings| match r.render(cam, settings, &|_| {}) {
        Err(RenderError::Limit(e)) => e,
        Err(e) => panic!("refused for another reason: {e}"),
        Ok(_) => panic!("rendered past the limits"),
    };
    // 40000 x 40000 would be a ~96 GB film: refused before any allocation.
    let huge = camera(40000, 40000);
    assert!(matches!(
        refused(&huge, &RenderSettings::default()),
        LimitError::ImageSize { width: 40000, height: 40000, .. }
    ));
    let small = RenderLimits { max_side: 16, max_pixels: 200, max_spp: 4, max_bounces: 8 };
    let with = |s: RenderSettings| RenderSettings { limits: small, ..s };
    let cam = camera(20, 10);
    assert!(matches!(
        refused(&cam, &with(RenderSettings::default())),
        LimitError::ImageSize { width: 20, .. }
    ));
    let cam = camera(16, 13);
    assert!(matches!(
        refused(&cam, &with(RenderSettings::default())),
        LimitError::ImageSize { height: 13, max_pixels: 200, .. }
    ));
    let cam = camera(12, 12);
    assert!(r.render(&cam, &with(RenderSettings::default()), &|_| {}).is_ok());
    let spp = with(RenderSettings { spp: 5, ..RenderSettings::default() });
    assert_eq!(refused(&cam, &spp), LimitError::Samples { spp: 5, max: 4 });
    let spp0 = RenderSettings { spp: 0, ..RenderSettings::default() };
    assert_eq!(refused(&cam, &spp0), LimitError::Samples { spp: 0, max: 1 << 16 });
    let deep = with(RenderSettings { max_depth: 9, ..RenderSettings::default() });
    assert_eq!(refused(&cam, &deep), LimitError::Bounces { depth: 9, max: 8 });
}

/// A lambertian-ish white floor under a sun straight above, seen from above by an
/// orthographic camera: radiance = BRDF x E (glTF BRDF at normal incidence:
/// diffuse (1-F0)/pi plus the GGX peak of roughness 1, F0 = 0.04).
#[test]
fn direct_light_matches_the_brdf_and_shadows_block_it() {
    let blocker = quad(
        "blocker",
        [
            Vec3::new(-1.0, 1.0, 1.0),
            Vec3::new(0.0, 1.0, 1.0),
            Vec3::new(0.0, 1.0, -1.0),
            Vec3::new(-1.0, 1.0, -1.0),
        ],
        0,
    );
    let lux = 2.0;
    let s = scene(vec![floor(0.0, 10.0, 0), blocker], vec![white()], vec![sun(-Vec3::Y, lux)]);
    let to_world = Mat4::from_translation(Vec3::new(0.0, 0.5, 0.0))
        * Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2);
    let cam = Camera::new(CameraModel::Orthographic { ymag: 2.0 }, to_world, 40, 40, 0.0, 100.0);
    let (film, stats) = render(&s, &cam, &RenderSettings::default());
    // Expected: f at n = v = l: F = F0 = 0.04, D = 1/pi (alpha 1), V = 1/4.
    let pi = std::f32::consts::PI;
    let expected = ((1.0 - 0.04) / pi + 0.04 / (pi * 4.0)) * lux;
    // Right half (x > 0): lit floor. Left half: under the blocker's shadow.
    let lit = film.get(30, 20).unwrap().rgba;
    let shadowed = film.get(10, 20).unwrap().rgba;
    assert!((lit.x - expected).abs() < 1e-3 * expected, "{} vs {expected}", lit.x);
    assert_eq!(lit.w, 1.0);
    assert_eq!(shadowed.x, 0.0, "file lights only: no ambient in shadow");
    assert!(stats.shadow_rays >= 1600);
    // Without shadow rays both halves are lit.
    let (film, stats) =
        render(&s, &cam, &RenderSettings { shadows: false, ..RenderSettings::default() });
    assert!((film.get(10, 20).unwrap().rgba.x - expected).abs() < 1e-3 * expected);
    assert_eq!(stats.shadow_rays, 0);
}

#[test]
fn alpha_mask_cut_outs_are_seen_through_and_cast_no_shadow() {
    let mut cut = quad(
        "cutout",
        [
            Vec3::new(-2.0, 1.0, 2.0),
            Vec3::new(2.0, 1.0, 2.0),
            Vec3::new(2.0, 1.0, -2.0),
            Vec3::new(-2.0, 1.0, -2.0),
        ],
        1,
    );
    // Alpha 0 on the left edge, 1 on the right: the cut runs through the middle.
    cut.colors = Some(vec![
        Vec4::new(1.0, 0.0, 0.0, 0.0),
        Vec4::new(1.0, 0.0, 0.0, 1.0),
        Vec4::new(1.0, 0.0, 0.0, 1.0),
        Vec4::new(1.0, 0.0, 0.0, 0.0),
    ]);
    let masked =
        Material { alpha_mode: AlphaMode::Mask, alpha_cutoff: 0.5, double_sided: true, ..white() };
    let s = scene(vec![floor(0.0, 10.0, 0), cut], vec![white(), masked], vec![sun(-Vec3::Y, 1.0)]);
    let to_world = Mat4::from_translation(Vec3::new(0.0, 3.0, 0.0))
        * Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2);
    let cam = Camera::new(CameraModel::Orthographic { ymag: 1.5 }, to_world, 30, 30, 0.0, 100.0);
    let (film, _) = render(
        &s,
        &cam,
        &RenderSettings { trace: TraceMode::PerPixel, ..RenderSettings::default() },
    );
    let left = film.get(5, 15).unwrap();
    let right = film.get(25, 15).unwrap();
    // Left: through the hole to the lit white floor (depth 3). Right: the red card (depth 2).
    assert!((left.surface.depth - 3.0).abs() < 1e-4, "{}", left.surface.depth);
    assert!(
        (left.rgba.y - 0.3085).abs() < 1e-3,
        "lit floor seen through the cut-out: {}",
        left.rgba
    );
    assert!((right.surface.depth - 2.0).abs() < 1e-4);
    assert!(
        right.rgba.x > 0.3 && right.rgba.y < 0.004,
        "red card, white specular only: {}",
        right.rgba
    );
    assert_eq!(right.surface.albedo, Vec3::new(1.0, 0.0, 0.0));
}

#[test]
fn nan_free_and_counted() {
    // A degenerate triangle and a zero-area light direction must not poison the image.
    let mut m = floor(0.0, 2.0, 0);
    m.normals = vec![Vec3::ZERO; 4];
    let s = scene(vec![m], vec![white()], vec![sun(Vec3::new(0.0, -1.0, 0.0), 1.0)]);
    let cam = camera(16, 16);
    let (film, stats) = render(&s, &cam, &RenderSettings::default());
    assert!(film.pixels().all(|p| p.rgba.is_finite() && p.surface.normal.is_finite()));
    assert_eq!(stats.nonfinite, 0);
}

#[test]
fn alpha_blend_composites_over_the_background_and_tints_shadows() {
    let mut glass = quad(
        "glass",
        [
            Vec3::new(-2.0, 1.0, 2.0),
            Vec3::new(2.0, 1.0, 2.0),
            Vec3::new(2.0, 1.0, -2.0),
            Vec3::new(-2.0, 1.0, -2.0),
        ],
        1,
    );
    glass.colors = Some(vec![Vec4::new(1.0, 0.0, 0.0, 0.25); 4]);
    let blend = Material { alpha_mode: AlphaMode::Blend, ..white() };
    let s = scene(vec![floor(0.0, 10.0, 0), glass], vec![white(), blend], vec![sun(-Vec3::Y, 1.0)]);
    let to_world = Mat4::from_translation(Vec3::new(0.0, 3.0, 0.0))
        * Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2);
    let cam = Camera::new(CameraModel::Orthographic { ymag: 1.5 }, to_world, 10, 10, 0.0, 100.0);
    let (film, _) = render(&s, &cam, &RenderSettings::default());
    let p = film.get(5, 5).unwrap();
    // White lambert-ish floor at 1 lux, n = v = l: 0.96/pi + 0.04/(4 pi).
    let pi = std::f32::consts::PI;
    let white_l = 0.96 / pi + 0.04 / (4.0 * pi);
    let spec = 0.04 / (4.0 * pi);
    // 0.25 x red glass + 0.75 x floor, the floor lit through the glass at 0.75.
    let r = 0.25 * white_l + 0.75 * 0.75 * white_l;
    let g = 0.25 * spec + 0.75 * 0.75 * white_l;
    assert!((p.rgba.x - r).abs() < 1e-3 && (p.rgba.y - g).abs() < 1e-3, "{} vs {r} {g}", p.rgba);
    assert!((p.rgba.w - 1.0).abs() < 1e-6);
    // AOVs come from the first surface.
    assert!((p.surface.depth - 2.0).abs() < 1e-4);
    assert_eq!(p.surface.albedo, Vec3::new(1.0, 0.0, 0.0));
}

/// Issue 13: a single-sided surface stops light only when the light is in front of it
/// (as a culled shadow map would), the same rule camera rays follow from the eye.
#[test]
fn single_sided_surfaces_stop_light_only_from_their_front() {
    let corners = [
        Vec3::new(-1.0, 1.0, 1.0),
        Vec3::new(0.0, 1.0, 1.0),
        Vec3::new(0.0, 1.0, -1.0),
        Vec3::new(-1.0, 1.0, -1.0),
    ];
    let mut reversed = corners;
    reversed.reverse();
    let lux = 2.0;
    let pi = std::f32::consts::PI;
    let lit = ((1.0 - 0.04) / pi + 0.04 / (pi * 4.0)) * lux;
    let to_world = Mat4::from_translation(Vec3::new(0.0, 0.5, 0.0))
        * Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2);
    let cam = Camera::new(CameraModel::Orthographic { ymag: 2.0 }, to_world, 40, 40, 0.0, 100.0);
    let single = white();
    let double = Material { double_sided: true, ..white() };
    for (name, quad_corners, material, expect) in [
        ("faces the sun, single-sided", corners, single.clone(), 0.0),
        ("turned away from the sun, single-sided", reversed, single, lit),
        ("turned away from the sun, double-sided", reversed, double, 0.0),
    ] {
        let blocker = quad("blocker", quad_corners, 1);
        let s = scene(
            vec![floor(0.0, 10.0, 0), blocker],
            vec![white(), material],
            vec![sun(-Vec3::Y, lux)],
        );
        let (film, _) = render(&s, &cam, &RenderSettings::default());
        // Under the blocker (left half) and beside it (right half, always lit).
        let under = film.get(10, 20).unwrap().rgba.x;
        assert!((under - expect).abs() < 1e-3 * lit, "{name}: {under} vs {expect}");
        assert!((film.get(30, 20).unwrap().rgba.x - lit).abs() < 1e-3 * lit, "{name}");
    }
}

#[test]
fn supersampling_point_filters_trace_one_ray_per_sample_with_the_same_beauty() {
    // The default scene: a checkerboard texture to the horizon and a cube.
    let bytes = include_bytes!("../scenes/default.glb");
    let scene =
        satrender::scene::load_from_slice(bytes, "default.glb", None, &Default::default()).unwrap();
    let cam = satrender::camera::choose::default_camera(&scene, 48, 32);
    let acc = BruteForce::build(&scene.triangle_meshes()).unwrap();
    for filter in [FilterKind::Nearest, FilterKind::Bilinear] {
        let r = Renderer::new(&scene, &acc, filter);
        let base =
            RenderSettings { spp: 4, seed: 3, specular_aa: false, ..RenderSettings::default() };
        // Keeping AOVs traces full sub-bundles (the footprint AOVs need the corners).
        let (bundles, sb) = r.render(&cam, &base, &|_| {}).unwrap();
        let (centres, sc) =
            r.render(&cam, &RenderSettings { aovs: false, ..base }, &|_| {}).unwrap();
        assert_eq!(sb.camera_rays, 48 * 32 * 4 * 5, "{filter:?}");
        assert_eq!(sc.camera_rays, 48 * 32 * 4, "{filter:?}");
        let a: Vec<_> = bundles.pixels().map(|p| p.rgba).collect();
        let b: Vec<_> = centres.pixels().map(|p| p.rgba).collect();
        assert_eq!(a, b, "{filter:?}: beauty differs");
        assert!(a.iter().any(|p| p.x != a[0].x), "a flat image proves nothing");
        // Specular antialiasing reads the corners: full bundles again.
        let aa = RenderSettings { aovs: false, specular_aa: true, ..base };
        let (_, sa) = r.render(&cam, &aa, &|_| {}).unwrap();
        let want = if filter == FilterKind::Nearest { 48 * 32 * 4 } else { 48 * 32 * 4 * 5 };
        assert_eq!(sa.camera_rays, want, "{filter:?}");
    }
}
