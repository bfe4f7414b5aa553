//! Interim primary-ray generator, used only until `crate::camera` lands in main.
//!
//! It follows the camera module's conventions (raster pixel `(x, y)` covers
//! `[x, x+1) x [y, y+1)`, y down; glTF cameras look down local -Z; bundle order centre,
//! then corners `(x, y)`, `(x+1, y)`, `(x+1, y+1)`, `(x, y+1)`) and its method names, so
//! the switch is a change of `use`. Every ray is a pure function of its raster position,
//! which the shared-corner order relies on.

use crate::ray::Ray;
use crate::scene::{Aabb, Projection, SceneCamera};
use glam::{Mat4, Vec2, Vec3};

/// A pinhole camera at a fixed resolution.
#[derive(Clone, Debug)]
pub struct Camera {
    origin: Vec3,
    right: Vec3,
    up: Vec3,
    forward: Vec3,
    half: Vec2,
    width: u32,
    height: u32,
    znear: f32,
}

impl Camera {
    /// The scene's perspective camera (an orthographic one is framed instead).
    pub fn from_scene(camera: &SceneCamera, width: u32, height: u32) -> Self {
        match camera.projection {
            Projection::Perspective { yfov, znear, .. } => {
                Self::new(camera.camera_to_world, (0.5 * yfov).tan(), width, height, znear)
            }
            Projection::Orthographic { .. } => Self::framing(&Aabb::EMPTY, width, height),
        }
    }

    /// A 40 degree camera in front of and slightly above `bounds`, framing them.
    pub fn framing(bounds: &Aabb, width: u32, height: u32) -> Self {
        let (center, radius) = if bounds.is_empty() || !bounds.diagonal().is_finite() {
            (Vec3::ZERO, 1.0)
        } else {
            (bounds.center(), (0.5 * bounds.diagonal()).max(1e-6))
        };
        let half_fov = 20f32.to_radians();
        let distance = radius / half_fov.sin() * 1.05;
        let eye = center + Vec3::new(0.0, 0.25, 1.0).normalize() * distance;
        let to_world = glam::camera::rh::view::look_at_mat4(eye, center, Vec3::Y).inverse();
        Self::new(to_world, half_fov.tan(), width, height, (distance - radius).max(0.0) * 0.5)
    }

    fn new(to_world: Mat4, tan_half_y: f32, width: u32, height: u32, znear: f32) -> Self {
        let (width, height) = (width.max(1), height.max(1));
        Self {
            origin: to_world.transform_point3(Vec3::ZERO),
            right: to_world.transform_vector3(Vec3::X).normalize_or(Vec3::X),
            up: to_world.transform_vector3(Vec3::Y).normalize_or(Vec3::Y),
            forward: to_world.transform_vector3(-Vec3::Z).normalize_or(-Vec3::Z),
            half: Vec2::new(tan_half_y * width as f32 / height as f32, tan_half_y),
            width,
            height,
            znear: if znear.is_finite() && znear > 0.0 { znear } else { 0.0 },
        }
    }

    /// The ray through raster position `p`.
    pub fn ray(&self, p: Vec2) -> Ray {
        let ndc =
            Vec2::new(2.0 * p.x / self.width as f32 - 1.0, 1.0 - 2.0 * p.y / self.height as f32)
                * self.half;
        let dir = self.forward + self.right * ndc.x + self.up * ndc.y;
        Ray::segment(self.origin, dir, self.znear, f32::INFINITY)
    }

    /// The bundle of pixel `(x, y)`: centre, then the four corners.
    pub fn bundle(&self, x: u32, y: u32) -> [Ray; 5] {
        let o = Vec2::new(x as f32, y as f32);
        [Vec2::new(0.5, 0.5), Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y].map(|d| self.ray(o + d))
    }
}
