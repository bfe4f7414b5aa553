//! Farm rendering through the real binary: `satrender render --tile I --tiles NX,NY`
//! tiles joined by `satrender assemble` are bit-identical (every channel, every sample
//! type, same metadata but the render time) to one full render; the OpenJD template
//! (`farm/openjd/render.yaml`, run by `openjd run`) and the Slurm script
//! (`farm/slurm/render.sbatch`, tasks run by hand with `SLURM_ARRAY_TASK_ID`) give the
//! same frame; bad tile sets are refused with an error naming the file, writing nothing.
//! Both templates render frames of an animated model at frame / fps seconds.

mod common;

use exr::prelude::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::result::Result;

const BIN: &str = env!("CARGO_BIN_EXE_satrender");

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scene() -> PathBuf {
    root().join("scenes/default.glb")
}

/// A small animated Khronos model (a box moving and turning for 3.7 s).
fn animated() -> PathBuf {
    common::models("features/BoxAnimated").join("features/BoxAnimated/glTF-Binary/BoxAnimated.glb")
}

/// Frames per second of the animated farm tests: frames 1 and 2 are at 0.25 s and 0.5 s,
/// exact in f32 (and in the `--time` flags of the reference renders).
const FPS: &str = "4";
const FRAME_TIMES: [(&str, &str); 2] = [("frame.0001.exr", "0.25"), ("frame.0002.exr", "0.5")];

fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("run satrender")
}

