//! Selectable AOV (arbitrary output variable) channel groups and their EXR names.

/// One AOV group.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Aov {
    /// `Albedo.R`, `Albedo.G`, `Albedo.B`: base colour x vertex colour, linear, filtered.
    Albedo,
    /// `N.X`, `N.Y`, `N.Z`: world-space shading normal (after normal mapping, facing the camera).
    Normal,
    /// `Z`: camera-space depth, i.e. distance from the camera's image plane along its
    /// viewing axis (not along the ray), world units; `f32::MAX` where nothing was hit.
    Depth,
    /// `uv.U`, `uv.V`: TEXCOORD_0 of the visible surface.
    Uv,
    /// `footprint.size`: square root of the pixel's TEXCOORD_0 footprint area, in UV
    /// units (multiply by a texture's size for texels).
    Footprint,
    /// `bundle.case`: the footprint case (0 four corners, 1 three, 2 two, 3 tangent
    /// plane, 4 camera approximation; -1 background or no UVs). With several samples,
    /// the most degraded case.
    BundleCase,
}

impl Aov {
    /// Every AOV, in output order.
    pub const ALL: [Aov; 6] =
        [Aov::Albedo, Aov::Normal, Aov::Depth, Aov::Uv, Aov::Footprint, Aov::BundleCase];

    /// Channel names in the EXR file.
    pub fn channels(self) -> &'static [&'static str] {
        match self {
            Aov::Albedo => &["Albedo.R", "Albedo.G", "Albedo.B"],
            Aov::Normal => &["N.X", "N.Y", "N.Z"],
            Aov::Depth => &["Z"],
            Aov::Uv => &["uv.U", "uv.V"],
            Aov::Footprint => &["footprint.size"],
            Aov::BundleCase => &["bundle.case"],
        }
    }

    /// Parses one name as given to `--aov`: `albedo`, `N`/`normal`, `Z`/`depth`,
    /// `uv`, `footprint`, `case`/`bundle` (case-insensitive).
    pub fn parse(name: &str) -> Option<Aov> {
        Some(match name.trim().to_ascii_lowercase().as_str() {
            "albedo" => Aov::Albedo,
            "n" | "normal" | "normals" => Aov::Normal,
            "z" | "depth" => Aov::Depth,
            "uv" => Aov::Uv,
            "footprint" => Aov::Footprint,
            "case" | "bundle" | "bundle.case" => Aov::BundleCase,
            _ => return None,
        })
    }

    /// Parses a comma-separated list; `all` selects everything, `none` or empty nothing.
    pub fn parse_list(list: &str) -> Result<Vec<Aov>, String> {
        let mut out = Vec::new();
        for item in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            match item.to_ascii_lowercase().as_str() {
                "all" => out.extend(Aov::ALL),
                "none" => {}
                _ => out.push(Aov::parse(item).ok_or_else(|| {
                    format!(
                        "unknown AOV '{item}' (expected albedo, N, Z, uv, footprint, case or all)"
                    )
                })?),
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
        assert_eq!(Aov::parse_list("all").unwrap().len(), 6);
        assert!(Aov::parse_list("").unwrap().is_empty());
        assert!(Aov::parse_list("bogus").unwrap_err().contains("bogus"));
    }
}
