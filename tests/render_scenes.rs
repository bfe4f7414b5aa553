//! Renders of the generated scenes in `scenes/` at low resolution, with checks on
//! values: SAT averages distant checkers to their mean where nearest aliases, SAT's
//! error against a 256-sample nearest reference is within a margin of its measured value
//! (well under nearest's and trilinear's), and wrap modes behave as glTF defines them.
//!
//! The scenes have a handful of triangles, so the brute-force backend is used: these
//! tests are about filtering and shading, not intersection.

use glam::Vec3;
use satrender::accel::brute::BruteForce;
use satrender::camera::Camera;
use satrender::film::{Film, BACKGROUND_DEPTH};
use satrender::render::{RenderSettings, Renderer};
use satrender::scene::{load, LoadOptions, Scene};
use satrender::texture::FilterKind;
use std::path::PathBuf;

fn load_scene(name: &str) -> Scene {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name);
    load(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn render(scene: &Scene, w: u32, h: u32, filter: FilterKind, spp: u32) -> Film {
    let acc = BruteForce::build(&scene.triangle_meshes()).unwrap();
    let cam = Camera::from_scene(&scene.cameras[0], w, h);
    let r = Renderer::new(scene, &acc, filter);
    r.render(&cam, &RenderSettings { spp, seed: 1, ..RenderSettings::default() }, &|_| {})
        .unwrap()
        .0
}

fn rmse(a: &Film, b: &Film) -> f64 {
    let n = a.pixels().len() as f64;
    let sum: f64 = a
        .pixels()
        .zip(b.pixels())
        .map(|(p, q)| (p.rgba.truncate() - q.rgba.truncate()).length_squared() as f64 / 3.0)
        .sum();
    (sum / n).sqrt()
}

fn mean_and_std(v: &[f32]) -> (f32, f32) {
    let n = v.len() as f32;
    let m = v.iter().sum::<f32>() / n;
    (m, (v.iter().map(|x| (x - m) * (x - m)).sum::<f32>() / n).sqrt())
}

/// Albedo of pixels on the plane farther than 25 m: the last few rows below the
/// horizon, where a pixel's footprint spans tens of checks along the view.
fn far_albedo(film: &Film) -> Vec<f32> {
    film.pixels()
        .filter(|p| p.surface.depth < BACKGROUND_DEPTH && p.surface.depth > 25.0)
        .map(|p| p.surface.albedo.x)
        .collect()
}

#[test]
fn far_checkers_average_to_their_mean_with_sat_and_alias_with_nearest() {
    let scene = load_scene("checker_plane.glb");
    let sat = far_albedo(&render(&scene, 96, 64, FilterKind::Sat, 1));
    let nearest = far_albedo(&render(&scene, 96, 64, FilterKind::Nearest, 1));
    assert!(sat.len() >= 96, "far region has {} pixels", sat.len());
    let (m_sat, s_sat) = mean_and_std(&sat);
    let (m_near, s_near) = mean_and_std(&nearest);
    eprintln!(
        "far rows: SAT mean {m_sat:.4} std {s_sat:.4}; nearest mean {m_near:.4} std {s_near:.4}"
    );
    // Black (0) and white (1) checks in equal parts: mean 0.5 in linear.
    assert!((m_sat - 0.5).abs() < 0.02, "SAT mean {m_sat}");
    assert!(s_sat < 0.05, "SAT std {s_sat}");
    assert!(sat.iter().all(|a| (a - 0.5).abs() < 0.15), "every far SAT pixel is grey");
    // Nearest picks single texels: close to 0 or 1, a large pixel-to-pixel variance.
    assert!(s_near > 0.35, "nearest std {s_near}");
}

/// RMSE of 1-sample renders against `--filter nearest --spp 256` (the converged pixel
/// average), for nearest, trilinear and SAT.
struct Errors {
    nearest: f64,
    trilinear: f64,
    sat: f64,
}

fn errors(name: &str, w: u32, h: u32) -> Errors {
    let scene = load_scene(name);
    let reference = render(&scene, w, h, FilterKind::Nearest, 256);
    let e = |f| rmse(&render(&scene, w, h, f, 1), &reference);
    let errors = Errors {
        nearest: e(FilterKind::Nearest),
        trilinear: e(FilterKind::Trilinear),
        sat: e(FilterKind::Sat),
    };
    eprintln!(
        "{name} {w}x{h} RMSE vs nearest spp256: nearest {:.5} trilinear {:.5} SAT {:.5}; \
         SAT / nearest {:.3}, SAT / trilinear {:.3}",
        errors.nearest,
        errors.trilinear,
        errors.sat,
        errors.sat / errors.nearest,
        errors.sat / errors.trilinear
    );
    errors
}

// Thresholds: the measured values (issue 16) with a margin. A regression of the
// anisotropic SAT to one box per footprint (plane: SAT / nearest 0.232, SAT / trilinear
// 0.830; cube: 0.394, 0.928) or to trilinear (SAT / trilinear 1) fails them; the old
// thresholds (0.5 and 0.6 on SAT / nearest) let both pass.

#[test]
fn sat_error_against_reference_is_well_under_nearest_on_the_checker_plane() {
    let e = errors("checker_plane.glb", 96, 64);
    // Measured: SAT / nearest 0.053, trilinear / nearest 0.280.
    assert!(e.sat / e.nearest < 0.08, "SAT / nearest {}", e.sat / e.nearest);
    assert!(e.sat / e.trilinear < 0.3, "SAT / trilinear {}", e.sat / e.trilinear);
}

#[test]
fn sat_error_against_reference_is_well_under_nearest_on_the_far_cube() {
    let e = errors("cube_far.glb", 64, 48);
    // Measured: SAT / nearest 0.369, SAT / trilinear 0.869; one box per footprint gave
    // 0.394 and 0.928, so the margin here is small (4-5%, the code is deterministic).
    assert!(e.sat / e.nearest < 0.385, "SAT / nearest {}", e.sat / e.nearest);
    assert!(e.sat / e.trilinear < 0.91, "SAT / trilinear {}", e.sat / e.trilinear);
}

#[test]
fn wrap_modes_follow_gltf() {
    let scene = load_scene("wrap_modes.glb");
    let (w, h) = (420, 144);
    let film = render(&scene, w, h, FilterKind::Sat, 1);
    // Orthographic camera: ymag 1.2, so x spans +-1.2 * 420 / 144 = +-3.5.
    let half_x = 1.2 * w as f32 / h as f32;
    // Plane k spans x in [x0, x0 + 2], y in [-1, 1]; UV (-1, -1) top-left to (2, 2).
    let albedo = |k: usize, u: f32, v: f32| -> Vec3 {
        let x0 = -3.3 + 2.2 * k as f32;
        let x = x0 + (u + 1.0) * 2.0 / 3.0;
        let y = 1.0 - (v + 1.0) * 2.0 / 3.0;
        let px = ((x + half_x) / (2.0 * half_x) * w as f32) as u32;
        let py = ((1.2 - y) / 2.4 * h as f32) as u32;
        let p = film.get(px, py).unwrap();
        assert!(p.surface.depth < BACKGROUND_DEPTH, "plane {k} at uv {u},{v}");
        p.surface.albedo
    };
    let close = |a: Vec3, b: Vec3| (a - b).abs().max_element() < 0.05;
    let v = 0.9;
    // REPEAT: period 1.
    let r = |u| albedo(0, u, v);
    assert!(close(r(-0.7), r(0.3)) && close(r(1.3), r(0.3)), "{} {} {}", r(-0.7), r(0.3), r(1.3));
    // MIRRORED_REPEAT: mirrored about 0 and 1.
    let m = |u| albedo(1, u, v);
    assert!(close(m(-0.3), m(0.3)) && close(m(1.7), m(0.3)), "{} {} {}", m(-0.3), m(0.3), m(1.7));
    assert!(!close(m(-0.3), r(-0.3)), "mirrored differs from repeat");
    // CLAMP_TO_EDGE: the edge texel extends.
    let c = |u| albedo(2, u, v);
    assert!(close(c(-0.7), c(0.01)) && close(c(-0.2), c(0.01)), "{} {}", c(-0.7), c(0.01));
    assert!(close(c(1.6), c(0.99)) && !close(c(1.6), c(0.01)));
    // Red grows along u in the texture: the left edge is dark, the right bright.
    assert!(c(0.99).x > c(0.01).x + 0.3);
}
