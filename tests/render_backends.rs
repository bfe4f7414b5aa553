//! The real backends on a real model: the shared-corner grid (16-ray packets of 4x4
//! neighbouring rays) gives the same film, AOVs included, as five rays per pixel, for
//! Embree and the BVH; and the two backends agree closely with each other.

use satrender::camera::Camera;
use satrender::film::{Film, BACKGROUND_DEPTH};
use satrender::render::trace::TraceMode;
use satrender::render::{build_accel, Backend, RenderSettings, Renderer};
use satrender::scene::{load, LoadOptions, Scene};
use satrender::texture::FilterKind;
use std::path::PathBuf;

fn models_dir() -> PathBuf {
    let dir = std::env::var_os("SATRENDER_MODELS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/models"));
    assert!(
        dir.join("DamagedHelmet").is_dir(),
        "sample models not found in {} (set SATRENDER_MODELS)",
        dir.display()
    );
    dir
}

fn helmet() -> Scene {
    let path = models_dir().join("DamagedHelmet/glTF-Binary/DamagedHelmet.glb");
    load(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn render(scene: &Scene, backend: Backend, trace: TraceMode) -> Film {
    let accel = build_accel(scene, backend).unwrap();
    let cam = Camera::from_scene(&scene.cameras[0], 120, 90);
    let r = Renderer::new(scene, accel.as_ref(), FilterKind::Sat);
    let settings = RenderSettings { trace, ..RenderSettings::default() };
    r.render(&cam, &settings, &|_| {}).unwrap().0
}

fn check_modes_agree(backend: Backend) -> Film {
    let scene = helmet();
    let shared = render(&scene, backend, TraceMode::SharedCorners);
    let five = render(&scene, backend, TraceMode::PerPixel);
    let covered = shared.pixels().iter().filter(|p| p.surface.depth < BACKGROUND_DEPTH).count();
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
        .iter()
        .zip(b.pixels())
        .filter(|(p, q)| (p.rgba - q.rgba).abs().max_element() > 1e-3)
        .count();
    assert!(differ * 200 < e.pixels().len(), "{differ} pixels differ between Embree and the BVH");
}
