//! Animations (spec 3.11) evaluated at one time: each channel's sampler interpolated
//! (STEP, LINEAR with quaternion slerp, CUBICSPLINE as in the spec's appendix C),
//! giving the node TRS and morph weights that override the file's static values.
//!
//! Times outside a sampler's keyframes are clamped to its first or last keyframe (the
//! spec leaves this to the implementation; a fixed `--time` should not wrap around).

use super::accessor::{AccessorSource, Semantic};
use super::error::{Diag, SceneError};
use glam::{Quat, Vec3};
use gltf::json::animation::{Interpolation, Property};
use gltf::json::validation::Checked;
use gltf::json::Root;

/// The animated values of one node; `None` keeps the file's value.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct NodePose {
    /// Animated translation.
    pub translation: Option<Vec3>,
    /// Animated rotation (unit quaternion).
    pub rotation: Option<Quat>,
    /// Animated scale.
    pub scale: Option<Vec3>,
    /// Animated morph target weights.
    pub weights: Option<Vec<f32>>,
}

/// Animated values of every node (empty: nothing is animated).
#[derive(Clone, Debug, Default)]
pub(crate) struct Pose {
    nodes: Vec<NodePose>,
}

impl Pose {
    /// The animated values of `nodes[node]`, if any.
    pub fn node(&self, node: usize) -> Option<&NodePose> {
        self.nodes.get(node)
    }
}

/// One animation of the file, for `info` and for choosing.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct AnimationInfo {
    /// Name (or `animations[i]`).
    pub name: String,
    /// Last keyframe time over all its samplers, in seconds.
    pub duration: f32,
}

/// Picks the animation to apply: `selector` by index or name (`none`: no animation,
/// the static pose), without one the first animation of the file (what glTF viewers
/// play by default), or none.
pub(crate) fn choose(
    root: &Root,
    selector: Option<&str>,
    diag: &Diag,
) -> Result<Option<usize>, SceneError> {
    let Some(s) = selector else { return Ok((!root.animations.is_empty()).then_some(0)) };
    let by_index = s.parse::<usize>().ok().filter(|&i| i < root.animations.len());
    let by_name = || root.animations.iter().position(|a| a.name.as_deref() == Some(s));
    if let Some(i) = by_index.or_else(by_name) {
        return Ok(Some(i));
    }
    if s.eq_ignore_ascii_case("none") {
        return Ok(None);
    }
    Err({
        let names: Vec<String> = root
            .animations
            .iter()
            .enumerate()
            .map(|(i, a)| format!("{i} '{}'", a.name.as_deref().unwrap_or("")))
            .collect();
        diag.invalid(format!(
            "no animation with index or name '{s}' (or 'none'); the file has: {}",
            if names.is_empty() { "no animations".to_owned() } else { names.join(", ") }
        ))
    })
}

/// How a sampler interpolates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Interp {
    /// Hold each keyframe's value until the next.
    Step,
    /// Linear (slerp for rotations).
    Linear,
    /// Cubic Hermite spline with in/out tangents per keyframe.
    CubicSpline,
}

/// Spherical linear interpolation as glTF spec appendix C writes it: along the
/// shorter arc (`s` flips the second quaternion when the dot product is negative),
/// falling back to normalised linear interpolation for nearly equal rotations.
pub(crate) fn slerp(a: Quat, b: Quat, t: f32) -> Quat {
    let d = a.dot(b);
    let s = if d < 0.0 { -1.0 } else { 1.0 };
    let angle = d.abs().min(1.0).acos();
    let sin = angle.sin();
    if sin < 1e-6 {
        return (a * (1.0 - t) + b * (s * t)).normalize();
    }
    let wa = (angle * (1.0 - t)).sin() / sin;
    let wb = s * (angle * t).sin() / sin;
    (a * wa + b * wb).normalize()
}

