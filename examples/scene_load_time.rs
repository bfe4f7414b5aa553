//! Median wall-clock time of loading a glTF scene in-process (no process start-up):
//! `cargo run --release --example scene_load_time -- SCENE [RUNS]`.
//!
//! A measurement tool, not a test: speed targets live in criterion benches.

use satrender::scene::{load, LoadOptions};
use std::path::PathBuf;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = PathBuf::from(args.next().ok_or("usage: scene_load_time SCENE [RUNS]")?);
    let runs: usize = args.next().map(|r| r.parse()).transpose()?.unwrap_or(9).max(1);
    let options = LoadOptions::default();
    // One warm-up load fills the page cache and rayon's pool.
    let scene = load(&path, &options)?;
    let mut times = Vec::with_capacity(runs);
    for _ in 0..runs {
        let start = Instant::now();
        let s = load(&path, &options)?;
        times.push(start.elapsed().as_secs_f64() * 1e3);
        assert_eq!(s.triangle_count(), scene.triangle_count());
    }
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    println!(
        "{}: {} triangles, {} textures; load time over {runs} runs: median {median:.1} ms, min {:.1} ms, max {:.1} ms",
        path.display(),
        scene.triangle_count(),
        scene.textures.len(),
        times[0],
        times[times.len() - 1]
    );
    Ok(())
}
