//! The equivalent of Embree's `minimal` tutorial through satrender's safe wrapper:
//! one device, one scene with one triangle, two rays — one hits, one misses.
//!
//! Run: `cargo run --example minimal`

use glam::Vec3;
use satrender::embree::{self, Device, EmbreeError, Scene, SceneOptions, TriangleGeometry};
use satrender::ray::Ray;

fn main() -> Result<(), EmbreeError> {
    // Embree's tutorials also set flush-to-zero / denormals-are-zero on tracing threads;
    // satrender does not (it measured no gain, see docs/performance.md, and Rust code
    // must not run with MXCSR changed behind the compiler's back).

    // A device is Embree's factory for scenes and geometries. Errors reported by Embree
    // come back as `Err(EmbreeError)` instead of a callback.
    let device = Device::new()?;
    let (major, minor, patch) = device.version();
    println!("Embree {major}.{minor}.{patch} (headers {})", embree::header_version());

    // One triangle in the z = 0 plane. The geometry copies the data into buffers it owns
    // (checking every index against the vertex count first).
    let vertices = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0)];
    let triangles = [[0, 1, 2]];
    let geometry = TriangleGeometry::new(&device, &vertices, &triangles)?;

    // Attach it (geometry id 0) and commit: this builds the BVH. The committed scene is
    // immutable and may be shared between threads.
    let mut scene = Scene::new(&device, SceneOptions::default())?;
    let geom_id = scene.attach(geometry)?;
    let scene = scene.commit()?;
    println!("committed a scene with geometry {geom_id}");

    // Two rays along +z from z = -1: through the triangle, and past its hypotenuse.
    for origin in [Vec3::new(0.33, 0.33, -1.0), Vec3::new(1.0, 1.0, -1.0)] {
        let ray = Ray::new(origin, Vec3::Z);
        match scene.intersect(&ray, false) {
            Some(hit) => println!(
                "ray from {origin}: found intersection on geometry {}, primitive {} at \
                 tfar={:.6} (u={:.2}, v={:.2}, Ng={})",
                hit.geom_id, hit.prim_id, hit.t, hit.u, hit.v, hit.ng
            ),
            None => println!("ray from {origin}: did not find any intersection"),
        }
    }
    Ok(())
}
