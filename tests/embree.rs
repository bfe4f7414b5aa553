//! Embree wrapper and backend against analytic answers, single rays and brute force.
//!
//! Runs against whichever Embree `build.rs` found (Embree 3 by default on Debian 12;
//! `scripts/test-embree4.sh` runs the same file against Embree 4).

use glam::Vec3;
use satrender::accel::brute::BruteForce;
use satrender::accel::embree_backend::{EmbreeAccel, EmbreeOptions};
use satrender::accel::{Accel, AccelError, TriangleMesh};
use satrender::embree::{
    BuildQuality, CommittedScene, Device, EmbreeError, RayHitPacket16, RayHitPacket4,
    RayHitPacket8, RayPacket, Scene, SceneOptions, TriangleGeometry,
};
use satrender::ray::{Hit, Ray};

/// Small deterministic generator (PCG-XSH-RR, O'Neill 2014), so failures reproduce.
struct Pcg(u64);

impl Pcg {
    fn next_u32(&mut self) -> u32 {
        let old = self.0;
        self.0 = old.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        xorshifted.rotate_right((old >> 59) as u32)
    }
    fn unit(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 / (1u32 << 24) as f32
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }
    fn vec(&mut self, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(self.range(lo, hi), self.range(lo, hi), self.range(lo, hi))
    }
}

/// A random mesh with shared vertices: `n` vertices in `[-1, 1]^3`, triangles joining a
/// random vertex to two of the following 16 (varied sizes, many overlaps). No triangle
/// appears twice: duplicates tie exactly, and which of two identical triangles a
/// traversal reports first is unspecified.
fn random_mesh(rng: &mut Pcg, n: u32, triangles: usize) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    // A random walk reflected at the cube's faces: consecutive vertices are close, so
    // triangles are small to medium sized (a realistic BVH) while the walk folds over
    // itself. (Clamping would put coplanar triangles on the faces: exact ties.)
    let reflect = |x: f32| {
        if x > 1.0 {
            2.0 - x
        } else if x < -1.0 {
            -2.0 - x
        } else {
            x
        }
    };
    let mut p = rng.vec(-1.0, 1.0);
    let pos: Vec<Vec3> = (0..n)
        .map(|_| {
            let q = p + rng.vec(-0.12, 0.12);
            p = Vec3::new(reflect(q.x), reflect(q.y), reflect(q.z));
            p
        })
        .collect();
    let mut seen = std::collections::HashSet::new();
    let mut idx = Vec::with_capacity(triangles);
    while idx.len() < triangles {
        let a = rng.next_u32() % n;
        let b = (a + 1 + rng.next_u32() % 8) % n;
        let c = (a + 9 + rng.next_u32() % 8) % n;
        let mut key = [a, b, c];
        key.sort_unstable();
        if seen.insert(key) {
            idx.push([a, b, c]);
        }
    }
    (pos, idx)
}

/// Rays from a sphere of radius 3 towards random points of the mesh's cube.
fn random_rays(rng: &mut Pcg, count: usize) -> Vec<Ray> {
    (0..count)
        .map(|_| {
            let org = rng.vec(-1.0, 1.0).normalize_or(Vec3::X) * 3.0;
            let target = rng.vec(-1.0, 1.0);
            Ray::new(org, target - org)
        })
        .collect()
}

fn scene_of(meshes: &[(&[Vec3], &[[u32; 3]])], options: SceneOptions) -> CommittedScene {
    let device = Device::new().unwrap();
    let mut scene = Scene::new(&device, options).unwrap();
    for (pos, idx) in meshes {
        scene.attach(TriangleGeometry::new(&device, pos, idx).unwrap()).unwrap();
    }
    scene.commit().unwrap()
}

const UNIT_TRIANGLE: [Vec3; 3] = [Vec3::ZERO, Vec3::X, Vec3::Y];

/// `got` equals `want` up to Embree's rounding: its Pluecker test is one or two ulps off
/// on some CPUs' kernels (AVX2 on AMD EPYC: t = 1 - 2^-24) and exact on others.
fn assert_close(got: [f32; 3], want: [f32; 3]) {
    let ok =
        got.iter().zip(&want).all(|(g, w)| (g - w).abs() <= 4.0 * f32::EPSILON * w.abs().max(1.0));
    assert!(ok, "{got:?} vs {want:?}");
}

