//! Image metrics and EXR beauty reading, against hand-computed values.

use exr::prelude::*;
use satrender::metrics::compare::{CompareOptions, REL_MSE_EPSILON};
use satrender::metrics::heatmap::{heatmap_rgb8, write_heatmap, HeatmapKind};
use satrender::metrics::{compare, read_beauty, LinearImage, MetricsError};
use std::path::Path;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

/// Writes an f32 EXR whose data window of `size` starts at `origin` inside a display
/// window of `display` size at (0, 0).
fn write_exr(
    path: &Path,
    display: (usize, usize),
    origin: (i32, i32),
    size: (usize, usize),
    channels: &[(&str, Vec<f32>)],
) {
    let list: SmallVec<[AnyChannel<FlatSamples>; 4]> =
        channels.iter().map(|(n, v)| AnyChannel::new(*n, FlatSamples::F32(v.clone()))).collect();
    let attrs =
        LayerAttributes { layer_position: Vec2(origin.0, origin.1), ..LayerAttributes::default() };
    let layer =
        Layer::new(Vec2(size.0, size.1), attrs, Encoding::UNCOMPRESSED, AnyChannels::sort(list));
    let mut image = Image::from_layer(layer);
    image.attributes.display_window = IntegerBounds::new(Vec2(0, 0), Vec2(display.0, display.1));
    image.write().to_file(path).expect("write test EXR");
}

fn constant_rgb(path: &Path, w: usize, h: usize, v: [f32; 3]) {
    let n = w * h;
    write_exr(
        path,
        (w, h),
        (0, 0),
        (w, h),
        &[("R", vec![v[0]; n]), ("G", vec![v[1]; n]), ("B", vec![v[2]; n])],
    );
}

#[test]
fn constant_images_give_hand_computed_rmse_psnr_relmse() {
    let r = LinearImage::constant("ref", 8, 6, [0.25, 0.25, 0.25, 1.0]);
    let t = LinearImage::constant("test", 8, 6, [0.5, 0.5, 0.5, 1.0]);
    let m = compare(&r, &t, &CompareOptions::default()).unwrap().metrics;
    // Every sample differs by 0.25: MSE 0.0625, RMSE 0.25, PSNR = 20 log10(4) dB.
    assert!(close(m.mse, 0.0625, 1e-12), "{m:?}");
    assert!(close(m.rmse, 0.25, 1e-12));
    assert!(close(m.psnr_db, 12.041_199_826_559_248, 1e-12), "{}", m.psnr_db);
    // relMSE = 0.0625 / (0.25^2 + 0.01), relative to the reference's value.
    assert!(close(m.rel_mse, 0.0625 / (0.0625 + REL_MSE_EPSILON), 1e-12));
    assert!(close(m.max_abs_error, 0.25, 1e-12));
    assert_eq!(m.alpha_rmse, Some(0.0));
    // A uniform brightness change is visible: FLIP is strictly between 0 and 1.
    assert!(m.flip_mean > 0.0 && m.flip_mean < 1.0, "{}", m.flip_mean);
}

#[test]
fn relative_mse_is_relative_to_the_reference_and_channels_average() {
    let r = LinearImage::constant("ref", 4, 4, [0.0, 0.0, 0.0, 1.0]);
    let t = LinearImage::constant("test", 4, 4, [0.3, 0.0, 0.0, 1.0]);
    let m = compare(&r, &t, &CompareOptions::default()).unwrap().metrics;
    // One channel in three is off by 0.3.
    assert!(close(m.mse, 0.09 / 3.0, 1e-6), "{}", m.mse);
    assert!(close(m.rel_mse, 0.09 / 0.01 / 3.0, 1e-5), "{}", m.rel_mse);
    let back = compare(&t, &r, &CompareOptions::default()).unwrap().metrics;
    assert!(close(back.mse, m.mse, 1e-12));
    assert!(close(back.rel_mse, 0.09 / (0.09 + 0.01) / 3.0, 1e-5), "{}", back.rel_mse);
}

