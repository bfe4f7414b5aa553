//! Animation, skins and morph targets on the Khronos feature models, checked against
//! values computed here straight from each file's JSON and binary data (a small
//! independent reader below), not from the renderer's loader.

use glam::{Mat4, Quat, Vec3};
use satrender::scene::{self, LoadOptions, Scene};
use serde_json::Value;
use std::path::{Path, PathBuf};

mod common;

fn features() -> PathBuf {
    common::models("features/SimpleMorph").join("features")
}

/// A glTF file read by hand: JSON plus its buffers (GLB BIN chunk or .bin files).
struct Raw {
    json: Value,
    buffers: Vec<Vec<u8>>,
}

impl Raw {
    fn open(path: &Path) -> Raw {
        let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let (json, bin) = if bytes.starts_with(b"glTF") {
            let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap());
            let jl = u32_at(12) as usize;
            let json: Value = serde_json::from_slice(&bytes[20..20 + jl]).unwrap();
            let bl = u32_at(20 + jl) as usize;
            (json, Some(bytes[28 + jl..28 + jl + bl].to_vec()))
        } else {
            (serde_json::from_slice(&bytes).unwrap(), None)
        };
        let dir = path.parent().unwrap();
        let buffers = json["buffers"]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| match b["uri"].as_str() {
                Some(uri) => std::fs::read(dir.join(uri)).unwrap(),
                None => bin.clone().unwrap(),
            })
            .collect();
        Raw { json, buffers }
    }

    /// Float accessor `i` (tightly packed or strided, no sparse) as rows of components.
    fn floats(&self, i: usize) -> Vec<Vec<f32>> {
        let a = &self.json["accessors"][i];
        assert_eq!(a["componentType"], 5126, "test reader handles float accessors only");
        assert!(a.get("sparse").is_none());
        let n = match a["type"].as_str().unwrap() {
            "SCALAR" => 1,
            "VEC2" => 2,
            "VEC3" => 3,
            "VEC4" => 4,
            "MAT4" => 16,
            t => panic!("type {t}"),
        };
        let view = &self.json["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
        let buf = &self.buffers[view["buffer"].as_u64().unwrap() as usize];
        let start =
            view["byteOffset"].as_u64().unwrap_or(0) + a["byteOffset"].as_u64().unwrap_or(0);
        let stride = view["byteStride"].as_u64().unwrap_or(4 * n as u64);
        (0..a["count"].as_u64().unwrap())
            .map(|k| {
                (0..n)
                    .map(|c| {
                        let at = (start + k * stride) as usize + 4 * c;
                        f32::from_le_bytes(buf[at..at + 4].try_into().unwrap())
                    })
                    .collect()
            })
            .collect()
    }

    /// Unsigned-integer accessor `i` as rows (JOINTS).
    fn uints(&self, i: usize) -> Vec<Vec<u32>> {
        let a = &self.json["accessors"][i];
        let (size, n) = (
            match a["componentType"].as_u64().unwrap() {
                5121 => 1,
                5123 => 2,
                c => panic!("{c}"),
            },
            4,
        );
        let view = &self.json["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
        let buf = &self.buffers[view["buffer"].as_u64().unwrap() as usize];
        let start =
            view["byteOffset"].as_u64().unwrap_or(0) + a["byteOffset"].as_u64().unwrap_or(0);
        let stride = view["byteStride"].as_u64().unwrap_or(size * n as u64);
        (0..a["count"].as_u64().unwrap())
            .map(|k| {
                (0..n)
                    .map(|c| {
                        let at = (start + k * stride) as usize + size as usize * c;
                        if size == 1 {
                            buf[at] as u32
                        } else {
                            u16::from_le_bytes([buf[at], buf[at + 1]]) as u32
                        }
                    })
                    .collect()
            })
            .collect()
    }

    fn node_local(&self, node: usize, trs: Option<(Vec3, Quat, Vec3)>) -> Mat4 {
        let n = &self.json["nodes"][node];
        if let Some((t, r, s)) = trs {
            return Mat4::from_scale_rotation_translation(s, r, t);
        }
        if let Some(m) = n["matrix"].as_array() {
            let v: Vec<f32> = m.iter().map(|x| x.as_f64().unwrap() as f32).collect();
            return Mat4::from_cols_slice(&v);
        }
        let arr = |k: &str, d: &[f32]| -> Vec<f32> {
            n[k].as_array()
                .map_or(d.to_vec(), |a| a.iter().map(|x| x.as_f64().unwrap() as f32).collect())
        };
        let t = arr("translation", &[0.0; 3]);
        let r = arr("rotation", &[0.0, 0.0, 0.0, 1.0]);
        let s = arr("scale", &[1.0; 3]);
        Mat4::from_scale_rotation_translation(
            Vec3::from_slice(&s),
            Quat::from_slice(&r),
            Vec3::from_slice(&t),
        )
    }

    /// World matrix of `node`, with `override_` replacing one node's TRS.
    fn world(&self, node: usize, override_: Option<(usize, (Vec3, Quat, Vec3))>) -> Mat4 {
        let nodes = self.json["nodes"].as_array().unwrap();
        let parent = nodes.iter().position(|p| {
            p["children"]
                .as_array()
                .is_some_and(|c| c.iter().any(|x| x.as_u64() == Some(node as u64)))
        });
        let local = self.node_local(node, override_.filter(|o| o.0 == node).map(|o| o.1));
        match parent {
            Some(p) => self.world(p, override_) * local,
            None => local,
        }
    }
}

fn load(path: &Path, time: f32, animation: Option<&str>) -> Scene {
    let options =
        LoadOptions { time, animation: animation.map(str::to_owned), ..LoadOptions::default() };
    scene::load(path, &options).unwrap_or_else(|e| panic!("{e}"))
}

/// Every expected point is within `tol` of some mesh vertex, and the counts agree.
fn assert_same_points(got: &[Vec3], want: &[Vec3], tol: f32) {
    assert_eq!(got.len(), want.len());
    for w in want {
        let d = got.iter().map(|g| g.distance(*w)).fold(f32::INFINITY, f32::min);
        assert!(d <= tol, "expected vertex {w} not found (nearest at {d})");
    }
}

#[test]
fn simple_morph_uses_the_mesh_default_weights_without_animation() {
    let path = features().join("SimpleMorph/glTF/SimpleMorph.gltf");
    let raw = Raw::open(&path);
    let prim = &raw.json["meshes"][0]["primitives"][0];
    let weights: Vec<f32> = raw.json["meshes"][0]["weights"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_f64().unwrap() as f32)
        .collect();
    assert_eq!(weights, vec![0.5, 0.5]);
    let base = raw.floats(prim["attributes"]["POSITION"].as_u64().unwrap() as usize);
    let targets: Vec<Vec<Vec<f32>>> = prim["targets"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| raw.floats(t["POSITION"].as_u64().unwrap() as usize))
        .collect();
    let morphed = |w: &[f32]| -> Vec<Vec3> {
        (0..base.len())
            .map(|v| {
                let mut p = Vec3::from_slice(&base[v]);
                for (t, wt) in targets.iter().zip(w) {
                    p += *wt * Vec3::from_slice(&t[v]);
                }
                p
            })
            .collect()
    };
    let s = load(&path, 0.0, Some("none"));
    assert_eq!(s.animation, None);
    assert_same_points(&s.meshes[0].positions, &morphed(&weights), 1e-6);
    // The top vertex moves from (0.5, 0.5) to (0.5, 1.5) at weights [0.5, 0.5].
    assert!(s.meshes[0].positions.iter().any(|p| p.distance(Vec3::new(0.5, 1.5, 0.0)) < 1e-6));

    // Animated weights: LINEAR between the keyframes around t = 1.5 s.
    let sampler = &raw.json["animations"][0]["samplers"][0];
    let times: Vec<f32> =
        raw.floats(sampler["input"].as_u64().unwrap() as usize).iter().map(|r| r[0]).collect();
    let out: Vec<f32> =
        raw.floats(sampler["output"].as_u64().unwrap() as usize).iter().map(|r| r[0]).collect();
    let k = times.iter().rposition(|&t| t <= 1.5).unwrap();
    let f = (1.5 - times[k]) / (times[k + 1] - times[k]);
    let w: Vec<f32> =
        (0..2).map(|i| out[2 * k + i] + f * (out[2 * (k + 1) + i] - out[2 * k + i])).collect();
    let s = load(&path, 1.5, None);
    assert_eq!(s.animation, Some(0));
    assert_same_points(&s.meshes[0].positions, &morphed(&w), 1e-6);
}

#[test]
fn box_animated_translation_at_1_5_s_equals_the_sampled_channel() {
    let path = features().join("BoxAnimated/glTF-Binary/BoxAnimated.glb");
    let raw = Raw::open(&path);
    let anim = &raw.json["animations"][0];
    let channel = anim["channels"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["target"]["path"] == "translation")
        .unwrap();
    let node = channel["target"]["node"].as_u64().unwrap() as usize;
    let sampler = &anim["samplers"][channel["sampler"].as_u64().unwrap() as usize];
    assert_eq!(sampler["interpolation"], "LINEAR");
    let times: Vec<f32> =
        raw.floats(sampler["input"].as_u64().unwrap() as usize).iter().map(|r| r[0]).collect();
    let values = raw.floats(sampler["output"].as_u64().unwrap() as usize);
    let t = 1.5;
    let k = times.iter().rposition(|&x| x <= t).unwrap();
    let f = (t - times[k]) / (times[k + 1] - times[k]);
    let want = Vec3::from_slice(&values[k]).lerp(Vec3::from_slice(&values[k + 1]), f);
    assert!(want.y > 0.0, "the box is lifted at 1.5 s: {want}");

    // The animated node's subtree is the inner box, centred on its node origin (its
    // accessor min = -max): the world bounds' centre is the node's world translation.
    let s = load(&path, t, None);
    let inner = s.meshes.iter().find(|m| m.name.contains("inner_box")).unwrap();
    let (lo, hi) = inner
        .positions
        .iter()
        .fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), p| {
            (lo.min(*p), hi.max(*p))
        });
    let centre = (lo + hi) * 0.5;
    let world_origin =
        raw.world(node, Some((node, (want, Quat::from_slice(&[0.0, 0.0, 0.0, 1.0]), Vec3::ONE))));
    // The node's own rotation is the identity quaternion written as (-0,-0,-0,-1).
    assert!(centre.distance(world_origin.w_axis.truncate()) < 1e-5, "{centre} vs {want}");
    assert!(centre.distance(want) < 1e-5, "{centre} vs {want}");
}

