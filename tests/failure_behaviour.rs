//! How `satrender render` fails: output problems are reported before any rendering,
//! an interrupted or killed render leaves the previous image intact and no partial or
//! temporary file, and absurd sizes (pixels, triangles) get a clear message instead
//! of an out-of-memory kill. Every run is a subprocess under the memory limit of
//! `tests/corpus/runner.rs`.

mod corpus;

use corpus::gltf::Gltf;
use corpus::runner::{command, forced_backend, listing, satrender_in, spawn, Outcome};
use serde_json::json;
use std::path::Path;
use std::time::{Duration, Instant};

const PREVIOUS: &[u8] = b"previous render, must survive";

fn write_files(dir: &Path, files: &[(String, Vec<u8>)]) {
    for (name, bytes) in files {
        std::fs::write(dir.join(name), bytes).unwrap_or_else(|e| panic!("write {name}: {e}"));
    }
}

/// A directory holding the textured quad as `scene.glb` (+ `tex.png`).
fn scene_dir() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("tempdir: {e}"));
    write_files(dir.path(), &Gltf::textured_quad().glb_files("scene"));
    dir
}

/// `satrender render scene.glb -o OUT --width W --height H [--backend B]`.
fn render_args(scene: &str, out: &str, w: u32, h: u32) -> Vec<String> {
    let mut args: Vec<String> =
        ["render", scene, "-o", out, "--width", &w.to_string(), "--height", &h.to_string()]
            .map(String::from)
            .to_vec();
    if let Some(b) = forced_backend() {
        args.extend(["--backend".to_string(), b]);
    }
    args
}

fn render(dir: &Path, out: &str, w: u32, h: u32, timeout: Duration) -> Outcome {
    let args = render_args("scene.glb", out, w, h);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    satrender_in(dir, &args, timeout)
}

fn assert_no_crash(run: &Outcome) {
    assert!(!run.timed_out, "timed out\n{}", run.describe());
    assert!(run.signal.is_none(), "killed by a signal\n{}", run.describe());
    assert!(!run.stderr.contains("panicked"), "panicked\n{}", run.describe());
    assert!(
        !(run.code == Some(2) && run.stderr.contains("Usage:")),
        "usage error\n{}",
        run.describe()
    );
}

fn assert_refused(run: &Outcome, names: &[&str], words: &[&str]) {
    assert_no_crash(run);
    assert!(!run.success(), "expected a refusal\n{}", run.describe());
    for n in names {
        assert!(run.stderr.contains(n), "message does not name {n}\n{}", run.describe());
    }
    let lower = run.stderr.to_lowercase();
    for group in words {
        assert!(
            group.split('|').any(|w| lower.contains(w)),
            "message lacks any of {group:?}\n{}",
            run.describe()
        );
    }
}

/// Pixels of the slow render used to tell "refused up front" from "refused after
/// rendering" and to have something to interrupt: long enough to take seconds.
const BIG: u32 = 2048;

/// Time of a full `BIG x BIG` render of the quad into a writable directory.
fn full_render_time(dir: &Path) -> Duration {
    let run = render(dir, "calibrate.exr", BIG, BIG, Duration::from_secs(300));
    assert_no_crash(&run);
    assert!(run.success(), "the calibration render failed\n{}", run.describe());
    let _ = std::fs::remove_file(dir.join("calibrate.exr"));
    run.elapsed
}

fn assert_refused_before_rendering(dir: &Path, out: &str, names: &[&str], words: &[&str]) {
    let run = render(dir, out, BIG, BIG, Duration::from_secs(300));
    assert_refused(&run, names, words);
    let full = full_render_time(dir);
    assert!(
        run.elapsed * 4 < full,
        "the refusal took {:?}, a full render {full:?}: it was not reported before rendering\n{}",
        run.elapsed,
        run.describe()
    );
}

#[test]
fn missing_output_directory_is_reported_before_rendering() {
    let dir = scene_dir();
    assert_refused_before_rendering(
        dir.path(),
        "no/such/dir/out.exr",
        &["no/such/dir"],
        &["director|not found|no such|does not exist|missing"],
    );
    assert!(!dir.path().join("no").exists(), "the missing directory was created");
}