#[test]
fn half_the_pixels_wrong_halves_the_mse_and_heat_map_shows_where() {
    let r = LinearImage::constant("ref", 4, 2, [1.0, 1.0, 1.0, 1.0]);
    let mut pixels = r.pixels.clone();
    for p in &mut pixels[..4] {
        *p = [0.0, 0.0, 0.0, 1.0];
    }
    let t = LinearImage::from_pixels("test", 4, 2, pixels, true).unwrap();
    let c = compare(&r, &t, &CompareOptions::default()).unwrap();
    assert!(close(c.metrics.mse, 0.5, 1e-12));
    assert!(close(c.metrics.psnr_db, -10.0 * 0.5f64.log10(), 1e-12));
    assert_eq!(&c.abs_map[..4], &[1.0; 4]);
    assert_eq!(&c.abs_map[4..], &[0.0; 4]);
    // Largest error at the bright end of the magma map, no error at its black end.
    let heat = heatmap_rgb8(&c, HeatmapKind::Abs);
    assert_eq!(heat.len(), 8 * 3);
    assert!(heat[0..3].iter().map(|&v| u32::from(v)).sum::<u32>() > 400, "{:?}", &heat[0..3]);
    assert!(heat[12..15].iter().all(|&v| v < 16), "{:?}", &heat[12..15]);
    // The FLIP map of a black/white swap is large where the pixels differ.
    assert!(c.flip_map[0] > 0.5 && c.flip_map[0] <= 1.0, "{}", c.flip_map[0]);

    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("heat.png");
    write_heatmap(&c, HeatmapKind::Flip, &png).unwrap();
    let back = image::open(&png).unwrap().into_rgb8();
    assert_eq!(back.dimensions(), (4, 2));
    assert_eq!(back.into_raw(), heatmap_rgb8(&c, HeatmapKind::Flip));
}

#[test]
fn identical_images_have_zero_error_infinite_psnr_and_zero_flip() {
    let mut pixels = Vec::new();
    for y in 0..16 {
        for x in 0..24 {
            pixels.push([x as f32 / 24.0, y as f32 / 16.0, 2.5, 1.0]);
        }
    }
    let a = LinearImage::from_pixels("a", 24, 16, pixels, true).unwrap();
    let c = compare(&a, &a.clone(), &CompareOptions::default()).unwrap();
    assert_eq!(c.metrics.mse, 0.0);
    assert_eq!(c.metrics.rel_mse, 0.0);
    assert_eq!(c.metrics.psnr_db, f64::INFINITY);
    assert_eq!(c.metrics.flip_mean, 0.0);
    assert!(c.flip_map.iter().all(|&v| v == 0.0));
    let json = serde_json::to_value(&c.metrics).unwrap();
    assert!(json["psnr_db"].is_null(), "{json}");
}

#[test]
fn size_mismatch_is_an_error_naming_both_images() {
    let a = LinearImage::constant("a.exr", 4, 4, [0.0; 4]);
    let b = LinearImage::constant("b.exr", 4, 5, [0.0; 4]);
    let e = compare(&a, &b, &CompareOptions::default()).unwrap_err();
    assert!(matches!(e, MetricsError::SizeMismatch { .. }));
    let msg = e.to_string();
    assert!(msg.contains("a.exr is 4x4") && msg.contains("b.exr is 4x5"), "{msg}");
}

#[test]
fn nonfinite_samples_are_counted_and_read_as_zero() {
    let img = LinearImage::from_pixels(
        "nan",
        2,
        1,
        vec![[f32::NAN, 0.5, f32::INFINITY, 1.0], [0.0; 4]],
        true,
    )
    .unwrap();
    assert_eq!(img.nonfinite_samples, 2);
    assert_eq!(img.pixels[0], [0.0, 0.5, 0.0, 1.0]);
    assert!(LinearImage::from_pixels("bad", 3, 1, vec![[0.0; 4]; 2], false).is_none());
}

