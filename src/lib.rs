//! satrender: a glTF 2.0 to OpenEXR renderer that traces five rays per pixel
//! (centre and corners), derives each pixel's texture footprint from the bundle and
//! averages textures over it with summed-area tables.
//!
//! # The library
//!
//! - [`scene`]: load a glTF/GLB file ([`scene::load()`], [`scene::LoadOptions`]) into a
//!   [`scene::Scene`] of world-space meshes, materials, textures, cameras and lights.
//! - [`accel`]: intersection backends behind the [`accel::Accel`] trait: Embree
//!   ([`accel::embree_backend`], feature `embree`), the pure-Rust BVH ([`accel::bvh::Bvh`])
//!   and brute force; [`render::build_accel`] picks one by [`render::Backend`].
//! - [`camera`]: cameras and [`camera::choose::choose_camera`] (file camera, aimed,
//!   orbit or the default view).
//! - [`render`]: [`render::Renderer`] prepares the textures for a [`texture::FilterKind`]
//!   and renders with [`render::RenderSettings`] (checked against
//!   [`render::RenderLimits`]) into a [`film::Film`].
//! - [`film`]: EXR writing ([`film::exr::write_exr`]), PNG previews, AOVs ([`film::Aov`]),
//!   farm tiles and their exact assembly ([`film::assemble`]).
//! - [`environment`]: HDR environment lighting; [`integrator`]: direct or path tracing.
//! - [`bench`](mod@bench): the ray-throughput benchmark behind `satrender bench`; [`metrics`]: image
//!   comparison (RMSE, PSNR, relMSE, FLIP).
//!
//! Modules marked hidden in these docs (footprints, shading, the BVH's kernels, the raw
//! Embree wrapper) are public only for the integration tests, benches and fuzz targets.
//!
//! ```no_run
//! use satrender::camera::choose::{choose_camera, CameraRequest};
//! use satrender::film::exr::{write_exr, ExrOptions};
//! use satrender::render::{build_accel, Backend, RenderSettings, Renderer};
//! use satrender::scene::{load, LoadOptions};
//! use satrender::texture::FilterKind;
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let scene = load("model.glb".as_ref(), &LoadOptions::default())?;
//! let request = CameraRequest { width: Some(640), ..CameraRequest::default() };
//! let camera = choose_camera(&scene, &request)?.camera;
//! let accel = build_accel(&scene, Backend::default_for_build())?;
//! let renderer = Renderer::new(&scene, accel.as_ref(), FilterKind::Sat);
//! let (film, stats) = renderer.render(&camera, &RenderSettings::default(), &|_| {})?;
//! write_exr(&film, "out.exr".as_ref(), &ExrOptions { spp: 1, ..ExrOptions::default() })?;
//! println!("{} pixels in {:.2} s", stats.pixels, stats.seconds);
//! # Ok(())
//! # }
//! ```
#![warn(missing_docs)]
// `unsafe` is allowed in exactly two places, each block with a `// SAFETY:` line: the
// Embree FFI wrapper and the BVH's SIMD kernels (`accel::bvh::simd::{avx2, avx512}`). The compiler
// enforces it; nothing else may opt out.
#![deny(unsafe_code)]

pub mod accel;
pub mod bench;
pub mod camera;
#[cfg(feature = "embree")]
#[allow(unsafe_code)]
#[doc(hidden)] // The raw wrapper (tests, examples); the backend is `accel::embree_backend`.
pub mod embree;
pub mod environment;
pub mod film;
#[doc(hidden)] // Renderer internals, public for tests/footprint.rs, benches and fuzz targets.
pub mod footprint;
pub mod integrator;
pub mod metrics;
pub mod raster;
pub mod ray;
pub mod render;
pub(crate) mod sampling;
pub mod scene;
#[doc(hidden)] // Renderer internals, public for the material tests.
pub mod shading;
pub mod texture;
