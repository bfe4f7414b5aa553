//! The AOV schema: what shading records about the visible surface of a sample
//! ([`VisibleSurface`], like pbrt-v4's `VisibleSurface`), how a pixel's samples are
//! combined ([`SurfaceAccumulator`]), and which EXR channels each selectable group
//! writes and where their values come from ([`Aov::channels`]). This file is the one
//! place an AOV is spelled out: shading fills a [`VisibleSurface`], the renderer
//! accumulates it, the EXR writer walks [`Channel`]s.

use super::FilmPixel;
use glam::{Vec2, Vec3};

/// Depth written where nothing was hit (the largest finite value: infinities never
/// reach the output).
pub const BACKGROUND_DEPTH: f32 = f32::MAX;

/// What shading knows about the first visible surface of one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VisibleSurface {
    /// Base colour (linear, x vertex colour) after filtering.
    pub albedo: Vec3,
    /// World-space shading normal (normal-mapped, facing the camera).
    pub normal: Vec3,
    /// Camera-space depth of the hit.
    pub depth: f32,
    /// TEXCOORD_0 at the hit (zero without one).
    pub uv: Vec2,
    /// `sqrt` of the TEXCOORD_0 footprint's area, in UV units (0 without UVs).
    pub footprint: f32,
    /// The footprint's [`crate::footprint::BundleCase`] as a number, -1 without UVs.
    pub case: f32,
}

impl VisibleSurface {
    /// The values written where no sample hit anything.
    pub const BACKGROUND: VisibleSurface = VisibleSurface {
        albedo: Vec3::ZERO,
        normal: Vec3::ZERO,
        depth: BACKGROUND_DEPTH,
        uv: Vec2::ZERO,
        footprint: 0.0,
        case: -1.0,
    };

    fn is_finite(&self) -> bool {
        self.albedo.is_finite()
            && self.normal.is_finite()
            && self.depth.is_finite()
            && self.uv.is_finite()
    }
}

impl Default for VisibleSurface {
    fn default() -> Self {
        Self::BACKGROUND
    }
}

/// Combines the visible surfaces of a pixel's samples, each with a weight (its share
/// of the pixel): albedo, uv and footprint are weighted means over the samples that
/// hit, the normal is the renormalised weighted sum, depth the nearest, the bundle
/// case the most degraded. Samples with non-finite values are left out.
#[derive(Clone, Copy, Debug, Default)]
pub struct SurfaceAccumulator {
    weight: f32,
    albedo: Vec3,
    normal: Vec3,
    uv: Vec2,
    footprint: f32,
    depth: Option<f32>,
    case: f32,
}

impl SurfaceAccumulator {
    /// Adds one sample's surface with weight `w` (> 0).
    pub fn add(&mut self, s: &VisibleSurface, w: f32) {
        if !s.is_finite() {
            return;
        }
        if self.depth.is_none() {
            self.case = s.case;
        }
        self.weight += w;
        self.albedo += w * s.albedo;
        self.normal += w * s.normal;
        self.uv += w * s.uv;
        self.footprint += if s.footprint.is_finite() { w * s.footprint } else { 0.0 };
        self.depth = Some(self.depth.map_or(s.depth, |d| d.min(s.depth)));
        self.case = self.case.max(s.case);
    }

    /// The pixel's values ([`VisibleSurface::BACKGROUND`] when nothing was added).
    pub fn finish(&self) -> VisibleSurface {
        let Some(depth) = self.depth else { return VisibleSurface::BACKGROUND };
        let w = self.weight;
        VisibleSurface {
            albedo: self.albedo / w,
            normal: self.normal.normalize_or_zero(),
            depth,
            uv: self.uv / w,
            footprint: self.footprint / w,
            case: self.case,
        }
    }
}

/// One EXR channel: its name, whether it may be stored as a half float (colour-like
/// values; data such as depth and UVs always stay f32, where half precision would
/// destroy them) and where its value comes from.
#[derive(Clone, Copy)]
pub struct Channel {
    /// Name in the file.
    pub name: &'static str,
    /// May be written as f16 with `--half`.
    pub half: bool,
    /// The value of a pixel.
    pub get: fn(&FilmPixel) -> f32,
}

