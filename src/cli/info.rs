//! `satrender info`.

use anyhow::Context;
use clap::Args;
use satrender::camera::choose::{choose_camera, CameraRequest};
use satrender::scene::info::SceneInfo;
use satrender::scene::{self, LoadOptions};
use satrender::shading::Lighting;
use serde::Serialize;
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
    #[arg(long = "scene-name", value_name = "INDEX|NAME", alias = "scene")]
    pub scene_name: Option<String>,
    /// Time in seconds at which the animation is evaluated (bounds and cameras follow it).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub time: f32,
    /// Animation to apply, by index or name (default: the file's first).
    #[arg(long, value_name = "NAME|INDEX")]
    pub animation: Option<String>,
    /// Let buffer and image URIs with `..` reach files outside the scene's folder.
    #[arg(long)]
    pub allow_outside_uris: bool,
}

/// What `render` would do with the scene, beside what it contains.
#[derive(Serialize)]
struct Report<'a> {
    #[serde(flatten)]
    scene: &'a SceneInfo,
    /// The camera `satrender render` uses without camera flags.
    render_camera: RenderCamera,
    /// Whether `render` lights the scene with the built-in sun and sky (no lights in
    /// the file).
    default_lights: bool,
}

#[derive(Serialize)]
struct RenderCamera {
    name: String,
    from_file: bool,
    position: [f32; 3],
    direction: [f32; 3],
}

/// Runs `satrender info`.
pub fn run(args: InfoArgs) -> anyhow::Result<()> {
    let options = LoadOptions {
        strict: args.strict,
        scene: args.scene_name,
        time: args.time,
        animation: args.animation,
        allow_outside_uris: args.allow_outside_uris,
        ..LoadOptions::default()
    };
    let start = Instant::now();
    let scene = scene::load(&args.scene, &options).context("cannot load the scene")?;
    let info = SceneInfo::new(&scene, start.elapsed());
    for w in &info.warnings {
        eprintln!("satrender: warning: {w}");
    }
    // The same decisions `render` makes, from the same functions.
    let chosen = choose_camera(&scene, &CameraRequest::default())?;
    let origin = chosen.camera.camera_to_world.w_axis.truncate();
    let report = Report {
        scene: &info,
        render_camera: RenderCamera {
            name: chosen.name,
            from_file: chosen.from_file,
            position: origin.to_array(),
            direction: chosen.camera.forward().to_array(),
        },
        default_lights: Lighting::for_scene(&scene).is_default,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!("{info}");
        let c = &report.render_camera;
        let [x, y, z] = c.position;
        let [dx, dy, dz] = c.direction;
        println!(
            "render uses: camera '{}' at ({x:.3}, {y:.3}, {z:.3}) looking along ({dx:.3}, {dy:.3}, {dz:.3}){}",
            c.name,
            if c.from_file { "" } else { " (the file has no camera)" }
        );
        if report.default_lights {
            println!("render uses: the default sun and sky (the file has no lights)");
        }
    }
    Ok(())
}