/// Evaluates a sampler with `times` keyframes whose output elements have `width`
/// components at time `t`. `values` holds `width` values per keyframe (times three
/// for CUBICSPLINE: in-tangent, value, out-tangent). Rotations (`width == 4` and
/// `rotation`) are slerped / renormalised.
pub(crate) fn evaluate(
    times: &[f32],
    values: &[f32],
    width: usize,
    interp: Interp,
    rotation: bool,
    t: f32,
) -> Vec<f32> {
    let per_key = if interp == Interp::CubicSpline { 3 } else { 1 };
    // Element `e` of keyframe `k` (e: 0 in-tangent, 1 value, 2 out-tangent for cubic).
    let elem = |k: usize, e: usize| -> &[f32] {
        let start = (k * per_key + e) * width;
        &values[start..start + width]
    };
    let value_slot = if interp == Interp::CubicSpline { 1 } else { 0 };
    let n = times.len();
    if n == 1 || t <= times[0] {
        return elem(0, value_slot).to_vec();
    }
    if t >= times[n - 1] {
        return elem(n - 1, value_slot).to_vec();
    }
    // times[k] <= t < times[k + 1]
    let k = times.partition_point(|&x| x <= t) - 1;
    let td = times[k + 1] - times[k];
    let s = if td > 0.0 { (t - times[k]) / td } else { 0.0 };
    let quat = |v: &[f32]| Quat::from_xyzw(v[0], v[1], v[2], v[3]);
    match interp {
        Interp::Step => elem(k, 0).to_vec(),
        Interp::Linear if rotation => {
            slerp(quat(elem(k, 0)), quat(elem(k + 1, 0)), s).to_array().to_vec()
        }
        Interp::Linear => {
            elem(k, 0).iter().zip(elem(k + 1, 0)).map(|(a, b)| a + (b - a) * s).collect()
        }
        Interp::CubicSpline => {
            // Spec appendix C: p(s) = (2s^3 - 3s^2 + 1) v_k + td (s^3 - 2s^2 + s) b_k
            //                        + (-2s^3 + 3s^2) v_k+1 + td (s^3 - s^2) a_k+1
            let (s2, s3) = (s * s, s * s * s);
            let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
            let h10 = td * (s3 - 2.0 * s2 + s);
            let h01 = -2.0 * s3 + 3.0 * s2;
            let h11 = td * (s3 - s2);
            let (v0, b0, a1, v1) = (elem(k, 1), elem(k, 2), elem(k + 1, 0), elem(k + 1, 1));
            let p: Vec<f32> =
                (0..width).map(|i| h00 * v0[i] + h10 * b0[i] + h01 * v1[i] + h11 * a1[i]).collect();
            if rotation {
                quat(&p).normalize().to_array().to_vec()
            } else {
                p
            }
        }
    }
}

/// Every animation's name and duration (last keyframe time), reading only accessor
/// `max` bounds when present and the input data otherwise.
pub(crate) fn summaries(
    src: &AccessorSource<'_>,
    diag: &Diag,
) -> Result<Vec<AnimationInfo>, SceneError> {
    let root = src.root;
    let mut out = Vec::with_capacity(root.animations.len());
    for (i, a) in root.animations.iter().enumerate() {
        let mut duration = 0.0f32;
        for (j, s) in a.samplers.iter().enumerate() {
            let from = format!("animations[{i}].samplers[{j}].input");
            let (times, _) = src.floats(s.input.value(), Semantic::Time, &from, diag)?;
            duration =
                times.values.iter().copied().filter(|t| t.is_finite()).fold(duration, f32::max);
        }
        out.push(AnimationInfo {
            name: a.name.clone().unwrap_or_else(|| format!("animations[{i}]")),
            duration,
        });
    }
    Ok(out)
}