#[test]
fn triangle_hit_and_miss_with_t_u_v() {
    let scene = scene_of(&[(&UNIT_TRIANGLE, &[[0, 1, 2]])], SceneOptions::default());
    for coherent in [false, true] {
        let h =
            scene.intersect(&Ray::new(Vec3::new(0.25, 0.5, 1.0), -Vec3::Z), coherent).expect("hit");
        assert_close([h.t, h.u, h.v], [1.0, 0.25, 0.5]);
        assert_eq!((h.geom_id, h.prim_id), (0, 0));
        assert_eq!(h.ng.normalize(), Vec3::Z);
        let far = scene.intersect(&Ray::new(Vec3::new(0.5, 0.125, 4.0), -2.0 * Vec3::Z), coherent);
        let far = far.expect("hit");
        assert_close([far.t, far.u, far.v], [2.0, 0.5, 0.125]);
        // Outside the triangle (u + v > 1), beyond tfar, before tnear, pointing away.
        let miss = Ray::new(Vec3::new(0.75, 0.5, 1.0), -Vec3::Z);
        assert_eq!(scene.intersect(&miss, coherent), None);
        assert!(!scene.occluded(&miss, coherent));
        let short = Ray::segment(Vec3::new(0.25, 0.5, 1.0), -Vec3::Z, 0.0, 0.5);
        assert_eq!(scene.intersect(&short, coherent), None);
        let late = Ray::segment(Vec3::new(0.25, 0.5, 1.0), -Vec3::Z, 1.5, f32::INFINITY);
        assert_eq!(scene.intersect(&late, coherent), None);
        assert_eq!(scene.intersect(&Ray::new(Vec3::new(0.25, 0.5, 1.0), Vec3::Z), coherent), None);
        // Untraceable rays never reach Embree and miss.
        assert_eq!(scene.intersect(&Ray::new(Vec3::NAN, -Vec3::Z), coherent), None);
    }
}

#[test]
fn accel_backend_hits_the_triangle() {
    let acc =
        EmbreeAccel::build(&[TriangleMesh { positions: &UNIT_TRIANGLE, indices: &[[0, 1, 2]] }])
            .unwrap();
    let h = acc.intersect(&Ray::new(Vec3::new(0.25, 0.5, 1.0), -Vec3::Z)).unwrap();
    assert_close([h.t, h.u, h.v], [1.0, 0.25, 0.5]);
    assert_eq!((h.geom_id, h.prim_id), (0, 0));
    assert!(acc.intersect(&Ray::new(Vec3::new(0.75, 0.5, 1.0), -Vec3::Z)).is_none());
}

/// Traces `rays` in packets of type `P` with the active lanes of `mask` (bit per lane),
/// and checks every active lane against the single-ray result, bit for bit.
fn check_packets<P: RayPacket>(
    scene: &CommittedScene,
    rays: &[Ray],
    single: &[Option<Hit>],
    mask: u32,
    coherent: bool,
) -> usize {
    let lanes: Vec<usize> = (0..P::WIDTH).filter(|l| mask & (1 << l) != 0).collect();
    let mut packet = P::new(coherent);
    let mut checked = 0;
    for (group, expected) in rays.chunks(lanes.len()).zip(single.chunks(lanes.len())) {
        packet.clear();
        for (ray, &lane) in group.iter().zip(&lanes) {
            assert!(packet.set(lane, ray));
        }
        scene.intersect_packet(&mut packet);
        for (k, &lane) in lanes.iter().enumerate().take(group.len()) {
            assert_eq!(
                packet.hit(lane),
                expected[k],
                "lane {lane} of width {}, mask {mask:#x}",
                P::WIDTH
            );
            checked += 1;
        }
        for lane in (0..P::WIDTH).filter(|l| !lanes[..group.len().min(lanes.len())].contains(l)) {
            assert_eq!(packet.hit(lane), None, "inactive lane {lane} reported a hit");
        }
        // Occlusion of the same packet agrees with the single-ray hits.
        packet.clear();
        for (ray, &lane) in group.iter().zip(&lanes) {
            packet.set(lane, ray);
        }
        scene.occluded_packet(&mut packet);
        for (k, &lane) in lanes.iter().enumerate().take(group.len()) {
            assert_eq!(packet.occluded(lane), expected[k].is_some(), "occlusion lane {lane}");
        }
    }
    checked
}

