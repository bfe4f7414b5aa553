//! Cameras and per-pixel ray bundles (centre + four corners).
//!
//! Raster space: pixel `(x, y)` covers `[x, x+1) x [y, y+1)`, `y` grows downwards.
//! A pixel's [`RayBundle`] is the ray through its centre `(x+0.5, y+0.5)` followed by
//! the rays through its corners `(x, y)`, `(x+1, y)`, `(x+1, y+1)`, `(x, y+1)` (the
//! order [`crate::footprint::from_bundle`] expects). Camera conventions are glTF's
//! (spec section 3.10): the camera looks down its local -Z with +Y up.
//!
//! Every ray is a pure function of its raster position, so a corner shared by four
//! pixels is the bit-identical ray whichever pixel asks; the renderer's shared-corner
//! grid ([`crate::render::trace`]) relies on that to trace each corner once.
//!
//! This module only says where rays go (cameras, bundles, sample positions); tracing
//! them and laying them out in memory is the renderer's ([`crate::render::layout`]).

pub mod choose;
pub(crate) mod samples;

use crate::footprint::CameraSpread;
use crate::ray::Ray;
use crate::scene::{Projection, SceneCamera};
use glam::{Mat4, Vec2, Vec3};

/// The five rays of one pixel (or sub-pixel sample): centre, then corners in raster order.
pub type RayBundle = [Ray; 5];

/// Raster offsets of a bundle's rays from the pixel's top-left corner, for a full pixel.
pub const BUNDLE_OFFSETS: [Vec2; 5] = [
    Vec2::new(0.5, 0.5),
    Vec2::new(0.0, 0.0),
    Vec2::new(1.0, 0.0),
    Vec2::new(1.0, 1.0),
    Vec2::new(0.0, 1.0),
];

/// How rays leave the camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CameraModel {
    /// Pinhole camera; `tan_half_fov_y = tan(yfov / 2)`.
    Perspective {
        /// Tangent of half the vertical field of view.
        tan_half_fov_y: f32,
    },
    /// Parallel rays; the view volume is `2 * xmag` by `2 * ymag` world units.
    Orthographic {
        /// Half height of the view volume (the image's width follows its aspect).
        ymag: f32,
    },
}

/// A camera fixed to an image resolution.
#[derive(Clone, Debug)]
pub struct Camera {
    /// Projection model.
    pub model: CameraModel,
    /// Rigid camera-to-world transform.
    pub camera_to_world: Mat4,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Near clipping distance along the view axis.
    pub znear: f32,
    /// Far clipping distance along the view axis (`f32::INFINITY` for none).
    pub zfar: f32,
    origin: Vec3,
    right: Vec3,
    up: Vec3,
    forward: Vec3,
    /// Half extents of the image plane at distance 1 (perspective) or in world units
    /// (orthographic): x, y.
    half: Vec2,
}

/// Image width and height derived from optional CLI values and a camera's aspect ratio.
///
/// Both given: used as they are (square pixels; the camera's aspect ratio, if any, is
/// then overridden, since glTF leaves the mismatch to the client). One given: the other
/// follows `aspect` (width / height). Neither: 640 wide.
pub fn resolve_resolution(width: Option<u32>, height: Option<u32>, aspect: f32) -> (u32, u32) {
    let aspect = if aspect.is_finite() && aspect > 0.0 { aspect } else { 16.0 / 9.0 };
    let round = |v: f32| (v.round() as u32).max(1);
    match (width, height) {
        (Some(w), Some(h)) => (w.max(1), h.max(1)),
        (Some(w), None) => (w.max(1), round(w as f32 / aspect)),
        (None, Some(h)) => (round(h as f32 * aspect), h.max(1)),
        (None, None) => (640, round(640.0 / aspect)),
    }
}

/// The aspect ratio a scene camera asks for, if it fixes one.
pub fn camera_aspect(camera: &SceneCamera) -> Option<f32> {
    match camera.projection {
        Projection::Perspective { aspect_ratio, .. } => aspect_ratio,
        Projection::Orthographic { xmag, ymag, .. } => {
            let a = xmag.abs() / ymag.abs();
            (a.is_finite() && a > 0.0).then_some(a)
        }
    }
}

impl Camera {
    /// A camera from the scene's glTF camera at `width` x `height` pixels.
    ///
    /// The vertical extent (yfov or ymag) is kept and the horizontal one follows the
    /// image's aspect ratio, so pixels stay square.
    pub fn from_scene(camera: &SceneCamera, width: u32, height: u32) -> Self {
        let (model, znear, zfar) = match camera.projection {
            Projection::Perspective { yfov, znear, zfar, .. } => {
                // Clamped (with a warning) by `choose::choose_camera`.
                let yfov = choose::usable_yfov(yfov).0;
                (
                    CameraModel::Perspective { tan_half_fov_y: (0.5 * yfov).tan() },
                    znear,
                    zfar.unwrap_or(f32::INFINITY),
                )
            }
            Projection::Orthographic { ymag, znear, zfar, .. } => {
                let ymag = if ymag.is_finite() && ymag.abs() > 0.0 { ymag.abs() } else { 1.0 };
                (CameraModel::Orthographic { ymag }, znear, zfar)
            }
        };
        Self::new(model, camera.camera_to_world, width, height, znear, zfar)
    }

