//! Instances of a committed scene (`RTC_GEOMETRY_TYPE_INSTANCE`, Embree's
//! `rtcore_geometry.h` instance calls): the two-level structure's placements.
//!
//! An [`InstanceGeometry`] holds the instanced [`CommittedScene`] by `Arc`, so a mesh's
//! scene lives as long as any instance of it, and Embree reads it in place: the mesh is
//! stored once however many instances place it. A ray that hits through an instance
//! reports the top-level geometry id of the instance in `instID[0]` (the wrapper's
//! [`crate::ray::Hit::inst_id`]), and the instanced geometry's id and primitive in
//! `geomID`/`primID`; the barycentrics and `t` are those of the object-space ray,
//! and the geometric normal `Ng` is left in object space.

use super::device::Device;
use super::error::EmbreeError;
use super::scene::CommittedScene;
use super::sys;
use glam::Mat4;
use std::sync::Arc;

/// A committed Embree instance geometry placing a committed scene with an affine
/// transform.
pub struct InstanceGeometry {
    raw: sys::RTCGeometry,
    /// The instanced scene, kept alive while Embree may trace into it.
    instanced: Arc<CommittedScene>,
    device: Device,
}

// SAFETY: the geometry is committed in `new`, before it can be shared, and Embree only
// reads it afterwards; the instanced scene is itself Send + Sync.
unsafe impl Send for InstanceGeometry {}
// SAFETY: as above; `&InstanceGeometry` exposes only reads.
unsafe impl Sync for InstanceGeometry {}

impl Drop for InstanceGeometry {
    fn drop(&mut self) {
        // SAFETY: `raw` came from rtcNewGeometry and this is our only reference. A scene
        // it is attached to holds its own reference (and is released first, since the
        // scene owns this value); the instanced scene in `self.instanced` drops after.
        unsafe { sys::rtcReleaseGeometry(self.raw) };
    }
}

impl std::fmt::Debug for InstanceGeometry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("InstanceGeometry")
            .field("instanced_triangles", &self.instanced.triangle_count())
            .finish()
    }
}

impl InstanceGeometry {
    /// An instance of `instanced` placed by the object-to-world transform `to_world`
    /// (affine; its last row is ignored), committed and ready to attach. `instanced`
    /// must come from `device` (Embree rejects scenes of another device).
    pub fn new(
        device: &Device,
        instanced: Arc<CommittedScene>,
        to_world: Mat4,
    ) -> Result<Self, EmbreeError> {
        if !to_world.is_finite() {
            return Err(EmbreeError::invalid_argument("instance transform is not finite"));
        }
        // SAFETY: the device handle is live for the call.
        let raw = unsafe { sys::rtcNewGeometry(device.raw(), sys::RTC_GEOMETRY_TYPE_INSTANCE) };
        device.check("rtcNewGeometry(instance)")?;
        if raw.is_null() {
            return Err(EmbreeError::invalid_argument("rtcNewGeometry returned null"));
        }
        // From here on Drop releases `raw`, also on the error paths below.
        let mut geometry = Self { raw, instanced, device: device.clone() };
        // SAFETY: `raw` is a live instance geometry not yet attached; the instanced scene
        // is committed and alive (held by `geometry`).
        unsafe { sys::rtcSetGeometryInstancedScene(raw, geometry.instanced.raw()) };
        device.check("rtcSetGeometryInstancedScene")?;
        geometry.set_transform(to_world)?;
        Ok(geometry)
    }

