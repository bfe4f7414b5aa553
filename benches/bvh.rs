//! Primary-ray throughput of the pure-Rust BVH next to obvhs 0.4 (CWBVH, single rays),
//! bvh 0.13 and (feature `embree`) Embree, traced on the same rays in the same run, one
//! thread. Embree's best bundle strategy is the shared-corner grid in 16-wide coherent
//! packets: the `packet16` rays below are that grid's layout (4x4 blocks of
//! neighbouring pixel-spaced rays, `crate::render::layout::block_slot`).
//!
//! Scenes: DamagedHelmet (positions and indices read here with the `gltf` crate, node
//! transforms applied) and a generated displaced sphere of 1.5 M triangles.
//! Run briefly: `cargo bench --bench bvh -- --warm-up-time 1 --measurement-time 3`
//! (add `--no-default-features` without Embree). Throughput is in rays (criterion's
//! "elem/s"). `SATRENDER_BENCH_THREADS=2` also traces the packet strategies on two
//! threads (rayon, rays split into 64-packet chunks).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use glam::{Mat4, Vec3, Vec3A};
use satrender::accel::bvh::simd::Isa;
use satrender::accel::bvh::Bvh;
use satrender::accel::{Accel, TriangleMesh};
use satrender::ray::{Hit, Ray};
use std::path::PathBuf;
use std::time::Instant;

/// Image size for the pinhole camera.
const RES: usize = 384;

struct Scene {
    name: &'static str,
    /// Camera distance in bounding-sphere radii.
    distance: f32,
    meshes: Vec<(Vec<Vec3>, Vec<[u32; 3]>)>,
}

fn models_dir() -> PathBuf {
    std::env::var_os("SATRENDER_MODELS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/models"))
}

fn load_helmet() -> Scene {
    let path = models_dir().join("DamagedHelmet/glTF-Binary/DamagedHelmet.glb");
    let data = std::fs::read(&path).unwrap_or_else(|e| {
        panic!("DamagedHelmet not found at {} (set SATRENDER_MODELS): {e}", path.display())
    });
    let gltf = gltf::Gltf::from_slice(&data).expect("valid glb");
    let buffers =
        gltf::import_buffers(&gltf.document, None, gltf.blob.clone()).expect("glb buffers");
    let mut meshes = Vec::new();
    fn walk(
        node: gltf::Node<'_>,
        parent: Mat4,
        buffers: &[gltf::buffer::Data],
        out: &mut Vec<(Vec<Vec3>, Vec<[u32; 3]>)>,
    ) {
        let m = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if let Some(mesh) = node.mesh() {
            for prim in mesh.primitives() {
                let reader = prim.reader(|b| Some(&buffers[b.index()]));
                let pos: Vec<Vec3> = reader
                    .read_positions()
                    .expect("positions")
                    .map(|p| m.transform_point3(Vec3::from(p)))
                    .collect();
                let idx: Vec<u32> = match reader.read_indices() {
                    Some(i) => i.into_u32().collect(),
                    None => (0..pos.len() as u32).collect(),
                };
                let tris = idx.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
                out.push((pos, tris));
            }
        }
        for c in node.children() {
            walk(c, m, buffers, out);
        }
    }
    let scene = gltf.document.default_scene().or_else(|| gltf.document.scenes().next());
    for node in scene.expect("a scene").nodes() {
        walk(node, Mat4::IDENTITY, &buffers, &mut meshes);
    }
    Scene { name: "DamagedHelmet", distance: 1.6, meshes }
}

/// A bumpy sphere of `2 * nu * nv` triangles (1.5 M with the defaults).
fn generated_sphere() -> Scene {
    let (nu, nv) = (1024usize, 740usize);
    let mut pos = Vec::with_capacity((nu + 1) * (nv + 1));
    for j in 0..=nv {
        let th = std::f32::consts::PI * j as f32 / nv as f32;
        for i in 0..=nu {
            let ph = std::f32::consts::TAU * i as f32 / nu as f32;
            let r = 1.0 + 0.06 * (13.0 * th).sin() * (11.0 * ph).sin() + 0.01 * (97.0 * ph).sin();
            pos.push(Vec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin()) * r);
        }
    }
    let mut idx = Vec::with_capacity(2 * nu * nv);
    let w = (nu + 1) as u32;
    for j in 0..nv as u32 {
        for i in 0..nu as u32 {
            let a = j * w + i;
            idx.push([a, a + 1, a + w + 1]);
            idx.push([a, a + w + 1, a + w]);
        }
    }
    Scene { name: "Sphere1.5M", distance: 1.25, meshes: vec![(pos, idx)] }
}

