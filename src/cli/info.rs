//! `satrender info`.

use anyhow::Context;
use clap::Args;
use satrender::scene::info::SceneInfo;
use satrender::scene::{self, LoadOptions};
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `satrender info`.
#[derive(Args, Debug)]
pub struct InfoArgs {
    /// The glTF scene (.gltf or .glb).
    pub scene: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Fail on any warning.
    #[arg(long)]
    pub strict: bool,
    /// Scene of the file to load, by index or name (default: the file's default scene).
    #[arg(long = "scene-name", value_name = "INDEX|NAME")]
    pub scene_name: Option<String>,
    /// Time in seconds at which the animation is evaluated (bounds and cameras follow it).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub time: f32,
    /// Animation to apply, by index or name (default: the file's first).
    #[arg(long, value_name = "NAME|INDEX")]
    pub animation: Option<String>,
}

/// Runs `satrender info`.
pub fn run(args: InfoArgs) -> anyhow::Result<()> {
    let options = LoadOptions {
        strict: args.strict,
        scene: args.scene_name,
        time: args.time,
        animation: args.animation,
        ..LoadOptions::default()
    };
    let start = Instant::now();
    let scene = scene::load(&args.scene, &options).context("cannot load the scene")?;
    let info = SceneInfo::new(&scene, start.elapsed());
    for w in &info.warnings {
        eprintln!("satrender: warning: {w}");
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&info)?);
    } else {
        println!("{info}");
    }
    Ok(())
}
