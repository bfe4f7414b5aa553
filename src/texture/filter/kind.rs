//! Filters selectable by name (`--filter sat`, AOV labels, benchmark ids); parsing is
//! [`clap::ValueEnum`], derived on [`FilterKind`].

use crate::texture::FilterKind;
use std::fmt;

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

#[cfg(test)]
mod tests {
    use super::*;
    use clap::ValueEnum;

    #[test]
    fn names_round_trip() {
        assert_eq!(FilterKind::value_variants(), FilterKind::ALL);
        for k in FilterKind::ALL {
            assert_eq!(
                k.to_possible_value().map(|v| v.get_name().to_string()),
                Some(k.name().into())
            );
            assert_eq!(FilterKind::from_str(k.name(), false), Ok(k));
            assert_eq!(FilterKind::from_str(&k.to_string().to_uppercase(), true), Ok(k));
        }
        assert_eq!(FilterKind::from_str("mipmap", true), Ok(FilterKind::Trilinear));
        assert!(FilterKind::from_str("box", true).is_err());
    }
}