fn bounds(s: &Scene) -> (Vec3, f32) {
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for (p, _) in &s.meshes {
        for &q in p {
            lo = lo.min(q);
            hi = hi.max(q);
        }
    }
    ((lo + hi) * 0.5, (hi - lo).length() * 0.5)
}

/// Pinhole camera fitted to the scene: ray through raster point (x, y).
struct Pinhole {
    eye: Vec3,
    corner: Vec3,
    du: Vec3,
    dv: Vec3,
}

impl Pinhole {
    fn fit(s: &Scene, distance: f32) -> Self {
        let (c, r) = bounds(s);
        let eye = c + Vec3::new(0.35, 0.25, 1.0).normalize() * distance * r;
        let fwd = (c - eye).normalize();
        let right = fwd.cross(Vec3::Y).normalize();
        let up = right.cross(fwd);
        let half = (25f32).to_radians().tan();
        let du = right * (2.0 * half / RES as f32);
        let dv = -up * (2.0 * half / RES as f32);
        Self { eye, corner: fwd - right * half + up * half, du, dv }
    }
    fn ray(&self, x: f32, y: f32) -> Ray {
        Ray::new(self.eye, self.corner + self.du * x + self.dv * y)
    }
}

/// Pixel centres in scanline order (single rays).
fn scanline(cam: &Pinhole) -> Vec<Ray> {
    (0..RES * RES).map(|i| cam.ray((i % RES) as f32 + 0.5, (i / RES) as f32 + 0.5)).collect()
}

/// Pixel centres in 4x4 blocks (16-ray groups).
fn blocks(cam: &Pinhole) -> Vec<Ray> {
    let mut v = Vec::with_capacity(RES * RES);
    for by in (0..RES).step_by(4) {
        for bx in (0..RES).step_by(4) {
            for y in by..by + 4 {
                for x in bx..bx + 4 {
                    v.push(cam.ray(x as f32 + 0.5, y as f32 + 0.5));
                }
            }
        }
    }
    v
}

/// Per-pixel 5-ray bundles: centre and four corners.
fn bundles(cam: &Pinhole) -> Vec<Ray> {
    let mut v = Vec::with_capacity(5 * RES * RES);
    for y in 0..RES {
        for x in 0..RES {
            let (fx, fy) = (x as f32, y as f32);
            v.push(cam.ray(fx + 0.5, fy + 0.5));
            v.push(cam.ray(fx, fy));
            v.push(cam.ray(fx + 1.0, fy));
            v.push(cam.ray(fx, fy + 1.0));
            v.push(cam.ray(fx + 1.0, fy + 1.0));
        }
    }
    v
}

/// bvh 0.13 needs its own shape type.
struct BvhTri {
    p: [nalgebra::Point3<f32>; 3],
    node: usize,
}
impl bvh::aabb::Bounded<f32, 3> for BvhTri {
    fn aabb(&self) -> bvh::aabb::Aabb<f32, 3> {
        bvh::aabb::Aabb::empty().grow(&self.p[0]).grow(&self.p[1]).grow(&self.p[2])
    }
}
impl bvh::bounding_hierarchy::BHShape<f32, 3> for BvhTri {
    fn set_bh_node_index(&mut self, i: usize) {
        self.node = i;
    }
    fn bh_node_index(&self) -> usize {
        self.node
    }
}

