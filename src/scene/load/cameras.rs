//! Cameras (spec 3.10): perspective and orthographic projections placed by their
//! nodes. A file without cameras gets none here: the default view is chosen, with every
//! other camera decision, in `crate::camera::choose`.

use super::error::{Diag, SceneError};
use super::nodes::Placed;
use crate::scene::{Projection, SceneCamera};
use glam::{Mat4, Vec3};
use gltf::json::camera::Type;
use gltf::json::validation::Checked;
use gltf::json::Root;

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

#[cfg(test)]
mod tests {
    use super::*;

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
