//! Triangle meshes handed to Embree from Rust-owned memory.

use super::device::Device;
use super::error::EmbreeError;
use super::sys;
use glam::Vec3;

/// A committed Embree triangle geometry that owns its vertex and index buffers.
///
/// Embree reads the buffers in place ("shared buffers") for as long as the geometry or a
/// scene it is attached to lives; owning them here and moving the geometry into the
/// [`super::Scene`] keeps them alive exactly that long (a `Vec`'s heap block does not
/// move when the `Vec` does).
pub struct TriangleGeometry {
    raw: sys::RTCGeometry,
    /// `x, y, z` per vertex plus one padding float: Embree may read the last vertex with
    /// a 16-byte SIMD load, i.e. 4 bytes past its end.
    vertices: Vec<f32>,
    indices: Vec<[u32; 3]>,
    device: Device,
}

// SAFETY: the geometry is fully built (committed) before it can be shared, and after that
// Embree only reads it; the owned buffers are never mutated.
unsafe impl Send for TriangleGeometry {}
// SAFETY: as above; `&TriangleGeometry` exposes only reads.
unsafe impl Sync for TriangleGeometry {}

impl Drop for TriangleGeometry {
    fn drop(&mut self) {
        // SAFETY: `raw` came from rtcNewGeometry and this is our only reference. A scene
        // it is attached to holds its own reference and is released before the geometry
        // (the scene owns the geometry), so Embree stops reading our buffers first.
        unsafe { sys::rtcReleaseGeometry(self.raw) };
    }
}

impl std::fmt::Debug for TriangleGeometry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TriangleGeometry")
            .field("vertices", &self.vertex_count())
            .field("triangles", &self.indices.len())
            .finish()
    }
}

impl TriangleGeometry {
    /// Copies `positions` and `indices` into Embree-ready buffers and commits the
    /// geometry. Every index is checked against `positions.len()` first: Embree does not
    /// bounds-check index buffers, so an out-of-range index must never reach it.
    pub fn new(
        device: &Device,
        positions: &[Vec3],
        indices: &[[u32; 3]],
    ) -> Result<Self, EmbreeError> {
        check_indices(positions.len(), indices)?;
        let vertex_count = u32::try_from(positions.len())
            .map_err(|_| EmbreeError::invalid_argument("more than 2^32-1 vertices"))?;
        let triangle_count = u32::try_from(indices.len())
            .map_err(|_| EmbreeError::invalid_argument("more than 2^32-1 triangles"))?;

        let mut vertices = Vec::with_capacity(3 * positions.len() + 1);
        for p in positions {
            vertices.extend_from_slice(&[p.x, p.y, p.z]);
        }
        vertices.push(0.0);
        let indices = indices.to_vec();

        // SAFETY: the device handle is live for the duration of the call.
        let raw = unsafe { sys::rtcNewGeometry(device.raw(), sys::RTC_GEOMETRY_TYPE_TRIANGLE) };
        device.check("rtcNewGeometry")?;
        if raw.is_null() {
            return Err(EmbreeError::invalid_argument("rtcNewGeometry returned null"));
        }
        // From here on Drop releases `raw`, also on the error paths below.
        let geometry = Self { raw, vertices, indices, device: device.clone() };

        // Both buffers are owned by `geometry`, which Embree's geometry never outlives
        // (see Drop); the vertex buffer holds `3 * vertex_count + 1` floats, so
        // `vertex_count` 12-byte items plus the 4 padding bytes of a 16-byte load are in
        // bounds; the index buffer holds `triangle_count` 12-byte items, each checked to
        // be `< vertex_count`; both are 4-byte aligned as Embree requires.
        let vertex_ptr = geometry.vertices.as_ptr().cast();
        let index_ptr = geometry.indices.as_ptr().cast();
        geometry.share_buffer(
            sys::RTC_BUFFER_TYPE_VERTEX,
            sys::RTC_FORMAT_FLOAT3,
            vertex_ptr,
            vertex_count as usize,
            "rtcSetSharedGeometryBuffer(vertex)",
        )?;
        geometry.share_buffer(
            sys::RTC_BUFFER_TYPE_INDEX,
            sys::RTC_FORMAT_UINT3,
            index_ptr,
            triangle_count as usize,
            "rtcSetSharedGeometryBuffer(index)",
        )?;
        Ok(geometry)
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        (self.vertices.len() - 1) / 3
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len()
    }