fn ok(out: Output, what: &str) {
    assert!(
        out.status.success(),
        "{what} failed: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// Renders the default scene to `out` with `extra` options.
fn render(out: &Path, size: (u32, u32), extra: &[&str]) {
    render_scene(&scene(), out, size, extra);
}

/// Renders `scene` to `out` with `extra` options.
fn render_scene(scene: &Path, out: &Path, size: (u32, u32), extra: &[&str]) {
    let (w, h) = (size.0.to_string(), size.1.to_string());
    let mut args = vec!["render", s(scene), "-o", s(out), "--width", &w, "--height", &h, "-q"];
    args.extend_from_slice(extra);
    ok(run(&args), &format!("render {extra:?}"));
}

/// Checks that the frames of `out_dir` are each bit-identical to a full render of the
/// animated model at their time (with `extra` options), and that they differ.
fn assert_animated_frames(dir: &Path, out_dir: &Path, size: (u32, u32), extra: &[&str]) {
    for (frame, time) in FRAME_TIMES {
        let full = dir.join(format!("full.{frame}"));
        let mut args = vec!["--time", time];
        args.extend_from_slice(extra);
        render_scene(&animated(), &full, size, &args);
        assert_identical(&full, &out_dir.join(frame));
    }
    let (a, b) =
        (read_exr(&out_dir.join(FRAME_TIMES[0].0)), read_exr(&out_dir.join(FRAME_TIMES[1].0)));
    let beauty = |i: &ExrImage| {
        let red = i.layer_data.channel_data.list.iter().find(|c| c.name == *"R");
        bits(&red.expect("an R channel").sample_data).1
    };
    let differ = beauty(&a).iter().zip(beauty(&b)).filter(|(x, y)| *x != y).count();
    assert!(differ > 100, "the two frames differ in only {differ} samples: no animation?");
}

type ExrImage = Image<Layer<AnyChannels<FlatSamples>>>;

fn read_exr(path: &Path) -> ExrImage {
    read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Bit patterns of a channel's samples (NaN-safe exact comparison).
fn bits(samples: &FlatSamples) -> (&'static str, Vec<u32>) {
    match samples {
        FlatSamples::F16(v) => ("half", v.iter().map(|x| u32::from(x.to_bits())).collect()),
        FlatSamples::F32(v) => ("float", v.iter().map(|x| x.to_bits()).collect()),
        FlatSamples::U32(v) => ("uint", v.clone()),
    }
}

/// Asserts `assembled` equals `full` in every channel, bit for bit, and in metadata
/// (all but `satrender.renderTime`). Returns the channel count.
fn assert_identical(full: &Path, assembled: &Path) -> usize {
    let (a, b) = (read_exr(full), read_exr(assembled));
    assert_eq!(a.attributes.display_window, b.attributes.display_window);
    let (la, lb) = (&a.layer_data, &b.layer_data);
    assert_eq!(la.size, lb.size, "data window size");
    assert_eq!(la.attributes.layer_position, lb.attributes.layer_position);
    let names = |l: &Layer<AnyChannels<FlatSamples>>| {
        l.channel_data.list.iter().map(|c| c.name.to_string()).collect::<Vec<_>>()
    };
    assert_eq!(names(la), names(lb));
    for (ca, cb) in la.channel_data.list.iter().zip(&lb.channel_data.list) {
        let (ta, va) = bits(&ca.sample_data);
        let (tb, vb) = bits(&cb.sample_data);
        assert_eq!(ta, tb, "sample type of {}", ca.name);
        let diff = va.iter().zip(&vb).filter(|(x, y)| x != y).count();
        assert_eq!(diff, 0, "channel {}: {diff} of {} samples differ", ca.name, va.len());
    }
    let strip = |l: &Layer<AnyChannels<FlatSamples>>| {
        let mut attrs = l.attributes.clone();
        attrs.other.remove(&Text::from("satrender.renderTime"));
        attrs
    };
    let (ma, mb) = (strip(la), strip(lb));
    assert!(ma == mb, "metadata differs: {ma:?} vs {mb:?}");
    assert!(a.attributes == b.attributes, "image attributes differ");
    la.channel_data.list.len()
}

/// Renders `cols x rows` tiles with `extra` options and assembles them; returns the
/// assembled file.
fn tiled(dir: &Path, size: (u32, u32), grid: (u32, u32), extra: &[&str]) -> PathBuf {
    let split = format!("{},{}", grid.0, grid.1);
    let mut tiles = Vec::new();
    for i in 0..grid.0 * grid.1 {
        let t = dir.join(format!("tile.{i}.exr"));
        let index = i.to_string();
        let mut args = vec!["--tile", &index, "--tiles", &split];
        args.extend_from_slice(extra);
        render(&t, size, &args);
        tiles.push(t);
    }
    let out = dir.join("assembled.exr");
    let mut args = vec!["assemble", "-q", "-o", s(&out)];
    args.extend(tiles.iter().map(|t| s(t)));
    ok(run(&args), "assemble");
    out
}

#[test]
fn tiles_assemble_bit_identical_to_a_full_render() {
    // Default settings; all AOVs; half floats; jittered supersampling; the per-pixel
    // reference tracer; an odd size whose last tiles are partial render tiles.
    // Adaptive antialiasing and no antialiasing named explicitly, so both stay covered
    // whichever is the default.
    let configs: [(&[&str], (u32, u32)); 7] = [
        (&[], (96, 64)),
        (&["--aov", "all"], (101, 37)),
        (&["--half", "--aov", "albedo,N"], (96, 64)),
        (&["--spp", "3", "--seed", "7", "--aov", "all"], (70, 50)),
        (&["--trace", "per-pixel", "--aov", "Z,case"], (70, 50)),
        (&["--aa", "adaptive", "--aa-depth", "2", "--aov", "aa,Z"], (101, 37)),
        (&["--aa", "off", "--aov", "aa"], (96, 64)),
    ];
    for (extra, size) in configs {
        let dir = tempfile::tempdir().unwrap();
        let full = dir.path().join("full.exr");
        render(&full, size, extra);
        let assembled = tiled(dir.path(), size, (3, 2), extra);
        let n = assert_identical(&full, &assembled);
        assert!(n >= 4, "{extra:?}: {n} channels");
        if extra.contains(&"adaptive") {
            // Refinement happened (on the cube's and the horizon's edges), so the
            // identity covers refined pixels, some of them on tile borders.
            let img = read_exr(&full);
            let samples = img.layer_data.channel_data.list.iter().find(|c| c.name == *"aa.samples");
            let refined = match samples.map(|c| &c.sample_data) {
                Some(FlatSamples::F32(v)) => v.iter().filter(|&&x| x > 1.0).count(),
                other => panic!("aa.samples missing or not f32: {other:?}"),
            };
            assert!(refined > 20, "only {refined} refined pixels");
        }
    }
}

/// Path of `openjd`, or why it cannot be used.
fn openjd() -> Result<PathBuf, String> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    let on_path = std::env::split_paths(&path).map(|d| d.join("openjd"));
    // The venv scripts/openjd.sh installs into, for `cargo test` run after scripts/test.sh.
    let cache = std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")));
    let venv = cache.map(|c| c.join("satrender/openjd-venv/bin/openjd"));
    let candidates =
        std::env::var_os("OPENJD").map(PathBuf::from).into_iter().chain(on_path).chain(venv);
    for c in candidates {
        if Command::new(&c).arg("--version").output().is_ok_and(|o| o.status.success()) {
            return Ok(c);
        }
    }
    Err("openjd not found on PATH, in $OPENJD or in the venv of scripts/openjd.sh \
         (scripts/test.sh runs it; or pip install openjd-cli)"
        .into())
}

#[test]
fn openjd_template_renders_tiles_and_assembles_each_frame() {
    let openjd = match openjd() {
        Ok(p) => p,
        Err(why) => {
            println!("SKIPPED openjd_template_renders_tiles_and_assembles_each_frame: {why}");
            return;
        }
    };
    let template = root().join("farm/openjd/render.yaml");
    let check = Command::new(&openjd).arg("check").arg(&template).output().unwrap();
    ok(check, "openjd check");
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("out");
    // Two frames of an animated model, 3x2 tiles each, every AOV.
    let params = [
        format!("Satrender={BIN}"),
        format!("Scene={}", animated().display()),
        format!("OutputDir={}", out_dir.display()),
        "Width=96".into(),
        "Height=64".into(),
        "TilesX=3".into(),
        "TilesY=2".into(),
        "FrameStart=1".into(),
        "FrameEnd=2".into(),
        format!("Fps={FPS}"),
        "Aov=all".into(),
        "RenderArgs=--threads 2".into(),
    ];
    let mut cmd = Command::new(&openjd);
    cmd.arg("run").arg(&template).args(["--step", "Assemble", "--run-dependencies"]);
    for p in &params {
        cmd.arg("-p").arg(p);
    }
    let out = cmd.output().unwrap();
    ok(out, "openjd run");
    assert_animated_frames(dir.path(), &out_dir, (96, 64), &["--aov", "all"]);
    let n = read_exr(&out_dir.join(FRAME_TIMES[0].0)).layer_data.channel_data.list.len();
    assert_eq!(n, 16, "beauty + every AOV (incl. aa.samples)");
}

#[test]
fn slurm_tasks_by_hand_then_assembly() {
    let script = root().join("farm/slurm/render.sbatch");
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("out");
    let env = [
        ("SATRENDER", BIN.to_string()),
        ("SCENE", animated().display().to_string()),
        ("OUTPUT_DIR", out_dir.display().to_string()),
        ("WIDTH", "96".into()),
        ("HEIGHT", "64".into()),
        ("TILES_X", "3".into()),
        ("TILES_Y", "2".into()),
        ("FRAME_START", "1".into()),
        ("FRAME_END", "2".into()),
        ("FPS", FPS.into()),
        ("AOV", "N,Z".into()),
    ];
    let bash = |args: &[&str], task: Option<u32>| {
        let mut c = Command::new("bash");
        c.arg(&script).args(args).envs(env.iter().map(|(k, v)| (k, v)));
        c.env_remove("SLURM_ARRAY_TASK_ID");
        if let Some(t) = task {
            c.env("SLURM_ARRAY_TASK_ID", t.to_string());
        }
        c.output().unwrap()
    };
    // Outside the array range (2 frames x 6 tiles): refused.
    let out = bash(&["task"], Some(12));
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("outside 0..11"));
    for t in 0..12 {
        ok(bash(&["task"], Some(t)), &format!("task {t}"));
    }
    ok(bash(&["assemble"], None), "assemble");
    assert_animated_frames(dir.path(), &out_dir, (96, 64), &["--aov", "N,Z"]);

    // `submit` with a stand-in sbatch that records its arguments: an array over
    // frames x tiles, then the assembly job with afterok on it.
    let bin = dir.path().join("bin");
    std::fs::create_dir(&bin).unwrap();
    let log = dir.path().join("sbatch.log");
    let fake = format!("#!/bin/sh\necho \"$*\" >> '{}'\necho '4242;cluster'\n", log.display());
    std::fs::write(bin.join("sbatch"), fake).unwrap();
    ok(Command::new("chmod").arg("+x").arg(bin.join("sbatch")).output().unwrap(), "chmod");
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap_or_default());
    let mut c = Command::new("bash");
    c.arg(&script).arg("submit").envs(env.iter().map(|(k, v)| (k, v))).env("PATH", path);
    c.env("FRAME_START", "4").env("FRAME_END", "6");
    ok(c.output().unwrap(), "submit");
    let calls = std::fs::read_to_string(&log).unwrap();
    let lines: Vec<&str> = calls.lines().collect();
    assert_eq!(lines.len(), 2, "{calls}");
    assert!(lines[0].contains("--array=0-17") && lines[0].ends_with(" task"), "{calls}");
    assert!(
        lines[1].contains("--dependency=afterok:4242") && lines[1].ends_with(" assemble"),
        "{calls}"
    );
}

