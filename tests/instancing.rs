//! Instancing the Embree way (issue 13): meshes drawn several times are stored once and
//! traced through instances (Embree `RTC_GEOMETRY_TYPE_INSTANCE`, the BVH's two-level
//! tree). Expected numbers come from the files (read here by a small independent GLB
//! reader) or from geometry, never from the renderer.

use glam::{Mat4, Quat, Vec3};
use satrender::accel::brute::BruteForce;
use satrender::accel::bvh::InstancedBvh;
use satrender::accel::{Accel, InstancedScene, MeshInstance, TriangleMesh};
use satrender::film::{Film, BACKGROUND_DEPTH};
use satrender::ray::Ray;
use satrender::render::{build_accel, AaMode, Backend, RenderSettings, Renderer};
use satrender::scene::{load, LoadOptions, Scene};
use satrender::texture::FilterKind;
use serde_json::Value;

mod common;
#[allow(dead_code)] // Only the scene builder of the corpus is used here.
mod corpus {
    pub mod gltf;
    pub mod png;
}

/// The JSON and BIN chunks of a `.glb` (spec 4.4), read without the renderer's loader.
fn glb_chunks(bytes: &[u8]) -> (Value, &[u8]) {
    let word = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    let json_len = word(12);
    let json = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    let bin_at = 20 + json_len;
    (json, &bytes[bin_at + 8..bin_at + 8 + word(bin_at)])
}