#[test]
fn rigged_simple_skinned_vertices_at_a_keyframe() {
    let path = features().join("RiggedSimple/glTF-Binary/RiggedSimple.glb");
    let raw = Raw::open(&path);
    let anim = &raw.json["animations"][0];
    let skin = &raw.json["skins"][0];
    let joints: Vec<usize> =
        skin["joints"].as_array().unwrap().iter().map(|j| j.as_u64().unwrap() as usize).collect();
    let ibm = raw.floats(skin["inverseBindMatrices"].as_u64().unwrap() as usize);
    // Keyframe 25 of the animated bone: translation, rotation and scale are exact
    // keyframe values there (no interpolation).
    let key = 25;
    let mut trs = (Vec3::ZERO, Quat::IDENTITY, Vec3::ONE);
    let mut node = usize::MAX;
    let mut time = 0.0;
    for c in anim["channels"].as_array().unwrap() {
        let s = &anim["samplers"][c["sampler"].as_u64().unwrap() as usize];
        node = c["target"]["node"].as_u64().unwrap() as usize;
        time = raw.floats(s["input"].as_u64().unwrap() as usize)[key][0];
        let v = &raw.floats(s["output"].as_u64().unwrap() as usize)[key];
        match c["target"]["path"].as_str().unwrap() {
            "translation" => trs.0 = Vec3::from_slice(v),
            "rotation" => trs.1 = Quat::from_slice(v).normalize(),
            "scale" => trs.2 = Vec3::from_slice(v),
            p => panic!("{p}"),
        }
    }
    let joint_matrix: Vec<Mat4> = joints
        .iter()
        .zip(&ibm)
        .map(|(&j, m)| raw.world(j, Some((node, trs))) * Mat4::from_cols_slice(m))
        .collect();
    let prim = &raw.json["meshes"][0]["primitives"][0];
    let pos = raw.floats(prim["attributes"]["POSITION"].as_u64().unwrap() as usize);
    let jts = raw.uints(prim["attributes"]["JOINTS_0"].as_u64().unwrap() as usize);
    let wts = raw.floats(prim["attributes"]["WEIGHTS_0"].as_u64().unwrap() as usize);
    let want: Vec<Vec3> = (0..pos.len())
        .map(|v| {
            let m = (0..4)
                .fold(Mat4::ZERO, |acc, i| acc + joint_matrix[jts[v][i] as usize] * wts[v][i]);
            m.transform_point3(Vec3::from_slice(&pos[v]))
        })
        .collect();
    let s = load(&path, time, None);
    let got = &s.meshes[0].positions;
    // The pose differs from the bind pose somewhere (the bone bends the cylinder).
    let bind: Vec<Vec3> = {
        let rest = load(&path, 0.0, Some("none"));
        rest.meshes[0].positions.clone()
    };
    assert!(got.iter().zip(&bind).any(|(a, b)| a.distance(*b) > 0.05));
    assert_same_points(got, &want, 2e-4);
}
