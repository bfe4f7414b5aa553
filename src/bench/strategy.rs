//! Packet strategies: which rays go together into one `intersect_packets` group.
//!
//! Every strategy traces the same primary bundles (the renderer's rays); they differ
//! only in ray order ([`RayOrder`]) and group width. The widths map onto Embree's
//! packets as the [`crate::accel::Accel`] docs say (a group goes into the smallest
//! 4/8/16 packet that holds it), and onto one group traversal in the BVH.

use super::layout::{RayOrder, SegmentKind};

/// One way of grouping a frame's bundle rays.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Strategy {
    /// Five single rays per pixel (width 1).
    Single,
    /// The four corners as one 4-wide group, the centre as a single ray.
    FourPlusOne,
    /// One bundle per group (5 lanes): Embree's 8-wide packet.
    Packet8,
    /// Three consecutive bundles per group (15 lanes): Embree's 16-wide packet.
    Packet16x3,
    /// One bundle per group (5 lanes), the BVH's bundle traversal.
    Bundle,
    /// The shared-corner grid: each tile's `(w+1)(h+1)` corners and `w*h` centres,
    /// ordered in 4x4 blocks, 16 rays per group, traced as structure-of-arrays blocks
    /// ([`crate::accel::Accel::intersect_blocks`], as the renderer does).
    SharedCorners,
    /// The same grid and groups handed over as `Ray` slices (one `Ray`/`Hit`
    /// conversion per lane): what the renderer did before blocks, kept to show
    /// their worth in the same run.
    SharedCornersRays,
}

impl Strategy {
    /// Name in tables and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Strategy::Single => "single",
            Strategy::FourPlusOne => "4+1",
            Strategy::Packet8 => "packet8",
            Strategy::Packet16x3 => "packet16x3",
            Strategy::Bundle => "bundle",
            Strategy::SharedCorners => "shared-corners",
            Strategy::SharedCornersRays => "shared-corners-rays",
        }
    }

    /// The ray order this strategy traces.
    pub fn order(self) -> RayOrder {
        match self {
            Strategy::Single | Strategy::Packet8 | Strategy::Packet16x3 | Strategy::Bundle => {
                RayOrder::Bundles
            }
            Strategy::FourPlusOne => RayOrder::CornersThenCentres,
            Strategy::SharedCorners | Strategy::SharedCornersRays => RayOrder::SharedGrid,
        }
    }

    /// Whether the strategy traces the shared grid's structure-of-arrays blocks
    /// ([`crate::accel::Accel::intersect_blocks`], what the renderer calls) instead of
    /// `Ray` slices at [`Self::width`].
    pub fn traces_blocks(self) -> bool {
        self == Strategy::SharedCorners
    }

    /// Group width for a segment of the ray order.
    pub fn width(self, kind: SegmentKind) -> usize {
        match (self, kind) {
            (Strategy::Single, _) => 1,
            (Strategy::FourPlusOne, SegmentKind::Corners) => 4,
            (Strategy::FourPlusOne, _) => 1,
            (Strategy::Packet8 | Strategy::Bundle, _) => 5,
            (Strategy::Packet16x3, _) => 15,
            (Strategy::SharedCorners | Strategy::SharedCornersRays, _) => 16,
        }
    }
}