#[test]
fn unwritable_output_directory_is_reported_before_rendering() {
    let dir = scene_dir();
    let locked = dir.path().join("locked");
    std::fs::create_dir(&locked).unwrap_or_else(|e| panic!("mkdir: {e}"));
    use std::os::unix::fs::PermissionsExt;
    let _ = std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o555));
    // Root ignores permission bits; sysfs refuses new files even to root.
    let probe = locked.join("probe");
    let out = if std::fs::write(&probe, b"x").is_ok() {
        let _ = std::fs::remove_file(&probe);
        "/sys/satrender-out.exr".to_string()
    } else {
        "locked/out.exr".to_string()
    };
    let shown = out.trim_end_matches("/satrender-out.exr").trim_end_matches("/out.exr");
    assert_refused_before_rendering(
        dir.path(),
        &out,
        &[shown],
        &["permission|denied|read-only|not writable|unwritable|cannot|could not"],
    );
    let _ = std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o755));
    assert!(listing(&locked).is_empty(), "files left in the unwritable directory");
}

#[test]
fn output_under_a_regular_file_is_refused() {
    let dir = scene_dir();
    std::fs::write(dir.path().join("plain.txt"), b"not a directory")
        .unwrap_or_else(|e| panic!("{e}"));
    let run = render(dir.path(), "plain.txt/out.exr", 16, 16, Duration::from_secs(60));
    assert_refused(&run, &["plain.txt"], &["director|not a dir|cannot|could not"]);
    let kept = std::fs::read(dir.path().join("plain.txt")).unwrap_or_default();
    assert_eq!(kept, b"not a directory");
}

#[test]
fn output_that_is_a_directory_is_refused() {
    let dir = scene_dir();
    std::fs::create_dir(dir.path().join("taken.exr")).unwrap_or_else(|e| panic!("{e}"));
    let run = render(dir.path(), "taken.exr", 16, 16, Duration::from_secs(60));
    assert_refused(&run, &["taken.exr"], &["director|is a dir|not a file|cannot|could not|exists"]);
    assert!(dir.path().join("taken.exr").is_dir());
    assert!(listing(&dir.path().join("taken.exr")).is_empty());
}

