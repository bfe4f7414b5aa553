//! Cameras (spec 3.10): perspective and orthographic projections placed by their
//! nodes, and a default camera that frames the scene when the file has none.

use super::error::{Diag, SceneError};
use super::nodes::Placed;
use crate::scene::{Aabb, Projection, SceneCamera};
use glam::{Mat4, Vec3};
use gltf::json::camera::Type;
use gltf::json::validation::Checked;
use gltf::json::Root;

/// Name given to the camera made up when the file has none.
pub const DEFAULT_CAMERA_NAME: &str = "default (frames the scene)";
/// Vertical field of view of the default camera: 45 degrees.
const DEFAULT_YFOV: f32 = std::f32::consts::FRAC_PI_4;

/// The rigid part of `m`: its axes orthonormalised (Gram-Schmidt from -Z, the view
/// direction, then +Y), scale removed, translation kept.
fn rigid(m: Mat4) -> Mat4 {
    let back = m.z_axis.truncate().try_normalize().unwrap_or(Vec3::Z);
    let up0 = m.y_axis.truncate();
    let up = (up0 - back * up0.dot(back))
        .try_normalize()
        .unwrap_or_else(|| back.any_orthonormal_vector());
    let right = up.cross(back);
    Mat4::from_cols(right.extend(0.0), up.extend(0.0), back.extend(0.0), m.w_axis)
}

fn projection(root: &Root, index: usize, diag: &Diag) -> Result<Projection, SceneError> {
    let cam = &root.cameras[index];
    let path = format!("cameras[{index}]");
    let positive = |v: f32| v.is_finite() && v > 0.0;
    match cam.type_ {
        Checked::Valid(Type::Perspective) => {
            let p = cam.perspective.as_ref().ok_or_else(|| {
                diag.json(
                    format!("{path}.perspective"),
                    "perspective camera has no perspective object",
                )
            })?;
            if !(positive(p.yfov) && p.yfov < std::f32::consts::PI) {
                return Err(diag.json(
                    format!("{path}.perspective.yfov"),
                    format!("yfov {} must be in (0, pi)", p.yfov),
                ));
            }
            if !positive(p.znear)
                || p.aspect_ratio.is_some_and(|a| !positive(a))
                || p.zfar.is_some_and(|f| f.is_nan() || f <= p.znear)
            {
                return Err(diag.json(
                    format!("{path}.perspective"),
                    "needs znear > 0, zfar > znear and aspectRatio > 0",
                ));
            }
            Ok(Projection::Perspective {
                yfov: p.yfov,
                aspect_ratio: p.aspect_ratio,
                znear: p.znear,
                zfar: p.zfar,
            })
        }
        Checked::Valid(Type::Orthographic) => {
            let o = cam.orthographic.as_ref().ok_or_else(|| {
                diag.json(
                    format!("{path}.orthographic"),
                    "orthographic camera has no orthographic object",
                )
            })?;
            let ok = o.xmag.is_finite()
                && o.ymag.is_finite()
                && o.xmag != 0.0
                && o.ymag != 0.0
                && o.znear.is_finite()
                && o.znear >= 0.0
                && o.zfar.is_finite()
                && o.zfar > o.znear;
            if !ok {
                return Err(diag.json(
                    format!("{path}.orthographic"),
                    "needs non-zero xmag and ymag, znear >= 0 and zfar > znear",
                ));
            }
            Ok(Projection::Orthographic {
                xmag: o.xmag.abs(),
                ymag: o.ymag.abs(),
                znear: o.znear,
                zfar: o.zfar,
            })
        }
        Checked::Invalid => {
            Err(diag.json(format!("{path}.type"), "must be 'perspective' or 'orthographic'"))
        }
    }
}

/// Every camera instanced by a placed node, in node order.
pub(crate) fn cameras(
    root: &Root,
    placed: &[Placed],
    diag: &Diag,
) -> Result<Vec<SceneCamera>, SceneError> {
    let mut out = Vec::new();
    for p in placed {
        let node = &root.nodes[p.node];
        let Some(c) = node.camera else { continue };
        let c = c.value();
        if c >= root.cameras.len() {
            return Err(diag.json(
                format!("nodes[{}].camera", p.node),
                format!("camera {c} does not exist ({} cameras)", root.cameras.len()),
            ));
        }
        let name = root.cameras[c]
            .name
            .clone()
            .or_else(|| node.name.clone())
            .unwrap_or_else(|| format!("cameras[{c}]"));
        out.push(SceneCamera {
            name,
            projection: projection(root, c, diag)?,
            camera_to_world: rigid(p.world),
        });
    }
    Ok(out)
}

/// A perspective camera on the +Z side of `bounds` looking down -Z at its centre,
/// far enough that the bounding sphere fits the 45-degree vertical field of view.
pub fn framing_camera(bounds: &Aabb) -> SceneCamera {
    let (center, radius) = if bounds.is_empty() {
        (Vec3::ZERO, 1.0)
    } else {
        (bounds.center(), (bounds.diagonal() * 0.5).max(1e-3))
    };
    // The sphere touches the view cone when distance * sin(yfov / 2) = radius.
    let distance = radius / (DEFAULT_YFOV * 0.5).sin();
    let eye = center + Vec3::Z * distance;
    SceneCamera {
        name: DEFAULT_CAMERA_NAME.to_owned(),
        projection: Projection::Perspective {
            yfov: DEFAULT_YFOV,
            aspect_ratio: None,
            znear: (distance - radius).max(distance * 1e-3),
            zfar: Some(distance + radius * 2.0),
        },
        camera_to_world: Mat4::from_translation(eye),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn framing_camera_sees_the_whole_box() {
        let b = Aabb { min: Vec3::new(-1.0, -2.0, -3.0), max: Vec3::new(3.0, 2.0, 1.0) };
        let cam = framing_camera(&b);
        let eye = cam.camera_to_world.w_axis.truncate();
        for corner in 0..8 {
            let p = Vec3::new(
                if corner & 1 == 0 { b.min.x } else { b.max.x },
                if corner & 2 == 0 { b.min.y } else { b.max.y },
                if corner & 4 == 0 { b.min.z } else { b.max.z },
            );
            let d = p - eye;
            // Inside the 45-degree cone around -Z.
            let angle = d.angle_between(-Vec3::Z);
            assert!(angle <= DEFAULT_YFOV * 0.5 + 1e-4, "corner {p} at {angle}");
        }
    }

    #[test]
    fn rigid_removes_scale() {
        let m = Mat4::from_scale_rotation_translation(
            Vec3::splat(3.0),
            glam::Quat::from_rotation_y(0.5),
            Vec3::X,
        );
        let r = rigid(m);
        let expect = Mat4::from_rotation_translation(glam::Quat::from_rotation_y(0.5), Vec3::X);
        assert!(r.abs_diff_eq(expect, 1e-5), "{r} vs {expect}");
    }
}
