//! End-to-end render of the built-in default scene, per texture filter (criterion).
//!
//! One 320x180 frame at one bundle per pixel with shadows, on one thread, with the
//! default backend (Embree when compiled in, else the BVH). Throughput is in pixel
//! bundles, so criterion prints M elements/s = M bundles/s.
//!
//! `cargo bench --bench render -- --warm-up-time 1 --measurement-time 3`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use satrender::bench::backend::{build, defaults};
use satrender::bench::engine::scene_camera;
use satrender::render::{RenderSettings, Renderer};
use satrender::scene::{load_from_slice, LoadOptions};
use satrender::texture::FilterKind;

const WIDTH: u32 = 320;
const HEIGHT: u32 = 180;

fn render(c: &mut Criterion) {
    let bytes = include_bytes!("../scenes/default.glb");
    let scene = match load_from_slice(bytes, "default.glb", None, &LoadOptions::default()) {
        Ok(s) => s,
        Err(e) => panic!("the built-in scene must load: {e}"),
    };
    let pool = match rayon::ThreadPoolBuilder::new().num_threads(1).build() {
        Ok(p) => p,
        Err(e) => panic!("thread pool: {e}"),
    };
    let Some(&backend) = defaults().first() else { panic!("no backend compiled in") };
    let built = match build(backend, &scene) {
        Ok(b) => b,
        Err(e) => panic!("{} build: {e}", backend.name()),
    };
    let camera = scene_camera(&scene, WIDTH, HEIGHT);
    let settings = RenderSettings { threads: Some(1), ..RenderSettings::default() };
    let mut group = c.benchmark_group(format!("render/default/{}", backend.name()));
    group.throughput(Throughput::Elements(u64::from(WIDTH * HEIGHT)));
    group.sample_size(10);
    for (name, filter) in [
        ("nearest", FilterKind::Nearest),
        ("bilinear", FilterKind::Bilinear),
        ("trilinear", FilterKind::Trilinear),
        ("sat", FilterKind::Sat),
        ("ewa", FilterKind::Ewa),
    ] {
        let renderer = pool.install(|| Renderer::new(&scene, built.accel.as_ref(), filter));
        group.bench_function(BenchmarkId::from_parameter(name), |b| {
            b.iter(|| pool.install(|| renderer.render(&camera, &settings, &|_| {})))
        });
    }
    group.finish();
}

criterion_group!(benches, render);
criterion_main!(benches);