impl std::fmt::Debug for Channel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Channel").field("name", &self.name).field("half", &self.half).finish()
    }
}

/// The beauty channels, always written: premultiplied linear RGB and alpha.
pub const BEAUTY: [Channel; 4] = [
    Channel { name: "R", half: true, get: |p| p.rgba.x },
    Channel { name: "G", half: true, get: |p| p.rgba.y },
    Channel { name: "B", half: true, get: |p| p.rgba.z },
    Channel { name: "A", half: true, get: |p| p.rgba.w },
];

const ALBEDO: [Channel; 3] = [
    Channel { name: "Albedo.R", half: true, get: |p| p.surface.albedo.x },
    Channel { name: "Albedo.G", half: true, get: |p| p.surface.albedo.y },
    Channel { name: "Albedo.B", half: true, get: |p| p.surface.albedo.z },
];
const NORMAL: [Channel; 3] = [
    Channel { name: "N.X", half: true, get: |p| p.surface.normal.x },
    Channel { name: "N.Y", half: true, get: |p| p.surface.normal.y },
    Channel { name: "N.Z", half: true, get: |p| p.surface.normal.z },
];
const DEPTH: [Channel; 1] = [Channel { name: "Z", half: false, get: |p| p.surface.depth }];
const UV: [Channel; 2] = [
    Channel { name: "uv.U", half: false, get: |p| p.surface.uv.x },
    Channel { name: "uv.V", half: false, get: |p| p.surface.uv.y },
];
const FOOTPRINT: [Channel; 1] =
    [Channel { name: "footprint.size", half: false, get: |p| p.surface.footprint }];
const BUNDLE_CASE: [Channel; 1] =
    [Channel { name: "bundle.case", half: false, get: |p| p.surface.case }];
const AA_SAMPLES: [Channel; 1] = [Channel { name: "aa.samples", half: false, get: |p| p.samples }];

/// A name in an `--aov` list that is no AOV.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown AOV '{0}' (expected albedo, N, Z, uv, footprint, case, aa, all or none)")]
pub struct UnknownAov(pub String);

/// One AOV group; its command-line name (`--aov`, [`clap::ValueEnum`], case-insensitive)
/// is the EXR channel prefix (`case` for `bundle.case`), aliases at [`Aov::parse_list`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum Aov {
    /// `Albedo.R`, `Albedo.G`, `Albedo.B`: base colour x vertex colour, linear, filtered.
    Albedo,
    /// `N.X`, `N.Y`, `N.Z`: world-space shading normal (after normal mapping, facing the camera).
    #[value(name = "N", aliases = ["normal", "normals"])]
    Normal,
    /// `Z`: camera-space depth, i.e. distance from the camera's image plane along its
    /// viewing axis (not along the ray), world units; `f32::MAX` where nothing was hit.
    #[value(name = "Z", alias = "depth")]
    Depth,
    /// `uv.U`, `uv.V`: TEXCOORD_0 of the visible surface.
    Uv,
    /// `footprint.size`: square root of the pixel's TEXCOORD_0 footprint area, in UV
    /// units (multiply by a texture's size for texels).
    Footprint,
    /// `bundle.case`: the footprint case (0 four corners, 1 three, 2 two, 3 tangent
    /// plane, 4 camera approximation; -1 background or no UVs). With several samples,
    /// the most degraded case.
    #[value(name = "case", aliases = ["bundle", "bundle.case"])]
    BundleCase,
    /// `aa.samples`: sub-pixel cells the pixel was resolved into (1 for an unrefined pixel,
    /// up to `4^depth` where adaptive antialiasing refined it; `N` with `--spp N`).
    #[value(name = "aa", aliases = ["samples", "aa.samples"])]
    AaSamples,
}

impl Aov {
    /// Every AOV, in output order.
    pub const ALL: [Aov; 7] = [
        Aov::Albedo,
        Aov::Normal,
        Aov::Depth,
        Aov::Uv,
        Aov::Footprint,
        Aov::BundleCase,
        Aov::AaSamples,
    ];