/// The float values of accessor `i` (tightly packed FLOAT data).
fn floats(json: &Value, bin: &[u8], i: usize) -> Vec<f32> {
    let a = &json["accessors"][i];
    let v = &json["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
    let comps = match a["type"].as_str().unwrap() {
        "VEC3" => 3,
        "VEC4" => 4,
        _ => 1,
    };
    let start =
        (v["byteOffset"].as_u64().unwrap_or(0) + a["byteOffset"].as_u64().unwrap_or(0)) as usize;
    let n = a["count"].as_u64().unwrap() as usize * comps;
    (0..n)
        .map(|k| f32::from_le_bytes(bin[start + 4 * k..start + 4 * k + 4].try_into().unwrap()))
        .collect()
}

fn simple_instancing() -> (Vec<u8>, std::path::PathBuf) {
    let path = common::models("features/SimpleInstancing")
        .join("features/SimpleInstancing/glTF-Binary/SimpleInstancing.glb");
    (std::fs::read(&path).unwrap(), path)
}

/// SimpleInstancing: one 12-triangle box drawn 125 times by EXT_mesh_gpu_instancing is
/// stored once; 1,500 triangles are drawn; and every instance sits where the file's
/// TRANSLATION / ROTATION / SCALE put it: a ray from the centre of instance `k`'s box
/// leaves it through its own face at the distance the box's size gives, on every
/// backend.
#[test]
fn simple_instancing_places_125_boxes_where_the_file_says() {
    let (bytes, path) = simple_instancing();
    let (json, bin) = glb_chunks(&bytes);
    let node = &json["nodes"][0];
    let attrs = &node["extensions"]["EXT_mesh_gpu_instancing"]["attributes"];
    let acc = |k: &str| floats(&json, bin, attrs[k].as_u64().unwrap() as usize);
    let (t, r, s) = (acc("TRANSLATION"), acc("ROTATION"), acc("SCALE"));
    let count = t.len() / 3;
    let prim = &json["meshes"][0]["primitives"][0];
    let tris = json["accessors"][prim["indices"].as_u64().unwrap() as usize]["count"]
        .as_u64()
        .unwrap() as usize
        / 3;
    let pos = &json["accessors"][prim["attributes"]["POSITION"].as_u64().unwrap() as usize];
    let lo = Vec3::from_slice(
        &pos["min"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap() as f32)
            .collect::<Vec<_>>(),
    );
    let hi = Vec3::from_slice(
        &pos["max"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap() as f32)
            .collect::<Vec<_>>(),
    );
    assert_eq!((count, tris), (125, 12));

    let scene = load(&path, &LoadOptions::default()).unwrap();
    assert_eq!(scene.triangle_count(), count * tris, "instanced triangles");
    assert_eq!((scene.meshes.len(), scene.stored_triangle_count()), (1, tris));
    assert_eq!(scene.instances.len(), count);

    let dir = Vec3::new(0.3, 0.5, 0.8).normalize();
    let mut backends = vec![Backend::Bvh];
    if cfg!(feature = "embree") {
        backends.push(Backend::Embree);
    }
    for backend in backends {
        let accel = build_accel(&scene, backend).unwrap();
        assert_eq!(accel.stats().triangles, count * tris, "{backend:?}");
        for k in 0..count {
            let q = Quat::from_slice(&r[4 * k..]).normalize();
            let sc = Vec3::from_slice(&s[3 * k..]);
            let m = Mat4::from_scale_rotation_translation(sc, q, Vec3::from_slice(&t[3 * k..]));
            let centre = m.transform_point3((lo + hi) * 0.5);
            // Object-space direction: the exit distance of a box from its centre is
            // min over axes of half-extent / |d_i| (t is the same in both spaces).
            let d_obj = m.inverse().transform_vector3(dir);
            let half = (hi - lo) * 0.5;
            let expected = (half / d_obj.abs()).min_element();
            let hit = accel.intersect(&Ray::new(centre, dir)).expect("a box around the ray");
            assert_eq!(hit.inst_id as usize, k, "{backend:?}: ray from box {k}");
            assert_eq!(hit.geom_id, 0);
            assert!(
                (hit.t - expected).abs() < 1e-4 * expected,
                "{backend:?} {k}: {hit:?} {expected}"
            );
        }
    }
}

/// The default view of SimpleInstancing shows the boxes: the instanced render covers
/// the frame as the expanded one does, pixel for pixel.
#[test]
fn simple_instancing_covers_the_frame_as_its_expansion_does() {
    let (_, path) = simple_instancing();
    let inst = load(&path, &LoadOptions::default()).unwrap();
    let flat = load(&path, &LoadOptions { instancing: false, ..LoadOptions::default() }).unwrap();
    assert_eq!((flat.meshes.len(), flat.triangle_count()), (125, 1500));
    let a = render(&inst, Backend::Bvh, 96, 72);
    let b = render(&flat, Backend::Bvh, 96, 72);
    // Pixels whose surface is geometry, not the (opaque) sky.
    let covered = |f: &Film| f.pixels().filter(|p| p.surface.depth < BACKGROUND_DEPTH).count();
    let share = covered(&a) as f64 / a.pixels().len() as f64;
    eprintln!("SimpleInstancing covers {:.1}% of the default view", 100.0 * share);
    // One box alone (the bug of issue 13) covers a few percent at most; the 125 cover ~25%.
    assert!(share > 0.15, "{share}");
    assert_eq!(covered(&a), covered(&b));
    assert_close(&a, &b, 2e-3);
}

fn render(scene: &Scene, backend: Backend, w: u32, h: u32) -> Film {
    let accel = build_accel(scene, backend).unwrap();
    let cam = satrender::camera::choose::default_camera(scene, w, h);
    let r = Renderer::new(scene, accel.as_ref(), FilterKind::Sat);
    let settings = RenderSettings { aa: AaMode::Off, ..RenderSettings::default() };
    r.render(&cam, &settings, &|_| {}).unwrap().0
}

/// Every pixel of `a` and `b` within `tol` per channel (float noise).
fn assert_close(a: &Film, b: &Film, tol: f32) {
    let worst = a
        .pixels()
        .zip(b.pixels())
        .map(|(p, q)| (p.rgba - q.rgba).abs().max_element())
        .fold(0.0f32, f32::max);
    assert!(worst <= tol, "largest pixel difference {worst}");
}

/// A textured, normal-mapped quad drawn by two nodes sharing its mesh, the second
/// mirrored (negative x scale) and turned: instanced, it must shade like the expanded
/// world-space copies (winding, geometric and shading normals, tangent handedness and
/// footprints through the mirroring transform), on every backend.
#[test]
fn a_mirrored_instance_shades_like_its_expanded_copy() {
    let mut g = corpus::gltf::Gltf::textured_quad();
    g.json["materials"][0]["normalTexture"] = serde_json::json!({"index": 0, "scale": 0.8});
    g.json["scenes"][0]["nodes"] = serde_json::json!([0, 1, 2]);
    g.json["nodes"][0]["translation"] = serde_json::json!([-0.75, 0.1, 0.0]);
    g.json["nodes"][0]["scale"] = serde_json::json!([0.6, 0.6, 0.6]);
    let r = Quat::from_rotation_y(0.5) * Quat::from_rotation_x(-0.3);
    g.json["nodes"].as_array_mut().unwrap().push(serde_json::json!({
        "mesh": 0, "name": "mirrored", "translation": [0.75, -0.1, 0.2],
        "rotation": [r.x, r.y, r.z, r.w], "scale": [-0.6, 0.7, 0.6]
    }));
    let dir = std::env::temp_dir().join(format!("satrender-instancing-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (name, bytes) in g.gltf_files("pair") {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    let path = dir.join("pair.gltf");
    let inst = load(&path, &LoadOptions::default()).unwrap();
    let flat = load(&path, &LoadOptions { instancing: false, ..LoadOptions::default() }).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!((inst.meshes.len(), inst.instances.len()), (1, 2));
    assert!(inst.instances[1].placement.mirrored);
    assert_eq!(flat.meshes.len(), 2);
    let mut backends = vec![Backend::Bvh];
    if cfg!(feature = "embree") {
        backends.push(Backend::Embree);
    }
    for backend in backends {
        let a = render(&inst, backend, 80, 60);
        let b = render(&flat, backend, 80, 60);
        let covered = a.pixels().filter(|p| p.surface.depth < BACKGROUND_DEPTH).count();
        assert!(covered > 800, "{backend:?}: both quads in view ({covered} px)");
        assert_close(&a, &b, 2e-3);
    }
}

/// Deterministic xorshift in [0, 1).
struct Rng(u32);
impl Rng {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 17;
        self.0 ^= self.0 << 5;
        (self.0 >> 8) as f32 / (1u32 << 24) as f32
    }
}

/// Positions and triangles of one mesh.
type MeshData = (Vec<Vec3>, Vec<[u32; 3]>);

/// A closed box (12 triangles) over `[0, 1]^3` and a 16-triangle fan "tent".
fn meshes() -> (MeshData, MeshData) {
    let cube: Vec<Vec3> = (0..8)
        .map(|c| Vec3::new((c & 1) as f32, ((c >> 1) & 1) as f32, ((c >> 2) & 1) as f32))
        .collect();
    let cube_idx = vec![
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    let mut tent = vec![Vec3::new(0.0, 1.0, 0.0)];
    for k in 0..16 {
        let a = k as f32 / 16.0 * std::f32::consts::TAU;
        tent.push(Vec3::new(a.cos(), 0.0, a.sin()));
    }
    let tent_idx = (0..16u32).map(|k| [0, 1 + (k + 1) % 16, 1 + k]).collect();
    ((cube, cube_idx), (tent, tent_idx))
}

/// Embree's two-level scene, the two-level BVH and brute force agree through rotated,
/// non-uniformly scaled and mirrored instances (and one mesh placed directly) on random
/// rays: same (instance, mesh, triangle), same `t` and world normal within float noise,
/// for single rays, packets and 16-ray blocks.
#[test]
fn embree_and_bvh_agree_through_instances() {
    let ((cube, cube_idx), (tent, tent_idx)) = meshes();
    let tm = [
        TriangleMesh { positions: &cube, indices: &cube_idx },
        TriangleMesh { positions: &tent, indices: &tent_idx },
        TriangleMesh { positions: &tent, indices: &tent_idx },
    ];
    let mut rng = Rng(0x9e37_79b9);
    let mut instances = vec![MeshInstance { mesh: 2, transform: Mat4::IDENTITY }];
    for k in 0..40 {
        let s = Vec3::new(0.3 + rng.next(), 0.3 + rng.next(), 0.3 + rng.next());
        let s = if k % 3 == 0 { s * Vec3::new(-1.0, 1.0, 1.0) } else { s };
        let axis = Vec3::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5).normalize();
        let tr = Vec3::new(rng.next() * 8.0, rng.next() * 8.0, rng.next() * 8.0);
        let transform = Mat4::from_scale_rotation_translation(
            s,
            Quat::from_axis_angle(axis, 6.0 * rng.next()),
            tr,
        );
        instances.push(MeshInstance { mesh: (k % 2) as u32, transform });
    }
    let scene = InstancedScene { meshes: &tm, instances: &instances };
    let brute = BruteForce::build_instanced(scene).unwrap();
    let bvh = InstancedBvh::build(scene).unwrap();
    let rays: Vec<Ray> = (0..2000)
        .map(|_| {
            let org = Vec3::new(rng.next() * 14.0 - 3.0, rng.next() * 14.0 - 3.0, -6.0);
            let to = Vec3::new(rng.next() * 9.0, rng.next() * 9.0, rng.next() * 9.0);
            Ray::new(org, to - org)
        })
        .collect();
    #[cfg_attr(not(feature = "embree"), allow(unused_mut))]
    let mut peers: Vec<(&str, Box<dyn Accel>)> = vec![("bvh", Box::new(bvh))];
    #[cfg(feature = "embree")]
    peers.push((
        "embree",
        Box::new(satrender::accel::embree_backend::EmbreeAccel::build_instanced(scene).unwrap()),
    ));
    let reference: Vec<_> = rays.iter().map(|r| brute.intersect(r)).collect();
    let hits = reference.iter().flatten().count();
    assert!(hits > 400, "{hits} of {} rays hit", rays.len());
    let mirrored_hits = reference.iter().flatten().filter(|h| h.inst_id % 3 == 1).count();
    assert!(mirrored_hits > 20, "{mirrored_hits}");
    for (name, accel) in &peers {
        assert_eq!(accel.stats().instances, instances.len(), "{name}");
        let mut packets = vec![None; rays.len()];
        accel.intersect_packets(&rays, &mut packets, 16);
        let mut blocks = vec![satrender::ray::RayBlock::INACTIVE; rays.len().div_ceil(16)];
        for (k, r) in rays.iter().enumerate() {
            blocks[k / 16].set(k % 16, r);
        }
        let mut block_hits = vec![satrender::ray::HitBlock::EMPTY; blocks.len()];
        accel.intersect_blocks(&blocks, &mut block_hits);
        let mut edge_ties = 0;
        for (k, (r, want)) in rays.iter().zip(&reference).enumerate() {
            let got = accel.intersect(r);
            assert_eq!(packets[k], got, "{name}: ray {k} packet vs single");
            assert_eq!(block_hits[k / 16].get(k % 16), got, "{name}: ray {k} block vs single");
            assert_eq!(accel.occluded(r), want.is_some(), "{name}: ray {k} occlusion");
            match (got, want) {
                (Some(a), Some(b)) => {
                    assert!((a.t - b.t).abs() <= 1e-4 * b.t, "{name} ray {k}: {a:?} vs {b:?}");
                    if (a.inst_id, a.prim_id) != (b.inst_id, b.prim_id) {
                        // Only a ray through a shared edge may pick the other triangle.
                        let edge = b.u.min(b.v).min(1.0 - b.u - b.v) < 1e-4;
                        assert!(edge && a.inst_id == b.inst_id, "{name} ray {k}: {a:?} vs {b:?}");
                        edge_ties += 1;
                        continue;
                    }
                    assert_eq!(a.geom_id, b.geom_id);
                    let tol = 1e-4 * b.ng.length();
                    assert!((a.ng - b.ng).length() <= tol, "{name} ray {k}: {a:?} vs {b:?}");
                    assert!((a.u - b.u).abs() < 1e-4 && (a.v - b.v).abs() < 1e-4);
                }
                (None, None) => {}
                _ => panic!("{name}: ray {k}: {got:?} vs {want:?}"),
            }
        }
        assert!(edge_ties < 5, "{name}: {edge_ties} edge ties");
    }
}