    /// Sets the build quality and commits the geometry (Embree requires a commit before
    /// the geometry is attached to a scene).
    pub(crate) fn commit(&self, quality: sys::RTCBuildQuality) -> Result<(), EmbreeError> {
        // SAFETY: `raw` is live and not attached to a committed scene yet.
        unsafe {
            sys::rtcSetGeometryBuildQuality(self.raw, quality);
            sys::rtcCommitGeometry(self.raw);
        }
        self.device.check("rtcCommitGeometry")
    }

    /// Hands Embree a buffer of `count` 12-byte items that `self` owns.
    ///
    /// Only called from [`Self::new`] with `self.vertices` (padded for a 16-byte load of
    /// the last item) or `self.indices` (every index already checked in range).
    fn share_buffer(
        &self,
        kind: sys::RTCBufferType,
        format: sys::RTCFormat,
        data: *const std::ffi::c_void,
        count: usize,
        what: &str,
    ) -> Result<(), EmbreeError> {
        // SAFETY: `raw` is live; `data` points into a buffer owned by `self` (which the
        // Embree geometry never outlives, see Drop) holding `count` 12-byte items plus,
        // for vertices, the padding of a 16-byte load; both buffers are 4-byte aligned.
        unsafe {
            sys::rtcSetSharedGeometryBuffer(self.raw, kind, 0, format, data, 0, 12, count);
        }
        self.device.check(what)
    }

    pub(crate) fn raw(&self) -> sys::RTCGeometry {
        self.raw
    }

    pub(crate) fn device(&self) -> &Device {
        &self.device
    }
}

/// Rejects any index `>= vertex_count` (the same rule as [`crate::accel::validate_meshes`],
/// with a message in terms of one geometry).
fn check_indices(vertex_count: usize, indices: &[[u32; 3]]) -> Result<(), EmbreeError> {
    for (t, tri) in indices.iter().enumerate() {
        if let Some(&bad) = tri.iter().find(|&&i| i as usize >= vertex_count) {
            return Err(EmbreeError::invalid_argument(format!(
                "triangle {t} uses vertex {bad}, but the geometry has {vertex_count} vertices"
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pads_vertex_buffer_for_16_byte_loads() {
        let d = Device::new().unwrap();
        let g = TriangleGeometry::new(&d, &[Vec3::ZERO, Vec3::X, Vec3::Y], &[[0, 1, 2]]).unwrap();
        assert_eq!(g.vertices.len() * 4, 3 * 12 + 4);
        assert_eq!((g.vertex_count(), g.triangle_count()), (3, 1));
    }

    #[test]
    fn rejects_every_out_of_range_index_position() {
        let d = Device::new().unwrap();
        let pos = [Vec3::ZERO, Vec3::X, Vec3::Y];
        for tri in [[3, 1, 2], [0, 7, 2], [0, 1, u32::MAX]] {
            let e = TriangleGeometry::new(&d, &pos, &[[0, 1, 2], tri]).unwrap_err();
            assert_eq!(e.code, EmbreeError::INVALID_ARGUMENT);
            assert!(e.message.contains("triangle 1 uses vertex"), "{e}");
            assert!(e.message.contains("has 3 vertices"), "{e}");
        }
    }

    #[test]
    fn empty_mesh_is_valid() {
        let d = Device::new().unwrap();
        let g = TriangleGeometry::new(&d, &[], &[]).unwrap();
        assert_eq!((g.vertex_count(), g.triangle_count()), (0, 0));
    }
}
