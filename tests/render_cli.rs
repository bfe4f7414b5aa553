//! `satrender render` end to end: the built-in scene, EXR channels, sizes and data
//! window, PNG preview, and failures (loader errors, bad output paths) that must
//! give a message, a non-zero exit and no output file.

use exr::prelude::*;
use std::path::Path;
use std::process::{Command, Output};

fn satrender(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_satrender")).args(args).output().expect("run satrender")
}

fn read_exr(path: &Path) -> Image<Layers<AnyChannels<FlatSamples>>> {
    read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .from_file(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn names(img: &Image<Layers<AnyChannels<FlatSamples>>>) -> Vec<String> {
    img.layer_data[0].channel_data.list.iter().map(|c| c.name.to_string()).collect()
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn default_scene_renders_to_exr_with_aovs_and_preview() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("default.exr");
    let png = dir.path().join("default.png");
    let o = satrender(&[
        "render",
        "-o",
        out.to_str().unwrap(),
        "--width",
        "80",
        "--height",
        "45",
        "--aov",
        "all",
        "--preview",
        png.to_str().unwrap(),
        "--spp",
        "2",
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(stderr.contains("bundles/s") && stderr.contains("rays/s"), "closing line: {stderr}");
    let img = read_exr(&out);
    let mut expected = vec![
        "A",
        "Albedo.B",
        "Albedo.G",
        "Albedo.R",
        "B",
        "G",
        "N.X",
        "N.Y",
        "N.Z",
        "R",
        "Z",
        "aa.samples",
        "bundle.case",
        "footprint.size",
        "uv.U",
        "uv.V",
    ];
    expected.sort();
    assert_eq!(names(&img), expected);
    let layer = &img.layer_data[0];
    assert_eq!(layer.size, Vec2(80, 45));
    assert_eq!(img.attributes.display_window.size, Vec2(80, 45));
    assert_eq!(
        layer.attributes.software_name.as_ref().map(|t| t.to_string()).as_deref(),
        Some(concat!("satrender ", env!("CARGO_PKG_VERSION")))
    );
    assert!(layer.attributes.world_to_camera.is_some());
    assert!(matches!(
        layer.attributes.other.get(&Text::from("satrender.spp")),
        Some(AttributeValue::I32(2))
    ));
    // Something was hit, and the sky is there too (opaque: colour is premultiplied).
    let a = layer.channel_data.list.iter().find(|c| c.name == *"A").unwrap();
    assert!(a.sample_data.values_as_f32().all(|a| a == 1.0));
    let z = layer.channel_data.list.iter().find(|c| c.name == *"Z").unwrap();
    let z: Vec<f32> = z.sample_data.values_as_f32().collect();
    let covered = z.iter().filter(|&&z| z < f32::MAX).count();
    assert!(covered > 80 * 45 / 4 && covered < 80 * 45, "{covered}");
    let preview = image::open(&png).unwrap();
    assert_eq!((preview.width(), preview.height()), (80, 45));
    assert_eq!(files_in(dir.path()), ["default.exr", "default.png"]);
}

#[test]
fn crop_sets_the_data_window_and_half_stores_f16() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("crop.exr");
    let o = satrender(&[
        "render",
        "-o",
        out.to_str().unwrap(),
        "--width",
        "64",
        "--height",
        "48",
        "--crop",
        "10,5,40,29",
        "--half",
        "--aov",
        "Z",
        "-q",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.stderr.is_empty(), "quiet: {}", String::from_utf8_lossy(&o.stderr));
    let img = read_exr(&out);
    let layer = &img.layer_data[0];
    assert_eq!(layer.attributes.layer_position, Vec2(10, 5));
    assert_eq!(layer.size, Vec2(30, 24));
    assert_eq!(img.attributes.display_window.size, Vec2(64, 48));
    assert_eq!(names(&img), ["A", "B", "G", "R", "Z"]);
    for c in &layer.channel_data.list {
        let is_half = matches!(c.sample_data, FlatSamples::F16(_));
        assert_eq!(is_half, c.name != *"Z", "{}", c.name);
    }
}

#[test]
fn loader_errors_give_a_message_nonzero_exit_and_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("broken.glb");
    std::fs::write(&bad, b"glTF\x02\x00\x00\x00garbage that is not a glb").unwrap();
    let out = dir.path().join("out.exr");
    let png = dir.path().join("out.png");
    let o = satrender(&[
        "render",
        bad.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--preview",
        png.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(stderr.contains("error") && stderr.contains("broken.glb"), "{stderr}");
    assert_eq!(files_in(dir.path()), ["broken.glb"]);

    let missing = dir.path().join("missing.gltf");
    let o = satrender(&["render", missing.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing.gltf"));
    assert!(!out.exists());
}

#[test]
fn bad_output_path_fails_before_rendering() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("no/such/dir/out.exr");
    let o = satrender(&["render", "-o", out.to_str().unwrap()]);
    assert!(!o.status.success());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("output") && stderr.contains("no/such/dir"), "{stderr}");
    let o = satrender(&[
        "render",
        "-o",
        dir.path().join("x.exr").to_str().unwrap(),
        "--crop",
        "5000,0,5010,10",
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("crop"));
    assert!(files_in(dir.path()).is_empty());
}

fn stderr_of(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A glTF with one triangle in the z = 0 plane, `extra` JSON members merged at the top
/// level, written as `name` into `dir` (embedded buffer).
fn triangle_gltf(dir: &Path, name: &str, extra: serde_json::Value) -> std::path::PathBuf {
    use base64::Engine;
    let mut bin = Vec::new();
    for v in [[-1.0f32, -1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, 0.0]] {
        for c in v {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    let data = base64::engine::general_purpose::STANDARD.encode(&bin);
    let mut json = serde_json::json!({
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": 36, "uri": format!("data:application/octet-stream;base64,{data}")}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                        "min": [-1.0, -1.0, 0.0], "max": [1.0, 1.0, 0.0]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
        "scene": 0
    });
    if let (Some(j), Some(e)) = (json.as_object_mut(), extra.as_object()) {
        for (k, v) in e {
            j.insert(k.clone(), v.clone());
        }
    }
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_vec(&json).unwrap()).unwrap();
    path
}

#[test]
fn an_os_error_is_printed_once() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.exr");
    let o = satrender(&["render", "/no/such/scene.glb", "-o", out.to_str().unwrap()]);
    let err = stderr_of(&o);
    assert!(!o.status.success());
    assert_eq!(err.matches("os error 2").count(), 1, "{err}");
}

#[test]
fn preview_on_the_output_path_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a.exr");
    let same = dir.path().join(".").join("a.exr");
    let o = satrender(&[
        "render",
        "-o",
        out.to_str().unwrap(),
        "--preview",
        same.to_str().unwrap(),
        "--width",
        "8",
    ]);
    let err = stderr_of(&o);
    assert!(!o.status.success(), "{err}");
    assert!(err.contains("same file"), "{err}");
    assert!(files_in(dir.path()).is_empty());
}

#[test]
fn crop_partly_outside_is_clipped_with_a_warning_and_diff_says_what_it_compares() {
    let dir = tempfile::tempdir().unwrap();
    let crop = dir.path().join("crop.exr");
    let full = dir.path().join("full.exr");
    let size = ["--width", "40", "--height", "30"];
    let mut args = vec!["render", "-o", crop.to_str().unwrap(), "--crop", "30,20,60,50"];
    args.extend(size);
    let o = satrender(&args);
    let err = stderr_of(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("reaches outside") && err.contains("30,20,40,30"), "{err}");
    let img = read_exr(&crop);
    assert_eq!(img.layer_data[0].attributes.layer_position, Vec2(30, 20));
    assert_eq!(img.layer_data[0].size, Vec2(10, 10));
    // Entirely outside: refused.
    let mut args = vec!["render", "-o", full.to_str().unwrap(), "--crop", "50,0,60,10"];
    args.extend(size);
    let o = satrender(&args);
    assert!(!o.status.success() && stderr_of(&o).contains("outside"), "{}", stderr_of(&o));
    // diff full vs crop warns that the crop's missing pixels count as transparent black.
    let mut args = vec!["render", "-o", full.to_str().unwrap()];
    args.extend(size);
    assert!(satrender(&args).status.success());
    let o = satrender(&["diff", full.to_str().unwrap(), crop.to_str().unwrap()]);
    let err = stderr_of(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("stores 100 of its 40x30 pixels") && err.contains("transparent black"),
        "{err}"
    );
    let o = satrender(&["diff", full.to_str().unwrap(), full.to_str().unwrap()]);
    assert!(!stderr_of(&o).contains("warning"), "{}", stderr_of(&o));
}

#[test]
fn an_empty_scene_renders_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("empty.gltf");
    std::fs::write(&scene, br#"{"asset":{"version":"2.0"},"scenes":[{"nodes":[]}],"scene":0}"#)
        .unwrap();
    let out = dir.path().join("e.exr");
    let o = satrender(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--width",
        "8",
    ]);
    let err = stderr_of(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("no triangles"), "{err}");
}

#[test]
fn info_says_which_camera_and_lights_render_uses() {
    let dir = tempfile::tempdir().unwrap();
    let scene = triangle_gltf(dir.path(), "t.gltf", serde_json::json!({}));
    let o = satrender(&["info", scene.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr_of(&o));
    assert!(text.contains("default sun and sky"), "{text}");
    assert!(text.contains("default view") && text.contains("the file has no camera"), "{text}");
    let o = satrender(&["info", scene.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["default_lights"], true);
    assert_eq!(v["render_camera"]["from_file"], false);
    // With a light, the default rig is not used.
    let lit = triangle_gltf(
        dir.path(),
        "lit.gltf",
        serde_json::json!({
            "extensionsUsed": ["KHR_lights_punctual"],
            "extensions": {"KHR_lights_punctual": {"lights": [{"type": "directional"}]}},
            "nodes": [{"mesh": 0}, {"extensions": {"KHR_lights_punctual": {"light": 0}}}],
            "scenes": [{"nodes": [0, 1]}]
        }),
    );
    let o = satrender(&["info", lit.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["default_lights"], false, "{}", stderr_of(&o));
}

#[test]
fn uris_stay_inside_the_scene_folder_unless_allowed() {
    let dir = tempfile::tempdir().unwrap();
    let sub = dir.path().join("scene");
    std::fs::create_dir(&sub).unwrap();
    std::fs::write(dir.path().join("outside.bin"), [0u8; 4]).unwrap();
    let scene = triangle_gltf(
        &sub,
        "s.gltf",
        serde_json::json!({"buffers": [
            {"byteLength": 36, "uri": "data:application/octet-stream;base64,AACAvwAAgL8AAAAAAACAPwAAgL8AAAAAAAAAAAAAgD8AAAAA"},
            {"byteLength": 4, "uri": "../outside.bin"}
        ]}),
    );
    let o = satrender(&["info", scene.to_str().unwrap()]);
    let err = stderr_of(&o);
    assert!(!o.status.success(), "{err}");
    assert!(err.contains("buffers[1].uri") && err.contains("outside the scene's folder"), "{err}");
    assert!(err.contains("--allow-outside-uris"), "{err}");
    let o = satrender(&["info", scene.to_str().unwrap(), "--allow-outside-uris"]);
    assert!(o.status.success(), "{}", stderr_of(&o));
}

#[test]
fn a_too_wide_yfov_is_clamped_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let scene = triangle_gltf(
        dir.path(),
        "wide.gltf",
        serde_json::json!({
            "cameras": [{"type": "perspective", "perspective": {"yfov": 3.12, "znear": 0.01}}],
            "nodes": [{"mesh": 0}, {"camera": 0, "translation": [0.0, 0.0, 2.0]}],
            "scenes": [{"nodes": [0, 1]}]
        }),
    );
    let out = dir.path().join("w.exr");
    let o = satrender(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--width",
        "8",
    ]);
    let err = stderr_of(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("yfov 3.12") && err.contains("using 3.1"), "{err}");
}

#[test]
fn camera_flags_aim_and_pick() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c.exr");
    let o = out.to_str().unwrap();
    let run = |extra: &[&str]| {
        let mut args = vec!["render", "-o", o, "--width", "16", "--height", "16"];
        args.extend(extra);
        satrender(&args)
    };
    for ok in [
        &["--orbit", "0,90"][..],
        &["--orbit", "-30,20,12", "--fov", "30"],
        &["--look-from", "3,-2,4", "--look-at", "0,0,0", "--up", "0,1,0"],
        &["--scene", "0"],
    ] {
        let r = run(ok);
        assert!(r.status.success(), "{ok:?}: {}", stderr_of(&r));
    }
    for (bad, says) in [
        (&["--look-from", "1,2,3"][..], "--look-at"),
        (&["--look-from", "1,1,1", "--look-at", "1,1,1"], "same point"),
        (&["--orbit", "10"], "AZIMUTH,ELEVATION"),
        (&["--orbit", "10,10", "--camera", "0"], "cannot be used with"),
        (&["--scene", "7"], "scene"),
        (&["--fov", "190"], "--fov"),
    ] {
        let r = run(bad);
        assert!(!r.status.success(), "{bad:?} accepted");
        assert!(stderr_of(&r).contains(says), "{bad:?}: {}", stderr_of(&r));
    }
}