    /// A camera from its parts.
    pub fn new(
        model: CameraModel,
        camera_to_world: Mat4,
        width: u32,
        height: u32,
        znear: f32,
        zfar: f32,
    ) -> Self {
        let width = width.max(1);
        let height = height.max(1);
        let aspect = width as f32 / height as f32;
        let half_y = match model {
            CameraModel::Perspective { tan_half_fov_y } => tan_half_fov_y,
            CameraModel::Orthographic { ymag } => ymag,
        };
        let znear = if znear.is_finite() && znear >= 0.0 { znear } else { 0.0 };
        let zfar = if zfar.is_nan() || zfar <= znear { f32::INFINITY } else { zfar };
        Self {
            model,
            camera_to_world,
            width,
            height,
            znear,
            zfar,
            origin: camera_to_world.transform_point3(Vec3::ZERO),
            right: camera_to_world.transform_vector3(Vec3::X).normalize_or(Vec3::X),
            up: camera_to_world.transform_vector3(Vec3::Y).normalize_or(Vec3::Y),
            forward: camera_to_world.transform_vector3(-Vec3::Z).normalize_or(-Vec3::Z),
            half: Vec2::new(half_y * aspect, half_y),
        }
    }

    /// The world-to-camera matrix (for EXR metadata).
    pub fn world_to_camera(&self) -> Mat4 {
        self.camera_to_world.inverse()
    }

    /// Unit viewing direction (the camera's -Z in world space).
    pub fn forward(&self) -> Vec3 {
        self.forward
    }

    /// The ray through raster position `p`.
    ///
    /// Perspective rays start at the eye with a direction whose component along the
    /// view axis is exactly 1, so a hit's `t` is its camera-space depth; orthographic
    /// rays have unit direction, so `t` is depth too. `[tnear, tfar]` is the glTF
    /// near/far range.
    pub fn ray(&self, p: Vec2) -> Ray {
        let ndc =
            Vec2::new(2.0 * p.x / self.width as f32 - 1.0, 1.0 - 2.0 * p.y / self.height as f32)
                * self.half;
        match self.model {
            CameraModel::Perspective { .. } => {
                let dir = self.forward + self.right * ndc.x + self.up * ndc.y;
                Ray::segment(self.origin, dir, self.znear, self.zfar)
            }
            CameraModel::Orthographic { .. } => {
                let org = self.origin + self.right * ndc.x + self.up * ndc.y;
                Ray::segment(org, self.forward, self.znear, self.zfar)
            }
        }
    }

    /// The bundle of pixel `(x, y)`.
    pub fn bundle(&self, x: u32, y: u32) -> RayBundle {
        let o = Vec2::new(x as f32, y as f32);
        BUNDLE_OFFSETS.map(|d| self.ray(o + d))
    }

    /// The bundle of a sub-pixel sample: centre ray through raster point `center`,
    /// corner rays through the corners of the `size`-sided box around it.
    pub fn sub_bundle(&self, center: Vec2, size: Vec2) -> RayBundle {
        let h = 0.5 * size;
        [
            self.ray(center),
            self.ray(center + Vec2::new(-h.x, -h.y)),
            self.ray(center + Vec2::new(h.x, -h.y)),
            self.ray(center + Vec2::new(h.x, h.y)),
            self.ray(center + Vec2::new(-h.x, h.y)),
        ]
    }

    /// How wide one pixel (scaled by `scale`, for sub-pixel samples) is, for the
    /// footprint's last-resort approximation.
    pub fn spread(&self, scale: f32) -> CameraSpread {
        let per_pixel = 2.0 * self.half.y / self.height as f32 * scale;
        match self.model {
            CameraModel::Perspective { .. } => {
                CameraSpread { pixel_size: 0.0, pixel_angle: per_pixel.atan() }
            }
            CameraModel::Orthographic { .. } => {
                CameraSpread { pixel_size: per_pixel, pixel_angle: 0.0 }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn persp(w: u32, h: u32) -> Camera {
        Camera::new(
            CameraModel::Perspective { tan_half_fov_y: 1.0 },
            Mat4::IDENTITY,
            w,
            h,
            0.0,
            f32::INFINITY,
        )
    }

    #[test]
    fn perspective_rays_follow_gltf_axes() {
        let c = persp(4, 2);
        // Centre of the image looks down -Z.
        let r = c.ray(Vec2::new(2.0, 1.0));
        assert_eq!(r.dir, Vec3::new(0.0, 0.0, -1.0));
        // Top-left corner: -X (left), +Y (up); aspect 2 widens x.
        let r = c.ray(Vec2::ZERO);
        assert_eq!(r.dir, Vec3::new(-2.0, 1.0, -1.0));
        let b = c.bundle(0, 0);
        assert_eq!(b[1], r);
        assert_eq!(b[3], c.ray(Vec2::new(1.0, 1.0)));
    }

    #[test]
    fn orthographic_rays_are_parallel() {
        let c = Camera::new(
            CameraModel::Orthographic { ymag: 2.0 },
            Mat4::from_translation(Vec3::new(0.0, 0.0, 5.0)),
            2,
            2,
            0.1,
            100.0,
        );
        let r = c.ray(Vec2::ZERO);
        assert_eq!(r.dir, -Vec3::Z);
        assert_eq!(r.org, Vec3::new(-2.0, 2.0, 5.0));
        assert_eq!((r.tnear, r.tfar), (0.1, 100.0));
        assert_eq!(c.spread(1.0).pixel_size, 2.0);
    }

    #[test]
    fn shared_corners_are_bit_identical() {
        let c = persp(7, 5);
        assert_eq!(c.bundle(2, 3)[3], c.bundle(3, 4)[1]);
        assert_eq!(c.bundle(2, 3)[2], c.bundle(3, 3)[1]);
    }

    #[test]
    fn resolution_follows_aspect() {
        assert_eq!(resolve_resolution(Some(100), None, 2.0), (100, 50));
        assert_eq!(resolve_resolution(None, Some(100), 2.0), (200, 100));
        assert_eq!(resolve_resolution(Some(3), Some(4), 2.0), (3, 4));
    }
}
