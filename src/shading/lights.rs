//! Light arriving at a shading point: `KHR_lights_punctual` and the default rig.
//!
//! Units follow the extension: directional lights give `intensity` lux, point and spot
//! lights `intensity` candela, so the irradiance at normal incidence is
//! `color * intensity` or `color * intensity / d^2`. The range cut-off uses the
//! extension's recommended smooth window `clamp(1 - (d / range)^4, 0, 1)` and spot
//! cones its recommended falloff: with `s = 1 / max(0.001, cos(inner) - cos(outer))`,
//! `a = clamp(cos(theta) * s - cos(outer) * s, 0, 1)^2`.
//!
//! A file without lights is lit by [`Lighting::default_rig`]: a sun plus a constant
//! sky (documented there). A file with lights gets exactly its lights, no ambient,
//! and a black background.

use crate::scene::{Light, LightKind, Scene};
use glam::Vec3;

/// Light from one light at one point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Incident {
    /// Unit direction from the point towards the light.
    pub to_light: Vec3,
    /// Distance to the light (`f32::INFINITY` for directional lights).
    pub distance: f32,
    /// Irradiance on a surface facing the light (colour x lux, after falloff).
    pub irradiance: Vec3,
}

/// The light at `p` from `light`, or `None` when none arrives (outside range or cone).
pub fn incident(light: &Light, p: Vec3) -> Option<Incident> {
    let energy = light.color * light.intensity;
    let (to_light, distance, irradiance) = match light.kind {
        LightKind::Directional => (-light.direction, f32::INFINITY, energy),
        LightKind::Point | LightKind::Spot { .. } => {
            let d = light.position - p;
            let dist2 = d.length_squared();
            if dist2 <= 0.0 || !dist2.is_finite() {
                return None;
            }
            let dist = dist2.sqrt();
            let l = d / dist;
            let mut e = energy / dist2;
            if let Some(range) = light.range.filter(|r| *r > 0.0) {
                e *= (1.0 - (dist / range).powi(4)).clamp(0.0, 1.0);
            }
            if let LightKind::Spot { inner_cone_angle, outer_cone_angle } = light.kind {
                let (ci, co) = (inner_cone_angle.cos(), outer_cone_angle.cos());
                let scale = 1.0 / (ci - co).max(0.001);
                let cd = light.direction.dot(-l);
                let a = (cd * scale - co * scale).clamp(0.0, 1.0);
                e *= a * a;
            }
            (l, dist, e)
        }
    };
    (irradiance.max_element() > 0.0 && to_light.is_finite()).then_some(Incident {
        to_light,
        distance,
        irradiance,
    })
}

/// All light of a scene: punctual lights, a constant ambient sky and the background.
#[derive(Clone, Debug)]
pub struct Lighting {
    /// Punctual lights, traced with shadow rays.
    pub lights: Vec<Light>,
    /// Constant sky radiance reaching every point (unshadowed, scaled by occlusion maps).
    pub ambient: Vec3,
    /// Radiance seen where camera rays miss (written with alpha 0).
    pub background: Vec3,
    /// Whether this is the built-in rig (the file had no lights).
    pub is_default: bool,
}

/// Default sun illuminance in lux (the rig is scaled for exposure 0, not daylight).
pub const DEFAULT_SUN_LUX: f32 = 3.0;

impl Lighting {
    /// The scene's lights, or the default rig when it has none.
    pub fn for_scene(scene: &Scene) -> Self {
        if scene.lights.is_empty() {
            Self::default_rig()
        } else {
            Self {
                lights: scene.lights.clone(),
                ambient: Vec3::ZERO,
                background: Vec3::ZERO,
                is_default: false,
            }
        }
    }

    /// The default rig: a white sun of [`DEFAULT_SUN_LUX`] lux shining from the
    /// upper left front (from direction `(-0.5, 0.75, 0.45)`: over the viewer's left
    /// shoulder for a model facing +Z, glTF's front) with shadows, plus a
    /// constant pale-blue sky of radiance `(0.30, 0.36, 0.45)` that lights every point
    /// from all directions (ambient: no shadow rays, only occlusion maps darken it)
    /// and is also the background.
    pub fn default_rig() -> Self {
        let sky = Vec3::new(0.30, 0.36, 0.45);
        Self {
            lights: vec![Light {
                name: "default sun".into(),
                kind: LightKind::Directional,
                color: Vec3::new(1.0, 0.97, 0.92),
                intensity: DEFAULT_SUN_LUX,
                range: None,
                position: Vec3::ZERO,
                direction: -Vec3::new(-0.5, 0.75, 0.45).normalize(),
            }],
            ambient: sky,
            background: sky,
            is_default: true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn light(kind: LightKind) -> Light {
        Light {
            name: String::new(),
            kind,
            color: Vec3::ONE,
            intensity: 100.0,
            range: None,
            position: Vec3::new(0.0, 10.0, 0.0),
            direction: -Vec3::Y,
        }
    }

    #[test]
    fn point_light_falls_off_with_distance_squared() {
        let i = incident(&light(LightKind::Point), Vec3::ZERO).unwrap();
        assert_eq!(i.to_light, Vec3::Y);
        assert_eq!(i.distance, 10.0);
        assert!((i.irradiance.x - 1.0).abs() < 1e-6);
    }

    #[test]
    fn range_window_and_spot_cone() {
        let mut l = light(LightKind::Point);
        l.range = Some(20.0);
        let i = incident(&l, Vec3::ZERO).unwrap();
        assert!((i.irradiance.x - (1.0 - 0.5f32.powi(4))).abs() < 1e-6);
        l.range = Some(5.0);
        assert!(incident(&l, Vec3::ZERO).is_none());
        let spot = light(LightKind::Spot { inner_cone_angle: 0.2, outer_cone_angle: 0.4 });
        // On the axis: full intensity; outside the outer cone: nothing.
        assert!((incident(&spot, Vec3::ZERO).unwrap().irradiance.x - 1.0).abs() < 1e-6);
        assert!(incident(&spot, Vec3::new(10.0, 0.0, 0.0)).is_none());
        // Between the cones: partial.
        let p = Vec3::new(10.0 * 0.3f32.tan(), 0.0, 0.0);
        let e =
            incident(&spot, p).unwrap().irradiance.x * p.distance_squared(spot.position) / 100.0;
        assert!(e > 0.05 && e < 0.95, "{e}");
    }

    #[test]
    fn directional_is_lux() {
        let i = incident(&light(LightKind::Directional), Vec3::splat(5.0)).unwrap();
        assert_eq!(i.irradiance, Vec3::splat(100.0));
        assert_eq!(i.distance, f32::INFINITY);
    }
}
