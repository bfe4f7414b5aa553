//! Filters selectable by name (`--filter sat`, AOV labels, benchmark ids).

use crate::texture::FilterKind;
use std::fmt;
use std::str::FromStr;

/// A filter name that is not one of [`FilterKind::ALL`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown texture filter {0:?} (expected one of: nearest, bilinear, trilinear, sat, ewa)")]
pub struct UnknownFilter(pub String);

impl FilterKind {
    /// Every filter, cheapest first.
    pub const ALL: [FilterKind; 5] = [
        FilterKind::Nearest,
        FilterKind::Bilinear,
        FilterKind::Trilinear,
        FilterKind::Sat,
        FilterKind::Ewa,
    ];

    /// The lower-case name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            FilterKind::Nearest => "nearest",
            FilterKind::Bilinear => "bilinear",
            FilterKind::Trilinear => "trilinear",
            FilterKind::Sat => "sat",
            FilterKind::Ewa => "ewa",
        }
    }
}

impl fmt::Display for FilterKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for FilterKind {
    type Err = UnknownFilter;

    /// Parses a name case-insensitively; `mipmap` is accepted for trilinear.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let lower = s.trim().to_ascii_lowercase();
        if lower == "mipmap" {
            return Ok(FilterKind::Trilinear);
        }
        FilterKind::ALL
            .into_iter()
            .find(|k| k.name() == lower)
            .ok_or_else(|| UnknownFilter(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for k in FilterKind::ALL {
            assert_eq!(k.name().parse::<FilterKind>(), Ok(k));
            assert_eq!(k.to_string().to_uppercase().parse::<FilterKind>(), Ok(k));
        }
        assert_eq!("mipmap".parse::<FilterKind>(), Ok(FilterKind::Trilinear));
        assert!("box".parse::<FilterKind>().is_err());
    }
}
