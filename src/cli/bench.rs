//! `satrender bench`: ray-bundle throughput of every backend and packet strategy, and
//! full renders per texture filter.

use super::render::DEFAULT_SCENE;
use anyhow::Context;
use clap::{Args, ValueEnum};
use satrender::bench::backend::{compiled, defaults};
use satrender::bench::instanced::{instanced_scene, FIELD_SIDE};
use satrender::bench::report::{machine_description, Report};
use satrender::bench::terrain::{terrain_scene, LARGE_QUADS};
use satrender::bench::{bench_scene, Backend, BenchConfig};
use satrender::integrator::IntegratorKind;
use satrender::scene::{load, load_from_slice, LoadOptions, Scene};
use satrender::texture::FilterKind;
use std::path::PathBuf;

/// Arguments of `satrender bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// A glTF scene to measure instead of the built-in default scene and the generated
    /// large scenes (a 1.5 M-triangle terrain; one 9k-triangle mesh instanced 10,000
    /// times, traced two-level).
    pub scene: Option<PathBuf>,
    /// CI smoke run: small image, 3 runs, a smaller generated scene (under a minute).
    #[arg(long)]
    pub quick: bool,
    /// Also write the report as JSON to this file.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Timed runs per configuration (default 5, quick 3).
    #[arg(long)]
    pub runs: Option<usize>,
    /// Thread counts, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub threads: Vec<usize>,
    /// Image width (default 640, quick 192).
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height (default 360, quick 108).
    #[arg(long)]
    pub height: Option<u32>,
    /// Backends, comma-separated; the first is the reference for cross-checks.
    #[arg(long, value_delimiter = ',', value_enum, ignore_case = true)]
    pub backend: Vec<Backend>,
    /// Tile side in pixels.
    #[arg(long, default_value_t = 16)]
    pub tile: u32,
    /// Texture filters of the full-render rows, comma-separated (default all five;
    /// quick: sat).
    #[arg(long = "render", value_delimiter = ',', value_enum, value_name = "FILTERS")]
    pub render: Vec<FilterKind>,
    /// Skip the full-render rows.
    #[arg(long, conflicts_with = "render")]
    pub no_render: bool,
    /// Integrators of the full-render rows, comma-separated (default direct,path; quick:
    /// direct). Direct rows are measured for every filter, path rows (M paths/s, rays
    /// incl. bounces) for the default filter only.
    #[arg(long, value_delimiter = ',', value_enum, value_name = "INTEGRATORS")]
    pub render_integrators: Vec<IntegratorKind>,
}

/// Runs `satrender bench`.
pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    let backends = if args.backend.is_empty() {
        defaults()
    } else {
        let compiled = compiled();
        if let Some(b) = args.backend.iter().find(|b| !compiled.contains(b)) {
            let known: Vec<_> = compiled.iter().map(|b| b.name()).collect();
            anyhow::bail!(
                "backend '{}' is not in this build (it has: {})",
                b.name(),
                known.join(", ")
            );
        }
        args.backend.clone()
    };
    let config = BenchConfig {
        width: args.width.unwrap_or(if args.quick { 192 } else { 640 }),
        height: args.height.unwrap_or(if args.quick { 108 } else { 360 }),
        runs: args.runs.unwrap_or(if args.quick { 3 } else { 5 }),
        threads: args.threads.clone(),
        tile: args.tile,
        backends,
        min_run_seconds: if args.quick { 0.05 } else { 0.25 },
        render_filters: if args.no_render {
            Vec::new()
        } else if !args.render.is_empty() {
            args.render.clone()
        } else if args.quick {
            vec![FilterKind::Sat]
        } else {
            FilterKind::value_variants().to_vec()
        },
        render_integrators: if !args.render_integrators.is_empty() {
            args.render_integrators.clone()
        } else if args.quick {
            vec![IntegratorKind::Direct]
        } else {
            vec![IntegratorKind::Direct, IntegratorKind::Path]
        },
    };

    let scenes: Vec<(String, Scene)> = match &args.scene {
        Some(path) => {
            let scene = load(path, &LoadOptions::default())?;
            for w in &scene.warnings {
                eprintln!("satrender: warning: {w}");
            }
            let name = path
                .file_name()
                .map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
            vec![(name, scene)]
        }
        None => {
            let default = load_from_slice(
                DEFAULT_SCENE,
                "<built-in default scene>",
                None,
                &LoadOptions::default(),
            )?;
            let quads = if args.quick { LARGE_QUADS / 3 } else { LARGE_QUADS };
            let side = if args.quick { FIELD_SIDE / 4 } else { FIELD_SIDE };
            vec![
                ("default".to_string(), default),
                (format!("terrain-{}k", 2 * quads * quads / 1000), terrain_scene(quads)),
                (format!("instanced-{}", side * side), instanced_scene(side)),
            ]
        }
    };

    let mut reports = Vec::new();
    for (name, scene) in &scenes {
        let mut log = |line: &str| eprintln!("bench: {line}");
        reports.push(bench_scene(name, scene, &config, &mut log)?);
    }
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let report = Report::new(machine_description(), command, reports);
    print!("{}", report.table());
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&report).context("serialising the report")?;
        std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}