#[test]
fn exr_roundtrip_gives_hand_computed_metrics() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.exr"), dir.path().join("b.exr"));
    constant_rgb(&a, 5, 3, [1.0, 0.5, 0.25]);
    constant_rgb(&b, 5, 3, [1.0, 0.5, 0.75]);
    let ia = read_beauty(&a).unwrap();
    assert_eq!((ia.width, ia.height, ia.has_alpha), (5, 3, false));
    assert_eq!(ia.pixels[7], [1.0, 0.5, 0.25, 1.0]);
    let ib = read_beauty(&b).unwrap();
    let m = compare(&ia, &ib, &CompareOptions::default()).unwrap().metrics;
    // One channel of three is off by 0.5: MSE = 0.25 / 3.
    assert!(close(m.mse, 0.25 / 3.0, 1e-9), "{}", m.mse);
    assert_eq!(m.alpha_rmse, None);
}

#[test]
fn data_window_is_placed_in_the_display_window() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("window.exr");
    // A 2x2 data window at (1, 2) inside a 4x4 display window.
    write_exr(
        &p,
        (4, 4),
        (1, 2),
        (2, 2),
        &[
            ("R", vec![1.0, 2.0, 3.0, 4.0]),
            ("G", vec![0.0; 4]),
            ("B", vec![0.0; 4]),
            ("A", vec![1.0; 4]),
        ],
    );
    let img = read_beauty(&p).unwrap();
    assert_eq!((img.width, img.height, img.has_alpha), (4, 4, true));
    let r: Vec<f32> = img.pixels.iter().map(|p| p[0]).collect();
    #[rustfmt::skip]
    let expected = [
        0.0, 0.0, 0.0, 0.0,
        0.0, 0.0, 0.0, 0.0,
        0.0, 1.0, 2.0, 0.0,
        0.0, 3.0, 4.0, 0.0,
    ];
    assert_eq!(r, expected);
    assert_eq!(img.pixels[0][3], 0.0, "outside the data window is transparent");
    assert_eq!(img.pixels[9][3], 1.0);
}

#[test]
fn data_window_larger_than_display_window_is_cropped() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("overscan.exr");
    // A 3x1 data window at (-1, 0) over a 2x1 display window: the first column is dropped.
    write_exr(
        &p,
        (2, 1),
        (-1, 0),
        (3, 1),
        &[("R", vec![9.0, 1.0, 2.0]), ("G", vec![0.0; 3]), ("B", vec![0.0; 3])],
    );
    let img = read_beauty(&p).unwrap();
    assert_eq!((img.width, img.height), (2, 1));
    assert_eq!(img.pixels[0], [1.0, 0.0, 0.0, 1.0]);
    assert_eq!(img.pixels[1], [2.0, 0.0, 0.0, 1.0]);
}

#[test]
fn missing_file_missing_channel_and_junk_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope.exr");
    let e = read_beauty(&missing).unwrap_err();
    assert!(matches!(e, MetricsError::NotFound(_)), "{e}");
    assert!(e.to_string().contains("nope.exr: no such file"), "{e}");

    let p = dir.path().join("depth.exr");
    write_exr(&p, (2, 2), (0, 0), (2, 2), &[("R", vec![0.0; 4]), ("Z", vec![1.0; 4])]);
    let e = read_beauty(&p).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, MetricsError::MissingChannel { channel: "G", .. }), "{msg}");
    assert!(msg.contains("depth.exr") && msg.contains("found: R, Z"), "{msg}");

    let junk = dir.path().join("junk.exr");
    std::fs::write(&junk, b"not an exr file").unwrap();
    let e = read_beauty(&junk).unwrap_err();
    assert!(matches!(e, MetricsError::Read { .. }), "{e}");
}