/// Runs `satrender assemble` expecting a refusal: non-zero exit, the message names
/// `culprit`, and the output directory holds no new file.
fn refused(tiles: &[&Path], culprit: &Path, words: &str) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("frame.exr");
    let mut args = vec!["assemble", "-o", s(&out)];
    args.extend(tiles.iter().map(|t| s(t)));
    let run = run(&args);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success(), "accepted: {err}");
    assert!(err.contains(s(culprit)), "does not name {}: {err}", culprit.display());
    assert!(err.contains(words), "does not say '{words}': {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "wrote something: {err}");
}

#[test]
fn bad_tile_sets_are_refused_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let size = (64, 32);
    let tile = |name: &str, size: (u32, u32), extra: &[&str]| {
        let p = d.join(name);
        render(&p, size, extra);
        p
    };
    let t0 = tile("t0.exr", size, &["--tile", "0", "--tiles", "2,1"]);
    let t1 = tile("t1.exr", size, &["--tile", "1", "--tiles", "2,1"]);
    // Mismatched display windows: the second tile of a wider frame.
    let wide = tile("wide.exr", (80, 32), &["--tile", "1", "--tiles", "2,1"]);
    refused(&[&t0, &wide], &wide, "display window");
    // Overlapping tiles: a crop reaching into tile 0.
    let over = tile("over.exr", size, &["--crop", "16,0,64,32"]);
    refused(&[&t0, &over], &over, "overlaps");
    // Missing tile: not on disk, and left out (a gap).
    let gone = d.join("gone.exr");
    refused(&[&t0, &gone], &gone, "no such file");
    let run_gap = run(&["assemble", "-o", s(&d.join("gap.exr")), s(&t0)]);
    let err = String::from_utf8_lossy(&run_gap.stderr);
    assert!(!run_gap.status.success() && err.contains("covered by no tile"), "{err}");
    assert!(err.contains("32,0 to 64,32"), "names the uncovered pixels: {err}");
    assert!(!d.join("gap.exr").exists());
    // Truncated tile: the last third cut off.
    let bytes = std::fs::read(&t1).unwrap();
    let cut = d.join("cut.exr");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    refused(&[&t0, &cut], &cut, "truncated");
    let stub = d.join("stub.exr");
    std::fs::write(&stub, &bytes[..40]).unwrap();
    refused(&[&t0, &stub], &stub, "OpenEXR");
    // Different channels, different metadata.
    let aov = tile("aov.exr", size, &["--tile", "1", "--tiles", "2,1", "--aov", "Z"]);
    refused(&[&t0, &aov], &aov, "has channels Z that");
    let half = tile("half.exr", size, &["--tile", "1", "--tiles", "2,1", "--half"]);
    refused(&[&t0, &half], &half, "A (half) where");
    let filt = tile("filt.exr", size, &["--tile", "1", "--tiles", "2,1", "--filter", "ewa"]);
    refused(&[&t0, &filt], &filt, "satrender.filter");

    // --allow-gaps: the missing half is 0 in every channel, alpha 0.
    let out = d.join("gaps.exr");
    ok(run(&["assemble", "--allow-gaps", "-q", "-o", s(&out), s(&t0)]), "allow gaps");
    let img = read_exr(&out);
    assert_eq!(img.layer_data.size, Vec2(64, 32));
    let a = img.layer_data.channel_data.list.iter().find(|c| c.name == *"A").unwrap();
    let alpha: Vec<f32> = a.sample_data.values_as_f32().collect();
    assert!(alpha.iter().enumerate().all(|(i, &v)| i % 64 < 32 || v == 0.0));
    assert!(alpha.iter().enumerate().any(|(i, &v)| i % 64 < 32 && v > 0.0), "tile 0 kept");
    // The good pair assembles, in any order.
    ok(run(&["assemble", "-q", "-o", s(&d.join("ok.exr")), s(&t1), s(&t0)]), "assemble");
}