#[test]
fn packets_return_exactly_the_single_ray_hits() {
    let mut rng = Pcg(0x5eed_0001);
    let (pos, idx) = random_mesh(&mut rng, 3000, 4000);
    let rays = random_rays(&mut rng, 12_000);
    for options in [
        SceneOptions::default(),
        SceneOptions { quality: BuildQuality::High, robust: true, compact: false },
    ] {
        let scene = scene_of(&[(&pos, &idx)], options);
        let single: Vec<Option<Hit>> = rays.iter().map(|r| scene.intersect(r, false)).collect();
        let hits = single.iter().flatten().count();
        assert!(
            hits > rays.len() / 4 && hits < rays.len(),
            "{hits} hits: test needs hits and misses"
        );
        for coherent in [false, true] {
            // Full masks, contiguous partial masks, and scattered 5-lane masks.
            assert_eq!(
                check_packets::<RayHitPacket4>(&scene, &rays, &single, 0xF, coherent),
                rays.len()
            );
            check_packets::<RayHitPacket4>(&scene, &rays, &single, 0b0110, coherent);
            assert_eq!(
                check_packets::<RayHitPacket8>(&scene, &rays, &single, 0xFF, coherent),
                rays.len()
            );
            check_packets::<RayHitPacket8>(&scene, &rays, &single, 0b1010_1101, coherent);
            check_packets::<RayHitPacket8>(&scene, &rays, &single, 0b0001_1111, coherent);
            assert_eq!(
                check_packets::<RayHitPacket16>(&scene, &rays, &single, 0xFFFF, coherent),
                rays.len()
            );
            check_packets::<RayHitPacket16>(
                &scene,
                &rays,
                &single,
                0b1000_0100_0010_0101,
                coherent,
            );
            check_packets::<RayHitPacket16>(&scene, &rays, &single, 0x0FFF, coherent);
        }
    }
}

#[test]
fn occlusion_agrees_with_intersection() {
    let mut rng = Pcg(0x5eed_0002);
    let (pos, idx) = random_mesh(&mut rng, 2000, 3000);
    let scene = scene_of(&[(&pos, &idx)], SceneOptions::default());
    let rays = random_rays(&mut rng, 10_000);
    let mut blocked = 0;
    for ray in &rays {
        let hit = scene.intersect(ray, false);
        assert_eq!(scene.occluded(ray, false), hit.is_some());
        if let Some(h) = hit {
            blocked += 1;
            // Nothing lies before the closest hit; something lies just after it.
            let before = Ray::segment(ray.org, ray.dir, 0.0, h.t * 0.5);
            assert!(!scene.occluded(&before, false));
            let through = Ray::segment(ray.org, ray.dir, 0.0, h.t * 1.001);
            assert!(scene.occluded(&through, false));
        }
    }
    assert!(blocked > 1000);
}

/// Watertight brute force and Embree may disagree, within float rounding, for rays
/// through an edge or vertex, and on `t` for rays grazing the triangle's plane (the
/// distance is ill-conditioned there); such rays are skipped, everything else must match.
fn ill_conditioned(ray: &Ray, h: &Hit) -> bool {
    let w = 1.0 - h.u - h.v;
    let cos = ray.dir.normalize().dot(h.ng.normalize()).abs();
    h.u.min(h.v).min(w) < 1e-4 || cos < 0.05
}

