//! Safe wrapper over Debian's Embree 3 or 4 (the only module with FFI `unsafe`).
//!
//! Split like Embree's own objects: [`Device`] (factory, error callback, memory
//! monitor), [`TriangleGeometry`] (Rust-owned, bounds-checked buffers),
//! [`InstanceGeometry`] (a committed scene placed by a transform: two-level), [`Scene`] →
//! [`CommittedScene`] (immutable, `Send + Sync`), packets ([`RayHitPacket4`],
//! [`RayHitPacket8`], [`RayHitPacket16`]) and [`EmbreeError`]. The Embree 3/4 API
//! differences live in `compat`; the raw bindgen output in `sys`.
//!
//! ```no_run
//! use satrender::embree::{Device, Scene, SceneOptions, TriangleGeometry};
//! use satrender::ray::Ray;
//! use glam::Vec3;
//!
//! let device = Device::new()?;
//! let mut scene = Scene::new(&device, SceneOptions::default())?;
//! let tri = TriangleGeometry::new(&device, &[Vec3::ZERO, Vec3::X, Vec3::Y], &[[0, 1, 2]])?;
//! scene.attach(tri)?;
//! let scene = scene.commit()?;
//! let hit = scene.intersect(&Ray::new(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z), false);
//! assert_eq!(hit.map(|h| h.t), Some(1.0));
//! # Ok::<(), satrender::embree::EmbreeError>(())
//! ```

pub mod baseline;
mod compat;
mod device;
mod error;
mod geometry;
mod instance;
mod packet;
mod scene;
pub(crate) mod sys;

pub use device::{header_version, Device};
pub use error::EmbreeError;
pub use geometry::TriangleGeometry;
pub use instance::InstanceGeometry;
pub use packet::{RayHitPacket16, RayHitPacket4, RayHitPacket8, RayPacket};
pub use scene::{BuildQuality, CommittedScene, Scene, SceneOptions};

/// The Embree API major version the crate was built against (3 or 4).
pub const API_MAJOR: u32 = sys::RTC_VERSION_MAJOR;

#[cfg(test)]
mod abi_tests;