/// Starts a long render over a previous `out/out.exr`, signals it after it had time
/// to load and start, and checks that the previous file is intact and alone.
fn interrupt(signal: &str) {
    let dir = scene_dir();
    let out_dir = dir.path().join("out");
    std::fs::create_dir(&out_dir).unwrap_or_else(|e| panic!("{e}"));
    std::fs::write(out_dir.join("out.exr"), PREVIOUS).unwrap_or_else(|e| panic!("{e}"));
    // 4096 x 4096 at 4 samples per pixel: many seconds on any backend.
    let mut args = render_args("scene.glb", "out/out.exr", BIG * 2, BIG * 2);
    args.extend(["--spp".to_string(), "4".to_string()]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let mut child = spawn(command(&args, dir.path()));
    let started = Instant::now();
    std::thread::sleep(Duration::from_millis(1500));
    assert!(child.alive(), "the render finished within {:?}: make it longer", started.elapsed());
    child.signal(signal);
    let run = child.finish(Duration::from_secs(30));
    assert!(!run.timed_out, "did not stop within 30 s of SIG{signal}\n{}", run.describe());
    assert!(!run.success(), "exit 0 after SIG{signal}\n{}", run.describe());
    assert!(!run.stderr.contains("panicked"), "panicked\n{}", run.describe());
    let kept = std::fs::read(out_dir.join("out.exr")).unwrap_or_default();
    assert_eq!(kept, PREVIOUS, "the previous out.exr was changed by the interrupted render");
    assert_eq!(listing(&out_dir), ["out.exr"], "partial or temporary files left behind");
}

/// Waits for the render to start writing (a second file appears beside the previous
/// `out.exr`), freezes it there with SIGSTOP, queues `signal` and lets it continue: the
/// signal is handled with the whole write still ahead (it cannot race the rename, as a
/// signal sent to a running writer could), and the half-written temporary must not
/// survive.
fn interrupt_while_writing(signal: &str) {
    let dir = scene_dir();
    let out_dir = dir.path().join("out");
    std::fs::create_dir(&out_dir).unwrap_or_else(|e| panic!("{e}"));
    std::fs::write(out_dir.join("out.exr"), PREVIOUS).unwrap_or_else(|e| panic!("{e}"));
    let mut args = render_args("scene.glb", "out/out.exr", BIG * 2, BIG * 2);
    args.extend(["--aov".to_string(), "all".to_string()]); // a long write
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let mut child = spawn(command(&args, dir.path()));
    let deadline = Instant::now() + Duration::from_secs(240);
    let mut seen = None;
    while child.alive() && Instant::now() < deadline {
        if let Some(f) = listing(&out_dir).into_iter().find(|f| f != "out.exr") {
            seen = Some(f);
            child.signal("STOP");
            child.signal(signal);
            child.signal("CONT");
            break;
        }
        std::thread::sleep(Duration::from_micros(200));
    }
    let run = child.finish(Duration::from_secs(30));
    let Some(temp) = seen else {
        panic!("never saw the write phase (no temporary file appeared)\n{}", run.describe());
    };
    assert!(!run.success(), "exit 0 after SIG{signal} during the write\n{}", run.describe());
    let kept = std::fs::read(out_dir.join("out.exr")).unwrap_or_default();
    assert_eq!(kept, PREVIOUS, "the previous out.exr was changed");
    assert_eq!(
        listing(&out_dir),
        ["out.exr"],
        "SIG{signal} while writing left the temporary {temp} behind\n{}",
        run.describe()
    );
}

#[test]
fn sigterm_while_writing_leaves_no_partial_file() {
    interrupt_while_writing("TERM");
}

#[test]
fn sigint_while_writing_leaves_no_partial_file() {
    interrupt_while_writing("INT");
}

#[test]
fn sigterm_mid_render_leaves_previous_output_and_no_partial_file() {
    interrupt("TERM");
}

#[test]
fn sigint_mid_render_leaves_previous_output_and_no_partial_file() {
    interrupt("INT");
}

#[test]
fn sigkill_mid_render_leaves_previous_output_and_no_partial_file() {
    interrupt("KILL");
}

#[test]
fn absurd_image_size_is_refused_with_a_clear_message() {
    let dir = scene_dir();
    let start = Instant::now();
    let run = render(dir.path(), "out.exr", 100_000, 100_000, Duration::from_secs(30));
    assert_refused(&run, &[], &["pixel|too large|too big|limit|exceed", "100000"]);
    assert!(start.elapsed() < Duration::from_secs(30));
    assert!(!dir.path().join("out.exr").exists());
}

#[test]
fn zero_image_size_is_refused() {
    let dir = scene_dir();
    let run = render(dir.path(), "out.exr", 0, 16, Duration::from_secs(30));
    assert_no_crash(&run);
    assert!(!run.success(), "a 0-pixel-wide image was accepted\n{}", run.describe());
    assert!(
        run.stderr.to_lowercase().contains("width"),
        "message does not name the width\n{}",
        run.describe()
    );
    assert!(!dir.path().join("out.exr").exists());
}

/// A 20,000-triangle grid instanced by 100,000 nodes: two billion triangles.
fn triangle_bomb() -> Vec<(String, Vec<u8>)> {
    let n = 100u32;
    let mut positions = Vec::new();
    for y in 0..=n {
        for x in 0..=n {
            positions.push([x as f32 / n as f32, y as f32 / n as f32, 0.0]);
        }
    }
    let mut indices = Vec::new();
    for y in 0..n {
        for x in 0..n {
            let i = y * (n + 1) + x;
            indices.extend([i, i + 1, i + n + 2, i, i + n + 2, i + n + 1]);
        }
    }
    let mut g = Gltf::triangles(&positions, Some(&indices));
    let mut nodes = vec![json!({"camera": 0, "translation": [0.0, 0.0, 3.0]})];
    let mut roots = vec![0];
    for k in 0..100_000 {
        nodes.push(json!({"mesh": 0, "translation": [0.0, 0.0, -(k as f32) * 1e-3]}));
        roots.push(k + 1);
    }
    g.json["nodes"] = json!(nodes);
    g.json["scenes"][0]["nodes"] = json!(roots);
    g.glb_files("triangles")
}

#[test]
fn two_billion_instanced_triangles_are_refused_with_a_clear_message() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("tempdir: {e}"));
    write_files(dir.path(), &triangle_bomb());
    let timeout = Duration::from_secs(120);
    let args = render_args("triangles.glb", "out.exr", 16, 16);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let run = satrender_in(dir.path(), &args, timeout);
    assert_refused(&run, &["triangles.glb"], &["triangle", "limit|too many|exceed|too large"]);
    assert!(!dir.path().join("out.exr").exists());
    let info = satrender_in(dir.path(), &["info", "triangles.glb"], timeout);
    assert_no_crash(&info);
}