#[test]
fn embree_accel_agrees_with_brute_force() {
    let mut rng = Pcg(0x5eed_0003);
    let (pa, ia) = random_mesh(&mut rng, 800, 1000);
    let (pb, ib) = random_mesh(&mut rng, 500, 700);
    let (pc, ic) = (Vec::new(), Vec::new()); // empty mesh keeps its geometry id
    let (pd, id) = random_mesh(&mut rng, 300, 400);
    let meshes = [
        TriangleMesh { positions: &pa, indices: &ia },
        TriangleMesh { positions: &pb, indices: &ib },
        TriangleMesh { positions: &pc, indices: &ic },
        TriangleMesh { positions: &pd, indices: &id },
    ];
    let brute = BruteForce::build(&meshes).unwrap();
    let rays = random_rays(&mut rng, 10_000);
    let expected: Vec<(Option<Hit>, bool)> =
        rays.iter().map(|r| (brute.intersect(r), brute.occluded(r))).collect();
    for quality in [BuildQuality::Low, BuildQuality::Medium, BuildQuality::High] {
        let options = EmbreeOptions { quality, ..EmbreeOptions::default() };
        let embree = EmbreeAccel::build_with(&meshes, &options).unwrap();
        assert_eq!(embree.stats().triangles, 2100);
        let mut packed = vec![None; rays.len()];
        embree.intersect_packets(&rays, &mut packed, 5);
        let (mut compared, mut skipped) = (0, 0);
        let mut seen_geoms = [false; 4];
        for (i, ray) in rays.iter().enumerate() {
            let (want, want_blocked) = expected[i];
            let got = embree.intersect(ray);
            assert_eq!(got, packed[i], "ray {i}: packet of 5 differs from single ray");
            if want.is_some_and(|h| ill_conditioned(ray, &h))
                || got.is_some_and(|h| ill_conditioned(ray, &h))
            {
                skipped += 1;
                continue;
            }
            compared += 1;
            match (want, got) {
                (None, None) => {}
                (Some(w), Some(g)) => {
                    seen_geoms[g.geom_id as usize] = true;
                    let same_tri = (w.geom_id, w.prim_id) == (g.geom_id, g.prim_id);
                    // Two triangles at (nearly) the same distance may tie either way.
                    assert!(same_tri || (w.t - g.t).abs() <= 1e-5 * w.t, "ray {i}: {w:?} vs {g:?}");
                    assert!((w.t - g.t).abs() <= 1e-5 * w.t, "ray {i}: t {} vs {}", w.t, g.t);
                    if same_tri {
                        assert!(
                            (w.u - g.u).abs() < 1e-4 && (w.v - g.v).abs() < 1e-4,
                            "ray {i}: {w:?} vs {g:?}"
                        );
                        let cos = w.ng.normalize().dot(g.ng.normalize());
                        assert!(cos > 0.9999, "ray {i}: normals {} vs {}", w.ng, g.ng);
                    }
                }
                (w, g) => panic!("ray {i}: brute force {w:?}, embree {g:?}"),
            }
            assert_eq!(want_blocked, embree.occluded(ray), "ray {i} occlusion");
        }
        assert!(skipped * 100 < rays.len(), "{skipped} rays skipped as edge cases");
        assert!(compared > 9000);
        assert_eq!(seen_geoms, [true, true, false, true]);
    }
}

#[test]
fn out_of_range_index_is_an_error_with_message() {
    let device = Device::new().unwrap();
    let err = TriangleGeometry::new(&device, &UNIT_TRIANGLE, &[[0, 1, 2], [2, 1, 3]]).unwrap_err();
    assert_eq!(err.code, EmbreeError::INVALID_ARGUMENT);
    assert!(
        err.to_string().contains("triangle 1 uses vertex 3, but the geometry has 3 vertices"),
        "{err}"
    );

    let err = EmbreeAccel::build(&[
        TriangleMesh { positions: &UNIT_TRIANGLE, indices: &[[0, 1, 2]] },
        TriangleMesh { positions: &UNIT_TRIANGLE, indices: &[[0, 1, 2], [0, 4_000_000_000, 1]] },
    ])
    .unwrap_err();
    assert!(matches!(
        err,
        AccelError::IndexOutOfRange { mesh: 1, triangle: 1, index: 4_000_000_000, vertex_count: 3 }
    ));
    assert!(err.to_string().contains("mesh 1: triangle 1 uses vertex 4000000000"), "{err}");

    let nan = [Vec3::ZERO, Vec3::new(f32::NAN, 0.0, 0.0), Vec3::Y];
    let err =
        EmbreeAccel::build(&[TriangleMesh { positions: &nan, indices: &[[0, 1, 2]] }]).unwrap_err();
    assert!(matches!(err, AccelError::NonFiniteVertex { mesh: 0, vertex: 1 }), "{err}");
}

