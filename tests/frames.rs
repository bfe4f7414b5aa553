//! `render --frames`: what does not change between frames is reused (issue 13), and a
//! reused frame is bit-identical to the same frame rendered on its own (`--frame N`).

use base64::Engine;
use exr::prelude::*;
use serde_json::json;
use std::path::Path;
use std::process::{Command, Output};

fn satrender(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_satrender")).args(args).output().expect("run satrender")
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// A unit cube drawn by two nodes (so it is one mesh traced through two instances);
/// node 0 slides 1.5 along +x over one second (LINEAR), node 1 stands still; a camera
/// looks at both.
fn two_cubes_one_moving() -> String {
    let mut bin = Vec::new();
    let corners: Vec<f32> = (0..8)
        .flat_map(|i| [(i & 1) as f32 - 0.5, ((i >> 1) & 1) as f32 - 0.5, (i >> 2) as f32 - 0.5])
        .collect();
    // Two counter-clockwise (outward) triangles per face.
    let quads: [[u16; 4]; 6] =
        [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    let indices: Vec<u16> =
        quads.iter().flat_map(|q| [q[0], q[1], q[2], q[0], q[2], q[3]]).collect();
    let times = [0.0f32, 1.0];
    let moves = [0.0f32, 0.0, 0.0, 1.5, 0.0, 0.0];
    let mut views = Vec::new();
    let mut put = |bytes: Vec<u8>| {
        views.push(json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": bytes.len()}));
        bin.extend(bytes);
        while bin.len() % 4 != 0 {
            bin.push(0);
        }
    };
    put(corners.iter().flat_map(|v| v.to_le_bytes()).collect());
    put(indices.iter().flat_map(|v| v.to_le_bytes()).collect());
    put(times.iter().flat_map(|v| v.to_le_bytes()).collect());
    put(moves.iter().flat_map(|v| v.to_le_bytes()).collect());
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&bin)
    );
    json!({
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": bin.len(), "uri": uri}],
        "bufferViews": views,
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3",
             "min": [-0.5, -0.5, -0.5], "max": [0.5, 0.5, 0.5]},
            {"bufferView": 1, "componentType": 5123, "count": 36, "type": "SCALAR"},
            {"bufferView": 2, "componentType": 5126, "count": 2, "type": "SCALAR",
             "min": [0.0], "max": [1.0]},
            {"bufferView": 3, "componentType": 5126, "count": 2, "type": "VEC3"}
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}],
        "nodes": [
            {"mesh": 0, "translation": [-1.5, 0.0, 0.0]},
            {"mesh": 0, "translation": [1.5, 0.3, -0.5]},
            {"camera": 0, "translation": [0.0, 0.8, 6.0]}
        ],
        "animations": [{
            "samplers": [{"input": 2, "output": 3, "interpolation": "LINEAR"}],
            "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}]
        }],
        "scenes": [{"nodes": [0, 1, 2]}],
        "scene": 0
    })
    .to_string()
}

type ExrImage = Image<Layer<AnyChannels<FlatSamples>>>;

fn read_exr(path: &Path) -> ExrImage {
    satrender::film::exr::read_all(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Every channel's samples as bit patterns, by channel name.
fn channel_bits(img: &ExrImage) -> Vec<(String, Vec<u32>)> {
    img.layer_data
        .channel_data
        .list
        .iter()
        .map(|c| {
            let bits = match &c.sample_data {
                FlatSamples::F16(v) => v.iter().map(|x| u32::from(x.to_bits())).collect(),
                FlatSamples::F32(v) => v.iter().map(|x| x.to_bits()).collect(),
                FlatSamples::U32(v) => v.clone(),
            };
            (c.name.to_string(), bits)
        })
        .collect()
}

fn backends() -> Vec<&'static str> {
    if cfg!(feature = "embree") {
        vec!["bvh", "embree"]
    } else {
        vec!["bvh"]
    }
}

#[test]
fn moved_instances_reuse_the_meshes_and_match_single_frame_renders_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let scene = dir.path().join("cubes.gltf");
    std::fs::write(&scene, two_cubes_one_moving()).unwrap_or_else(|e| panic!("{e}"));
    for backend in backends() {
        let seq = dir.path().join(format!("{backend}.exr"));
        let size = ["--width", "64", "--height", "48", "--aov", "N,Z", "--backend", backend];
        let mut args = vec!["render", s(&scene), "-o", s(&seq), "--frames", "0..2", "--fps", "4"];
        args.extend_from_slice(&size);
        args.push("-v");
        let out = satrender(&args);
        let log = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{backend}: {log}");
        // Frames 1 and 2 move node 0's instance only: the mesh's structure is kept.
        assert_eq!(log.matches("top level rebuilt (instances moved)").count(), 2, "{log}");
        let mut frames = Vec::new();
        for f in 0..=2u32 {
            let single = dir.path().join(format!("{backend}-single-{f}.exr"));
            let n = f.to_string();
            let mut args =
                vec!["render", s(&scene), "-o", s(&single), "--frame", &n, "--fps", "4", "-q"];
            args.extend_from_slice(&size);
            let out = satrender(&args);
            assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
            let reused = read_exr(&dir.path().join(format!("{backend}.{f:04}.exr")));
            let fresh = read_exr(&single);
            let (a, b) = (channel_bits(&reused), channel_bits(&fresh));
            assert_eq!(a.len(), b.len());
            for ((name, x), (_, y)) in a.iter().zip(&b) {
                let differ = x.iter().zip(y).filter(|(p, q)| p != q).count();
                assert_eq!(
                    differ, 0,
                    "{backend} frame {f} channel {name}: {differ} samples differ"
                );
            }
            frames.push(a);
        }
        // The animation is there: the moving cube changes the image.
        let beauty = |k: usize| &frames[k].iter().find(|(n, _)| n == "R").expect("R").1;
        let changed = beauty(0).iter().zip(beauty(2)).filter(|(p, q)| p != q).count();
        assert!(changed > 50, "{backend}: frames 0 and 2 differ in only {changed} samples");
    }
}

#[test]
fn unchanged_geometry_reuses_the_whole_accelerator() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let scene = dir.path().join("cubes.gltf");
    std::fs::write(&scene, two_cubes_one_moving()).unwrap_or_else(|e| panic!("{e}"));
    let seq = dir.path().join("still.exr");
    let args = [
        "render",
        s(&scene),
        "-o",
        s(&seq),
        "--frames",
        "3..5",
        "--animation",
        "none",
        "--width",
        "32",
        "--height",
        "24",
        "--backend",
        "bvh",
        "-v",
    ];
    let out = satrender(&args);
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{log}");
    assert_eq!(
        log.matches("reused from the previous frame (geometry unchanged)").count(),
        2,
        "{log}"
    );
    assert_eq!(log.matches("bvh built in").count(), 1, "{log}");
}