    /// Places the instance by `to_world` (affine; its last row is ignored) and commits
    /// the geometry. A scene it is attached to sees the change at its next commit.
    pub(crate) fn set_transform(&mut self, to_world: Mat4) -> Result<(), EmbreeError> {
        if !to_world.is_finite() {
            return Err(EmbreeError::invalid_argument("instance transform is not finite"));
        }
        // 3x4 column-major: the first three columns of the linear part, then the
        // translation (glam's Mat4 is column-major too).
        let m = to_world.to_cols_array();
        let xfm: [f32; 12] =
            [m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10], m[12], m[13], m[14]];
        // SAFETY: `raw` is a live instance geometry and `&mut self` means no thread
        // traces a scene through it now (a committed scene holding it is borrowed
        // mutably by its only caller, see `CommittedScene::retransform_instances`);
        // `xfm` holds the 12 floats RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR reads and Embree
        // copies them during the call.
        unsafe {
            sys::rtcSetGeometryTransform(
                self.raw,
                0,
                sys::RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR,
                xfm.as_ptr().cast(),
            );
            sys::rtcCommitGeometry(self.raw);
        }
        self.device.check("rtcSetGeometryTransform")
    }

    /// Triangles the instance places (those of the instanced scene).
    pub fn triangle_count(&self) -> usize {
        self.instanced.triangle_count()
    }

    pub(crate) fn raw(&self) -> sys::RTCGeometry {
        self.raw
    }

    pub(crate) fn device(&self) -> &Device {
        &self.device
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::embree::{Scene, SceneOptions, TriangleGeometry};
    use crate::ray::Ray;
    use glam::{Quat, Vec3};

    /// Two instances of one committed triangle: hits report the instance's top-level id
    /// in `inst_id`, the instanced geometry and primitive, the object-space `t` and
    /// barycentrics (equal to the world ray's), and `Ng` in object space.
    #[test]
    fn hits_through_instances_name_the_instance() {
        let d = Device::new().unwrap();
        let mut bottom = Scene::new(&d, SceneOptions::default()).unwrap();
        let tri = [Vec3::ZERO, Vec3::X, Vec3::Y];
        bottom.attach(TriangleGeometry::new(&d, &tri, &[[0, 1, 2]]).unwrap()).unwrap();
        let bottom = Arc::new(bottom.commit().unwrap());
        let mut top = Scene::new(&d, SceneOptions::default()).unwrap();
        let shift = Mat4::from_translation(Vec3::new(5.0, 0.0, 0.0));
        let turn = Mat4::from_scale_rotation_translation(
            Vec3::new(-2.0, 2.0, 2.0),
            Quat::from_rotation_z(0.5),
            Vec3::new(-5.0, 0.0, 0.0),
        );
        for m in [shift, turn] {
            let inst = InstanceGeometry::new(&d, Arc::clone(&bottom), m).unwrap();
            assert_eq!(inst.triangle_count(), 1);
            top.attach_instance(inst).unwrap();
        }
        let top = top.commit().unwrap();
        assert_eq!(top.triangle_count(), 2);
        for (k, m) in [shift, turn].iter().enumerate() {
            let (u, v) = (0.25, 0.5);
            let p = m.transform_point3(tri[0] * (1.0 - u - v) + tri[1] * u + tri[2] * v);
            let ray = Ray::new(p + Vec3::new(0.0, 0.0, 3.0), Vec3::new(0.0, 0.0, -1.5));
            let hit = top.intersect(&ray, false).expect("instance hit");
            assert_eq!((hit.inst_id, hit.geom_id, hit.prim_id), (k as u32, 0, 0));
            assert!((hit.t - 2.0).abs() < 1e-5, "{hit:?}");
            assert!((hit.u - u).abs() < 1e-5 && (hit.v - v).abs() < 1e-5, "{hit:?}");
            assert!((hit.ng.normalize() - Vec3::Z).length() < 1e-5, "object-space Ng: {hit:?}");
        }
    }

    #[test]
    fn non_finite_transforms_are_refused() {
        let d = Device::new().unwrap();
        let s = Arc::new(Scene::new(&d, SceneOptions::default()).unwrap().commit().unwrap());
        let bad = Mat4::from_translation(Vec3::new(f32::NAN, 0.0, 0.0));
        assert!(InstanceGeometry::new(&d, s, bad).is_err());
    }
}