#[test]
fn invalid_scene_operation_is_an_embree_error_with_message() {
    // Attaching a geometry made on another device: Embree itself rejects it through the
    // error callback, and the wrapper turns that into an Err carrying Embree's message.
    let a = Device::new().unwrap();
    let b = Device::new().unwrap();
    let mut scene = Scene::new(&a, SceneOptions::default()).unwrap();
    let foreign = TriangleGeometry::new(&b, &UNIT_TRIANGLE, &[[0, 1, 2]]).unwrap();
    let err = scene.attach(foreign).unwrap_err();
    assert_eq!(err.code, EmbreeError::INVALID_ARGUMENT, "{err}");
    assert!(err.message.contains("rtcAttachGeometryByID"), "{err}");
    assert!(err.message.contains("different devices"), "{err}");
    assert!(err.to_string().contains("RTC_ERROR_INVALID_ARGUMENT"), "{err}");
    // The error was collected: the next operation on the device succeeds.
    scene.attach(TriangleGeometry::new(&a, &UNIT_TRIANGLE, &[[0, 1, 2]]).unwrap()).unwrap();
    let scene = scene.commit().unwrap();
    assert_eq!(scene.geometry_count(), 1);
    assert!(scene.intersect(&Ray::new(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z), false).is_some());

    let err = Device::with_config("threads=1,frobnicate=1").unwrap_err();
    assert!(err.message.contains("unknown Embree device config key \"frobnicate\""), "{err}");
}

#[test]
fn committed_scene_is_traced_from_rayon_threads() {
    use rayon::prelude::*;
    let mut rng = Pcg(0x5eed_0004);
    let (pos, idx) = random_mesh(&mut rng, 2000, 3000);
    let acc = EmbreeAccel::build(&[TriangleMesh { positions: &pos, indices: &idx }]).unwrap();
    let rays = random_rays(&mut rng, 20_000);
    let sequential: Vec<Option<Hit>> = rays.iter().map(|r| acc.intersect(r)).collect();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(4).build().unwrap();
    let parallel: Vec<Option<Hit>> = pool.install(|| {
        rays.par_chunks(64)
            .flat_map_iter(|chunk| {
                let mut hits = vec![None; chunk.len()];
                acc.intersect_packets(chunk, &mut hits, 16);
                hits
            })
            .collect()
    });
    assert_eq!(parallel, sequential);
    // The scene also moves to and is dropped on another thread.
    std::thread::spawn(move || drop(acc)).join().unwrap();
}

#[test]
fn empty_scene_misses_everything() {
    let acc = EmbreeAccel::build(&[]).unwrap();
    let rays = random_rays(&mut Pcg(7), 100);
    let mut hits = vec![
        Some(Hit {
            t: 0.0,
            geom_id: 0,
            inst_id: 0,
            prim_id: 0,
            u: 0.0,
            v: 0.0,
            ng: Vec3::ZERO
        });
        100
    ];
    acc.intersect_packets(&rays, &mut hits, 8);
    assert!(hits.iter().all(Option::is_none));
    assert_eq!(acc.stats().triangles, 0);
}

#[test]
fn build_quality_and_coherence_options_do_not_change_results() {
    let mut rng = Pcg(0x5eed_0005);
    let (pos, idx) = random_mesh(&mut rng, 1000, 1500);
    let meshes = [TriangleMesh { positions: &pos, indices: &idx }];
    let rays = random_rays(&mut rng, 4000);
    let reference = EmbreeAccel::build(&meshes).unwrap();
    let want: Vec<_> =
        rays.iter().map(|r| reference.intersect(r).map(|h| (h.geom_id, h.prim_id))).collect();
    for (quality, coherent) in [(BuildQuality::Low, false), (BuildQuality::High, true)] {
        let options =
            EmbreeOptions { quality, coherent, robust: true, device_config: "threads=2".into() };
        let acc = EmbreeAccel::build_with(&meshes, &options).unwrap();
        let mut hits = vec![None; rays.len()];
        acc.intersect_packets(&rays, &mut hits, 4);
        let got: Vec<_> = hits.iter().map(|h| h.map(|h| (h.geom_id, h.prim_id))).collect();
        let same = want.iter().zip(&got).filter(|(a, b)| a == b).count();
        // Different BVHs may break exact distance ties differently; nothing else.
        assert!(same >= rays.len() - 4, "{same} of {} agree", rays.len());
    }
}