fn bench_scene(c: &mut Criterion, scene: &Scene) {
    let views: Vec<TriangleMesh<'_>> =
        scene.meshes.iter().map(|(p, i)| TriangleMesh { positions: p, indices: i }).collect();
    let ntris: usize = scene.meshes.iter().map(|m| m.1.len()).sum();

    let ours = Bvh::build(&views).expect("build");
    let st = ours.stats();
    eprintln!(
        "[{}] {} triangles; satrender bvh ({}): build {:.3} s, SAH {:.2}, {} nodes, {:.1} MB",
        scene.name,
        ntris,
        ours.isa().name(),
        st.build_seconds,
        st.sah_cost.unwrap_or(f64::NAN),
        ours.node_count(),
        st.memory_bytes as f64 / 1e6
    );

    #[cfg(feature = "embree")]
    let embree = {
        let e = satrender::accel::embree_backend::EmbreeAccel::build(&views).expect("embree build");
        let es = e.stats();
        eprintln!(
            "[{}] embree: build {:.3} s, {:.1} MB",
            scene.name,
            es.build_seconds,
            es.memory_bytes as f64 / 1e6
        );
        e
    };

    // obvhs: triangles reordered to the tree's primitive order (its own examples do so).
    let otris: Vec<obvhs::triangle::Triangle> = scene
        .meshes
        .iter()
        .flat_map(|(p, i)| {
            i.iter().map(move |t| obvhs::triangle::Triangle {
                v0: Vec3A::from(p[t[0] as usize]),
                v1: Vec3A::from(p[t[1] as usize]),
                v2: Vec3A::from(p[t[2] as usize]),
            })
        })
        .collect();
    let t0 = Instant::now();
    let ob = obvhs::cwbvh::builder::build_cwbvh_from_tris(
        &otris,
        obvhs::BvhBuildParams::medium_build(),
        &mut std::time::Duration::default(),
    );
    let ob_tris: Vec<_> = ob.primitive_indices.iter().map(|&i| otris[i as usize]).collect();
    eprintln!("[{}] obvhs cwbvh build {:.3} s", scene.name, t0.elapsed().as_secs_f64());

    let mut btris: Vec<BvhTri> = otris
        .iter()
        .map(|t| BvhTri {
            p: [t.v0, t.v1, t.v2].map(|v| nalgebra::Point3::new(v.x, v.y, v.z)),
            node: 0,
        })
        .collect();
    let t0 = Instant::now();
    let bv = bvh::bvh::Bvh::build(&mut btris);
    eprintln!("[{}] bvh 0.13 build {:.3} s", scene.name, t0.elapsed().as_secs_f64());

    let cam = Pinhole::fit(scene, scene.distance);
    let single = scanline(&cam);
    let block = blocks(&cam);
    let bundle = bundles(&cam);

    // The three libraries must see the same scene: compare hit counts and distances.
    let ours_hits: Vec<Option<Hit>> = single.iter().map(|r| ours.intersect(r)).collect();
    let mut agree = 0;
    for (r, h) in single.iter().zip(&ours_hits) {
        let or = obvhs::ray::Ray::new(Vec3A::from(r.org), Vec3A::from(r.dir), r.tnear, r.tfar);
        let mut oh = obvhs::ray::RayHit::none();
        let hit = ob.ray_traverse(or, &mut oh, |ray, id| ob_tris[id].intersect(ray));
        let same = match h {
            Some(h) => hit && (oh.t - h.t).abs() <= 1e-4 * h.t.abs().max(1.0),
            None => !hit,
        };
        agree += same as usize;
    }
    eprintln!(
        "[{}] {} rays, {} hits; obvhs agrees on {:.3}%",
        scene.name,
        single.len(),
        ours_hits.iter().filter(|h| h.is_some()).count(),
        100.0 * agree as f64 / single.len() as f64
    );

    let mut g = c.benchmark_group(scene.name);
    g.sample_size(10);
    g.throughput(Throughput::Elements(single.len() as u64));
    let mut hits = vec![None; bundle.len()];
    for isa in Isa::available() {
        let b = Bvh::build(&views).expect("build").with_isa(isa);
        g.bench_function(BenchmarkId::new("satrender-single", isa.name()), |bch| {
            bch.iter(|| {
                b.intersect_packets(&single, &mut hits[..single.len()], 1);
                hits[0]
            })
        });
        g.bench_function(BenchmarkId::new("satrender-packet16", isa.name()), |bch| {
            bch.iter(|| {
                b.intersect_packets(&block, &mut hits[..block.len()], 16);
                hits[0]
            })
        });
    }
    #[cfg(feature = "embree")]
    {
        // Same rays, same order: the hits must be the same up to edge ties.
        let mut eh = vec![None; block.len()];
        let mut oh = vec![None; block.len()];
        embree.intersect_packets(&block, &mut eh, 16);
        ours.intersect_packets(&block, &mut oh, 16);
        let same = eh
            .iter()
            .zip(&oh)
            .filter(|(a, b)| match (a, b) {
                (Some(a), Some(b)) => a.geom_id == b.geom_id && a.prim_id == b.prim_id,
                (None, None) => true,
                _ => false,
            })
            .count();
        eprintln!(
            "[{}] embree packet16 agrees with ours on {:.3}% of rays",
            scene.name,
            100.0 * same as f64 / block.len() as f64
        );
        g.bench_function("embree-single", |bch| {
            bch.iter(|| {
                embree.intersect_packets(&single, &mut hits[..single.len()], 1);
                hits[0]
            })
        });
        g.bench_function("embree-packet16", |bch| {
            bch.iter(|| {
                embree.intersect_packets(&block, &mut hits[..block.len()], 16);
                hits[0]
            })
        });
        if threads2() {
            g.bench_function("embree-packet16-2threads", |bch| {
                bch.iter(|| par_packets(&embree, &block, &mut hits[..block.len()], 16))
            });
        }
    }
    if threads2() {
        g.bench_function("satrender-packet16-2threads", |bch| {
            bch.iter(|| par_packets(&ours, &block, &mut hits[..block.len()], 16))
        });
    }
    g.bench_function("satrender-occluded-packet16", |bch| {
        let mut occ = vec![false; block.len()];
        bch.iter(|| {
            ours.occluded_packets(&block, &mut occ, 16);
            occ[0]
        })
    });
    g.bench_function("obvhs-0.4-cwbvh-single", |bch| {
        bch.iter(|| {
            let mut n = 0u32;
            for r in &single {
                let or =
                    obvhs::ray::Ray::new(Vec3A::from(r.org), Vec3A::from(r.dir), r.tnear, r.tfar);
                let mut oh = obvhs::ray::RayHit::none();
                if ob.ray_traverse(or, &mut oh, |ray, id| ob_tris[id].intersect(ray)) {
                    // Barycentrics, as our hits carry them.
                    let uv = ob_tris[oh.primitive_id as usize].compute_barycentric(&or);
                    n += (uv.x >= 0.0) as u32;
                }
            }
            n
        })
    });
    g.bench_function("bvh-0.13-single", |bch| {
        bch.iter(|| {
            let mut n = 0u32;
            for r in &single {
                let br = bvh::ray::Ray::new(
                    nalgebra::Point3::new(r.org.x, r.org.y, r.org.z),
                    nalgebra::Vector3::new(r.dir.x, r.dir.y, r.dir.z),
                );
                let mut best = f32::INFINITY;
                for t in bv.traverse_iterator(&br, &btris) {
                    let i = br.intersects_triangle(&t.p[0], &t.p[1], &t.p[2]);
                    best = best.min(i.distance);
                }
                n += best.is_finite() as u32;
            }
            n
        })
    });
    g.throughput(Throughput::Elements(bundle.len() as u64));
    g.bench_function("satrender-bundle5", |bch| {
        bch.iter(|| {
            ours.intersect_packets(&bundle, &mut hits, 5);
            hits[0]
        })
    });
    g.finish();
}

