//! satrender: a glTF 2.0 to OpenEXR renderer that traces five rays per pixel
//! (centre and corners), derives each pixel's texture footprint from the bundle and
//! averages textures over it with summed-area tables.
//!
//! Data flow: [`scene`] loads a glTF file; [`accel`] builds Embree or the pure-Rust
//! BVH over its meshes; [`camera`] makes a [`camera`] bundle per pixel; [`footprint`]
//! turns the bundle's hits into a UV footprint; [`texture`] filters over it;
//! [`shading`] evaluates glTF PBR with shadow rays; [`film`] writes EXR and PNG.
//! [`metrics`] compares images.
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
pub mod embree;
pub mod environment;
pub mod film;
pub mod footprint;
pub mod integrator;
pub mod metrics;
pub mod raster;
pub mod ray;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod shading;
pub mod texture;