    /// The EXR channels of the group.
    pub fn channels(self) -> &'static [Channel] {
        match self {
            Aov::Albedo => &ALBEDO,
            Aov::Normal => &NORMAL,
            Aov::Depth => &DEPTH,
            Aov::Uv => &UV,
            Aov::Footprint => &FOOTPRINT,
            Aov::BundleCase => &BUNDLE_CASE,
            Aov::AaSamples => &AA_SAMPLES,
        }
    }

    /// Parses the comma-separated list of `--aov`: names as [`clap::ValueEnum`] knows
    /// them, case-insensitive (`albedo`, `N`/`normal`, `Z`/`depth`, `uv`, `footprint`,
    /// `case`/`bundle`, `aa`/`aa.samples`); `all` selects everything, `none` or an
    /// empty list nothing. Repeats are dropped; the order is the list's.
    pub fn parse_list(list: &str) -> Result<Vec<Aov>, UnknownAov> {
        use clap::ValueEnum;
        let mut out = Vec::new();
        for item in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            match item.to_ascii_lowercase().as_str() {
                "all" => out.extend(Aov::ALL),
                "none" => {}
                _ => out.push(Aov::from_str(item, true).map_err(|_| UnknownAov(item.to_string()))?),
            }
        }
        let mut seen = Vec::new();
        out.retain(|a| {
            if seen.contains(a) {
                false
            } else {
                seen.push(*a);
                true
            }
        });
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_lists() {
        assert_eq!(
            Aov::parse_list("N, z,albedo,N").unwrap(),
            vec![Aov::Normal, Aov::Depth, Aov::Albedo]
        );
        assert_eq!(Aov::parse_list("all").unwrap().len(), 7);
        assert!(Aov::parse_list("").unwrap().is_empty());
        assert_eq!(Aov::parse_list("none,").unwrap(), vec![]);
        assert_eq!(
            Aov::parse_list("normal,DEPTH,bundle.case,aa.samples,UV").unwrap(),
            vec![Aov::Normal, Aov::Depth, Aov::BundleCase, Aov::AaSamples, Aov::Uv]
        );
        assert_eq!(Aov::parse_list("albedo,bogus"), Err(UnknownAov("bogus".into())));
        // Every variant is reachable by name, and the names are the channel prefixes.
        use clap::ValueEnum;
        assert_eq!(Aov::value_variants(), Aov::ALL);
        for a in Aov::ALL {
            let name = a.to_possible_value().expect("no variant is skipped").get_name().to_string();
            assert_eq!(Aov::parse_list(&name).unwrap(), vec![a]);
            let prefix = a.channels()[0].name.split('.').next().unwrap_or_default();
            assert!(
                name.eq_ignore_ascii_case(prefix) || a == Aov::BundleCase,
                "{name} vs {prefix}"
            );
        }
    }

    #[test]
    fn accumulates_weighted_surfaces() {
        let mut acc = SurfaceAccumulator::default();
        assert_eq!(acc.finish(), VisibleSurface::BACKGROUND);
        let a = VisibleSurface {
            albedo: Vec3::ONE,
            normal: Vec3::X,
            depth: 3.0,
            uv: Vec2::new(1.0, 0.0),
            footprint: 0.5,
            case: 0.0,
        };
        let b = VisibleSurface {
            albedo: Vec3::ZERO,
            normal: Vec3::Y,
            depth: 2.0,
            uv: Vec2::ZERO,
            case: 3.0,
            ..a
        };
        acc.add(&a, 0.75);
        acc.add(&b, 0.25);
        acc.add(&VisibleSurface { depth: f32::NAN, ..a }, 1.0);
        let r = acc.finish();
        assert_eq!(r.albedo, Vec3::splat(0.75));
        assert!((r.normal - Vec3::new(3.0, 1.0, 0.0).normalize()).length() < 1e-6);
        assert_eq!((r.depth, r.case, r.uv.x, r.footprint), (2.0, 3.0, 0.75, 0.5));
        let names: Vec<_> = Aov::ALL.iter().flat_map(|a| a.channels()).map(|c| c.name).collect();
        assert_eq!(names.len(), 12);
        assert!(names.contains(&"aa.samples") && names.contains(&"footprint.size"));
    }
}
