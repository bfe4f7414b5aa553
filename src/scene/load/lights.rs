//! `KHR_lights_punctual`: directional (lux), point and spot (candela) lights placed
//! by their nodes. Lights shine down their node's local -Z.

use super::error::{Diag, SceneError};
use super::nodes::Placed;
use crate::scene::{Light, LightKind};
use glam::Vec3;
use gltf::json::extensions::scene::khr_lights_punctual::Type;
use gltf::json::validation::Checked;
use gltf::json::Root;

/// Every light instanced by a placed node, in node order.
pub(crate) fn lights(
    root: &Root,
    placed: &[Placed],
    diag: &Diag,
) -> Result<Vec<Light>, SceneError> {
    let defined = root
        .extensions
        .as_ref()
        .and_then(|e| e.khr_lights_punctual.as_ref())
        .map_or(&[][..], |l| l.lights.as_slice());
    let mut out = Vec::new();
    for p in placed {
        let node = &root.nodes[p.node];
        let Some(i) = node
            .extensions
            .as_ref()
            .and_then(|e| e.khr_lights_punctual.as_ref())
            .map(|l| l.light.value())
        else {
            continue;
        };
        let l = defined.get(i).ok_or_else(|| {
            diag.json(
                format!("nodes[{}].extensions.KHR_lights_punctual.light", p.node),
                format!("light {i} does not exist ({} lights)", defined.len()),
            )
        })?;
        let path = format!("extensions.KHR_lights_punctual.lights[{i}]");
        let kind = match l.type_ {
            Checked::Valid(Type::Directional) => LightKind::Directional,
            Checked::Valid(Type::Point) => LightKind::Point,
            Checked::Valid(Type::Spot) => {
                let s = l.spot.as_ref().ok_or_else(|| {
                    diag.json(format!("{path}.spot"), "spot light has no spot object")
                })?;
                let ok = s.inner_cone_angle >= 0.0
                    && s.inner_cone_angle < s.outer_cone_angle
                    && s.outer_cone_angle <= std::f32::consts::FRAC_PI_2;
                if !ok {
                    return Err(diag.json(
                        format!("{path}.spot"),
                        "cone angles need 0 <= innerConeAngle < outerConeAngle <= pi/2",
                    ));
                }
                LightKind::Spot {
                    inner_cone_angle: s.inner_cone_angle,
                    outer_cone_angle: s.outer_cone_angle,
                }
            }
            Checked::Invalid => {
                return Err(diag.json(format!("{path}.type"), "must be directional, point or spot"))
            }
        };
        let color = Vec3::from_array(l.color);
        if !color.is_finite()
            || !l.intensity.is_finite()
            || l.range.is_some_and(|r| !(r > 0.0 && r.is_finite()))
        {
            return Err(diag.json(path, "colour, intensity and range must be finite (range > 0)"));
        }
        let direction = p.world.transform_vector3(-Vec3::Z).try_normalize().unwrap_or(-Vec3::Z);
        out.push(Light {
            name: l
                .name
                .clone()
                .or_else(|| node.name.clone())
                .unwrap_or_else(|| format!("lights[{i}]")),
            kind,
            color,
            intensity: l.intensity,
            range: l.range,
            position: p.world.w_axis.truncate(),
            direction,
        });
    }
    Ok(out)
}
