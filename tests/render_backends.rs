//! The real backends on a real model: the shared-corner grid (16-ray packets of 4x4
//! neighbouring rays) gives the same film, AOVs included, as five rays per pixel, for
//! Embree and the BVH; and the two backends agree closely with each other.

use satrender::film::{Film, BACKGROUND_DEPTH};
use satrender::render::{build_accel, Backend, Background, RenderSettings, Renderer, TraceMode};
use satrender::scene::{load, LoadOptions, Scene};
use satrender::texture::FilterKind;
use std::path::PathBuf;

mod common;

fn models_dir() -> PathBuf {
    common::models("DamagedHelmet")
}

fn helmet() -> Scene {
    let path = models_dir().join("DamagedHelmet/glTF-Binary/DamagedHelmet.glb");
    load(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn render(scene: &Scene, backend: Backend, trace: TraceMode) -> Film {
    let accel = build_accel(scene, backend).unwrap();
    let cam = satrender::camera::choose::default_camera(scene, 120, 90);
    let r = Renderer::new(scene, accel.as_ref(), FilterKind::Sat);
    let settings = RenderSettings { trace, ..RenderSettings::default() };
    r.render(&cam, &settings, &|_| {}).unwrap().0
}

fn check_modes_agree(backend: Backend) -> Film {
    let scene = helmet();
    let shared = render(&scene, backend, TraceMode::SharedCorners);
    let five = render(&scene, backend, TraceMode::PerPixel);
    let covered = shared.pixels().filter(|p| p.surface.depth < BACKGROUND_DEPTH).count();
    assert!(covered > 1000, "the helmet is in view: {covered} pixels");
    assert!(shared == five, "{backend:?}: shared-corner and five-ray films differ");
    shared
}

#[test]
fn bvh_shared_corners_equal_five_rays() {
    check_modes_agree(Backend::Bvh);
}

#[cfg(feature = "embree")]
#[test]
fn embree_shared_corners_equal_five_rays_and_match_the_bvh() {
    let e = check_modes_agree(Backend::Embree);
    let b = render(&helmet(), Backend::Bvh, TraceMode::SharedCorners);
    // Different traversal arithmetic may pick a different triangle on an edge: allow a
    // handful of pixels to differ, none of the rest.
    let differ = e
        .pixels()
        .zip(b.pixels())
        .filter(|(p, q)| (p.rgba - q.rgba).abs().max_element() > 1e-3)
        .count();
    assert!(differ * 200 < e.pixels().len(), "{differ} pixels differ between Embree and the BVH");
}

/// Whether this thread computes IEEE denormals (no flush-to-zero, no denormals-are-zero).
#[cfg(feature = "embree")]
fn keeps_denormals() -> bool {
    use std::hint::black_box;
    let ftz_off = black_box(f32::MIN_POSITIVE) * black_box(0.5) > 0.0;
    let daz_off = black_box(f32::from_bits(1)) * black_box(1.0e30) > 0.0;
    ftz_off && daz_off
}

/// Building and tracing Embree leaves the render threads' floating-point environment
/// alone, so the BVH's film is the same before and after Embree ran on those threads —
/// and therefore the same in builds with and without the `embree` feature (nothing else
/// in the BVH path depends on the feature; `scripts/ftz-identity.sh` compares the two
/// builds' files directly).
#[cfg(feature = "embree")]
#[test]
fn embree_leaves_the_floating_point_environment_and_the_bvh_film_alone() {
    use rayon::prelude::*;
    let scene = helmet();
    let pool = satrender::render::thread_pool(Some(2)).unwrap();
    let bvh_film = || pool.install(|| render(&scene, Backend::Bvh, TraceMode::SharedCorners));
    let on_workers = || pool.install(|| (0..64).into_par_iter().all(|_| keeps_denormals()));
    assert!(keeps_denormals() && on_workers(), "denormals are flushed before Embree ran");
    let before = bvh_film();
    let embree = pool.install(|| render(&scene, Backend::Embree, TraceMode::SharedCorners));
    assert!(embree.pixels().any(|p| p.rgba.w > 0.0));
    assert!(keeps_denormals() && on_workers(), "Embree left flush-to-zero set");
    assert!(bvh_film() == before, "the BVH film changed after Embree ran");
}

/// Issue 13: the default view of a file without cameras is a three-quarter view from
/// above, so a flat model is never edge-on: TwoSidedPlane (a plane in z = 0) and
/// MorphPrimitivesTest (a flat morphing sheet) each fill well over 5% of the frame.
#[test]
fn flat_models_fill_the_default_view() {
    for rel in [
        "features/TwoSidedPlane/glTF/TwoSidedPlane.gltf",
        "features/MorphPrimitivesTest/glTF-Binary/MorphPrimitivesTest.glb",
    ] {
        let path = models_dir().join(rel);
        if !path.exists() {
            eprintln!("skipped: {} not found", path.display());
            continue;
        }
        let scene = load(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{rel}: {e}"));
        assert!(scene.cameras.is_empty(), "{rel}");
        // A transparent background, so alpha is the model's coverage (the sky is opaque).
        let accel = build_accel(&scene, Backend::Bvh).unwrap_or_else(|e| panic!("{rel}: {e}"));
        let cam = satrender::camera::choose::default_camera(&scene, 120, 90);
        let settings =
            RenderSettings { background: Background::Transparent, ..RenderSettings::default() };
        let renderer = Renderer::new(&scene, accel.as_ref(), FilterKind::Sat);
        let film = renderer.render(&cam, &settings, &|_| {}).unwrap_or_else(|e| panic!("{e}")).0;
        let covered = film.pixels().filter(|p| p.rgba.w > 0.5).count();
        let share = covered as f64 / film.pixels().len() as f64;
        eprintln!("{rel} covers {:.1}% of the default view", share * 100.0);
        assert!(share > 0.05, "{rel}: {share}");
        assert!(share < 0.95, "{rel}: the background shows around the model ({share})");
    }
}