#[test]
fn diff_command_prints_json_and_writes_heat_map() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.exr"), dir.path().join("b.exr"));
    constant_rgb(&a, 6, 4, [0.25, 0.25, 0.25]);
    constant_rgb(&b, 6, 4, [0.5, 0.5, 0.5]);
    let heat = dir.path().join("heat.png");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_satrender"))
        .arg("diff")
        .args([&a, &b])
        .arg("--json")
        .arg("--heatmap")
        .arg(&heat)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(close(json["rmse"].as_f64().unwrap(), 0.25, 1e-12), "{json}");
    assert!(close(json["psnr_db"].as_f64().unwrap(), 12.041_199_826_559_248, 1e-12));
    assert_eq!(image::open(&heat).unwrap().into_rgb8().dimensions(), (6, 4));

    let small = dir.path().join("small.exr");
    constant_rgb(&small, 3, 4, [0.5, 0.5, 0.5]);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_satrender"))
        .arg("diff")
        .args([&a, &small])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("size mismatch") && err.contains("is 6x4"), "{err}");
}

/// Tone-mapped RMSE is the RMSE of the preview's display values (unquantised), and an
/// edge mask splits it: here one pixel differs, so the edge region holds all of it.
#[test]
fn tonemapped_rmse_and_the_edge_split_follow_the_display_values() {
    use satrender::film::preview::{aces_fitted, srgb_encode};
    use satrender::metrics::EdgeMask;
    let (w, h) = (6, 5);
    let r = LinearImage::constant("ref", w, h, [0.2, 0.2, 0.2, 1.0]);
    let mut t = r.clone();
    t.pixels[2 * w + 3] = [3.0, 3.0, 3.0, 1.0];
    let display = |v: f32| f64::from(srgb_encode(aces_fitted(glam::Vec3::splat(v)).x));
    let d = display(3.0) - display(0.2);
    assert!(d > 0.3, "a clearly visible change: {d}");
    let c = compare(&r, &t, &CompareOptions::default()).unwrap();
    let expected = (d * d / (w * h) as f64).sqrt();
    let got = c.metrics.tonemapped_rmse;
    assert!(close(got, expected, 1e-6), "{got} vs {expected}");

    // A depth step between columns 2 and 3: the second difference of depth is large
    // on the triples (1,2,3) and (2,3,4), so columns 1 to 4 are edges.
    let depth: Vec<f32> = (0..w * h).map(|i| if i % w < 3 { 1.0 } else { 2.0 }).collect();
    let mask = EdgeMask::from_geometry(w, h, &depth, None);
    assert_eq!(mask.edge, (0..w * h).map(|i| (1..=4).contains(&(i % w))).collect::<Vec<_>>());
    let split = c.split(&mask).unwrap();
    assert_eq!((split.edge.pixels, split.interior.pixels), (4 * h, 2 * h));
    assert!(close(split.edge.tonemapped_rmse, (d * d / (4 * h) as f64).sqrt(), 1e-6));
    assert_eq!(split.interior.tonemapped_rmse, 0.0);
    assert_eq!(split.interior.rmse, 0.0);

    // A mask of another size is refused, naming the mask.
    let small = EdgeMask::from_geometry(2, 2, &[1.0; 4], None);
    assert!(c.split(&small).unwrap_err().to_string().contains("edge mask"));
}

/// `EdgeMask::read` reads the Z channel of a geometry render; a file without one is a
/// clear error.
#[test]
fn edge_mask_reads_z_and_refuses_files_without_it() {
    use satrender::metrics::EdgeMask;
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (4, 3);
    let z: Vec<f32> = (0..w * h).map(|i| if i % w == 0 { f32::MAX } else { 1.0 }).collect();
    let with_z = dir.path().join("geom.exr");
    write_exr(&with_z, (w, h), (0, 0), (w, h), &[("Z", z)]);
    let mask = EdgeMask::read(&with_z).unwrap();
    // Background column 0 and its covered neighbour column 1.
    assert_eq!(mask.edge, (0..w * h).map(|i| i % w < 2).collect::<Vec<_>>());
    let rgb = dir.path().join("rgb.exr");
    constant_rgb(&rgb, w, h, [0.5; 3]);
    let err = EdgeMask::read(&rgb).unwrap_err().to_string();
    assert!(err.contains("rgb.exr") && err.contains('Z'), "{err}");
}
