//! Ray-bundle throughput per backend and packet strategy (criterion).
//!
//! The same strategies as `satrender bench`, on one thread, over the built-in default
//! scene and the generated 1.5 M-triangle terrain. Throughput is in rays actually
//! traced, so criterion prints M elements/s = M rays/s (the shared-corner grid traces
//! about 2.1 rays per bundle, the others 5).
//!
//! `cargo bench --bench accel -- --warm-up-time 1 --measurement-time 3`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use satrender::bench::backend::{build, defaults};
use satrender::bench::engine::{hit_buffers, scene_camera, trace_frame};
use satrender::bench::layout::FrameRays;
use satrender::bench::terrain::{terrain_scene, LARGE_QUADS};
use satrender::scene::{load_from_slice, LoadOptions, Scene};

/// Image size per traced frame: big enough for full packets, small enough per iteration.
const WIDTH: u32 = 320;
const HEIGHT: u32 = 180;

fn scenes() -> Vec<(&'static str, Scene)> {
    let bytes = include_bytes!("../scenes/default.glb");
    let default = match load_from_slice(bytes, "default.glb", None, &LoadOptions::default()) {
        Ok(s) => s,
        Err(e) => panic!("the built-in scene must load: {e}"),
    };
    vec![("default", default), ("terrain", terrain_scene(LARGE_QUADS))]
}

fn accel(c: &mut Criterion) {
    let pool = match rayon::ThreadPoolBuilder::new().num_threads(1).build() {
        Ok(p) => p,
        Err(e) => panic!("thread pool: {e}"),
    };
    for (name, scene) in scenes() {
        let camera = scene_camera(&scene, WIDTH, HEIGHT);
        let mut group = c.benchmark_group(format!("accel/{name}"));
        for backend in defaults() {
            let built = match build(backend, &scene) {
                Ok(b) => b,
                Err(e) => panic!("{} build: {e}", backend.name()),
            };
            for &strategy in built.strategies {
                let frame = FrameRays::new(&camera, WIDTH, HEIGHT, 16, strategy.order());
                let mut hits = hit_buffers(&frame);
                group.throughput(Throughput::Elements(frame.rays() as u64));
                group.bench_function(BenchmarkId::new(backend.name(), strategy.name()), |b| {
                    b.iter(|| trace_frame(built.accel.as_ref(), &frame, &mut hits, strategy, &pool))
                });
            }
        }
        group.finish();
    }
}

criterion_group!(benches, accel);
criterion_main!(benches);