/// Samples `animations[index]` at `time` seconds.
pub(crate) fn sample(
    src: &AccessorSource<'_>,
    index: usize,
    time: f32,
    quantization_declared: bool,
    diag: &mut Diag,
) -> Result<Pose, SceneError> {
    let root = src.root;
    let anim = &root.animations[index];
    let mut nodes = vec![NodePose::default(); root.nodes.len()];
    let mut skipped = 0usize;
    for (c, channel) in anim.channels.iter().enumerate() {
        let path = format!("animations[{index}].channels[{c}]");
        let Checked::Valid(property) = channel.target.path else {
            // A target path this loader does not know (KHR_animation_pointer and the
            // like): reported once below.
            skipped += 1;
            continue;
        };
        let node = channel.target.node.value();
        if node >= root.nodes.len() {
            return Err(diag.json(
                format!("{path}.target.node"),
                format!("node {node} does not exist ({} nodes)", root.nodes.len()),
            ));
        }
        let s = channel.sampler.value();
        let sampler = anim.samplers.get(s).ok_or_else(|| {
            diag.json(
                format!("{path}.sampler"),
                format!("sampler {s} does not exist ({} samplers)", anim.samplers.len()),
            )
        })?;
        let spath = format!("animations[{index}].samplers[{s}]");
        let interp = match sampler.interpolation {
            Checked::Valid(Interpolation::Step) => Interp::Step,
            Checked::Valid(Interpolation::Linear) => Interp::Linear,
            Checked::Valid(Interpolation::CubicSpline) => Interp::CubicSpline,
            Checked::Invalid => {
                return Err(diag
                    .json(format!("{spath}.interpolation"), "must be LINEAR, STEP or CUBICSPLINE"))
            }
        };
        let (times, _) =
            src.floats(sampler.input.value(), Semantic::Time, &format!("{spath}.input"), diag)?;
        let times = times.values;
        if times.is_empty() {
            return Err(diag.json(format!("{spath}.input"), "has no keyframes"));
        }
        if times.iter().any(|t| !t.is_finite()) || times.windows(2).any(|w| w[1] < w[0]) {
            return Err(
                diag.json(format!("{spath}.input"), "keyframe times must be finite and increasing")
            );
        }
        let (semantic, rotation) = match property {
            Property::Translation | Property::Scale => (Semantic::Vector3, false),
            Property::Rotation => (Semantic::Rotation, true),
            Property::MorphTargetWeights => (Semantic::Scalars, false),
        };
        let from = format!("{spath}.output");
        let (out, quantized) = src.floats(sampler.output.value(), semantic, &from, diag)?;
        if quantized && !quantization_declared {
            return Err(diag.json(
                from,
                "stores integers, which needs KHR_mesh_quantization in extensionsUsed",
            ));
        }
        let per_key = if interp == Interp::CubicSpline { 3 } else { 1 };
        let keys = times.len() * per_key;
        let width = match property {
            Property::MorphTargetWeights => out.values.len() / keys,
            _ => out.components,
        };
        if width == 0 || out.values.len() != keys * width {
            return Err(diag.json(
                from,
                format!(
                    "has {} values, which is not {} keyframes x {per_key} x a whole number of components",
                    out.values.len(),
                    times.len()
                ),
            ));
        }
        let v = evaluate(&times, &out.values, width, interp, rotation, time);
        let pose = &mut nodes[node];
        match property {
            Property::Translation => pose.translation = Some(Vec3::from_slice(&v)),
            Property::Scale => pose.scale = Some(Vec3::from_slice(&v)),
            Property::Rotation => pose.rotation = Some(Quat::from_slice(&v).normalize()),
            Property::MorphTargetWeights => pose.weights = Some(v),
        }
    }
    if skipped > 0 {
        diag.warn(format!(
            "animations[{index}]: {skipped} channels target properties other than node translation, rotation, scale and weights; they are not applied"
        ))?;
    }
    Ok(Pose { nodes })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_and_linear_and_clamping() {
        let times = [0.0, 1.0, 3.0];
        let values = [0.0, 10.0, 30.0];
        let at = |i, t| evaluate(&times, &values, 1, i, false, t)[0];
        assert_eq!(at(Interp::Step, 0.99), 0.0);
        assert_eq!(at(Interp::Step, 1.0), 10.0);
        assert_eq!(at(Interp::Linear, 2.0), 20.0);
        assert_eq!(at(Interp::Linear, 0.25), 2.5);
        assert_eq!(at(Interp::Linear, -5.0), 0.0);
        assert_eq!(at(Interp::Linear, 9.0), 30.0);
    }

    #[test]
    fn slerp_halfway_is_half_the_angle_and_takes_the_short_arc() {
        let a = Quat::IDENTITY;
        let b = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
        let h = slerp(a, b, 0.5);
        assert!(h.angle_between(Quat::from_rotation_z(std::f32::consts::FRAC_PI_4)) < 1e-5);
        // -b is the same rotation: the result must be the same rotation.
        let h2 = slerp(a, -b, 0.5);
        assert!((h2.dot(h).abs() - 1.0).abs() < 1e-6, "{h2} vs {h}");
    }

    #[test]
    fn cubic_spline_matches_the_hermite_basis() {
        // Keyframes (0, v=0, out-tangent 1) and (2, in-tangent 0, v=1): at s = 0.5,
        // td = 2: p = h00*0 + 2*(1/8)*1 + h01*1 + 2*(-1/8)*0 = 0.25 + 0.5 = 0.75.
        let times = [0.0, 2.0];
        let values = [9.0, 0.0, 1.0, 0.0, 1.0, 9.0];
        let p = evaluate(&times, &values, 1, Interp::CubicSpline, false, 1.0)[0];
        assert!((p - 0.75).abs() < 1e-6, "{p}");
        // Outside the range: the spline vertex, not a tangent.
        assert_eq!(evaluate(&times, &values, 1, Interp::CubicSpline, false, -1.0)[0], 0.0);
        assert_eq!(evaluate(&times, &values, 1, Interp::CubicSpline, false, 5.0)[0], 1.0);
    }
}