/// Whether `SATRENDER_BENCH_THREADS=2` asks for the two-thread runs.
fn threads2() -> bool {
    std::env::var("SATRENDER_BENCH_THREADS").is_ok_and(|v| v.trim() == "2")
}

/// Traces `rays` in `width`-groups on a two-thread rayon pool, 64 groups per task.
fn par_packets(a: &dyn Accel, rays: &[Ray], hits: &mut [Option<Hit>], width: usize) -> bool {
    use rayon::prelude::*;
    static POOL: std::sync::OnceLock<rayon::ThreadPool> = std::sync::OnceLock::new();
    let pool = POOL.get_or_init(|| {
        rayon::ThreadPoolBuilder::new().num_threads(2).build().expect("two-thread pool")
    });
    let chunk = 64 * width;
    pool.install(|| {
        rays.par_chunks(chunk)
            .zip(hits.par_chunks_mut(chunk))
            .for_each(|(r, h)| a.intersect_packets(r, h, width));
    });
    hits[0].is_some()
}

/// `SATRENDER_BENCH_ONCE=1`: trace the DamagedHelmet packet strategies once each and
/// exit, without criterion: a fixed workload for instruction counts under
/// `valgrind --tool=callgrind` (repeatable on a loaded machine, unlike timings).
fn once() {
    let scene = load_helmet();
    let views: Vec<TriangleMesh<'_>> =
        scene.meshes.iter().map(|(p, i)| TriangleMesh { positions: p, indices: i }).collect();
    let ours = Bvh::build(&views).expect("build");
    let cam = Pinhole::fit(&scene, scene.distance);
    let (block, bundle) = (blocks(&cam), bundles(&cam));
    let mut hits = vec![None; bundle.len()];
    ours.intersect_packets(&block, &mut hits[..block.len()], 16);
    let n16 = hits[..block.len()].iter().filter(|h| h.is_some()).count();
    ours.intersect_packets(&bundle, &mut hits, 5);
    let n5 = hits.iter().filter(|h| h.is_some()).count();
    eprintln!("once ({}): packet16 {n16} hits, bundle5 {n5} hits", ours.isa().name());
}

fn benches(c: &mut Criterion) {
    if std::env::var_os("SATRENDER_BENCH_ONCE").is_some() {
        once();
        std::process::exit(0);
    }
    // One thread, as the comparison asks (our build is parallel; tracing is serial here).
    // SATRENDER_BENCH_SCENES=helmet|sphere limits the run to one scene.
    let only = std::env::var("SATRENDER_BENCH_SCENES").unwrap_or_default();
    if only.is_empty() || only.contains("helmet") {
        bench_scene(c, &load_helmet());
    }
    if only.is_empty() || only.contains("sphere") {
        bench_scene(c, &generated_sphere());
    }
}

criterion_group!(bvh_benches, benches);
criterion_main!(bvh_benches);
