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
        "0,0,5000,10",
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("crop"));
    assert!(files_in(dir.path()).is_empty());
}
