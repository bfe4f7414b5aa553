//! Wide-node layout: 8 children per node, child boxes stored structure-of-arrays so one
//! 8-lane SIMD instruction tests one slab of all children (Embree's BVH8 layout,
//! Wald et al. 2008 "Getting rid of packets"; Ernst & Greiner 2008 "Multi bounding
//! volume hierarchies").

/// Children per node.
pub const WIDTH: usize = 8;

/// Largest leaf: one leaf is one [`super::triangle::Tri4`] block.
pub const MAX_LEAF: usize = 4;

/// Index of each slab row in [`Node8::bounds`].
pub const LO_X: usize = 0;
/// See [`LO_X`].
pub const HI_X: usize = 3;

/// A child reference: an inner node, a leaf (a triangle block with 1..=4 triangles),
/// or an empty slot.
///
/// Bit 31 set marks a leaf; then bits 29..31 hold `count - 1` and bits 0..29 the block
/// index. [`EMPTY`] marks unused slots (whose boxes are inverted, so they never hit).
pub type ChildRef = u32;

/// Unused child slot.
pub const EMPTY: ChildRef = u32::MAX;
const LEAF_BIT: u32 = 1 << 31;
const COUNT_SHIFT: u32 = 29;
/// Largest block index a leaf reference can hold.
pub const MAX_BLOCKS: usize = 1 << COUNT_SHIFT;

/// Makes a leaf reference to `block` holding `count` (1..=4) triangles.
#[inline]
pub fn leaf_ref(block: usize, count: usize) -> ChildRef {
    debug_assert!(block < MAX_BLOCKS && (1..=MAX_LEAF).contains(&count));
    LEAF_BIT | (((count - 1) as u32) << COUNT_SHIFT) | block as u32
}

/// Whether `r` is a leaf (or [`EMPTY`]).
#[inline]
pub fn is_leaf(r: ChildRef) -> bool {
    r & LEAF_BIT != 0
}

/// Block index and triangle count of leaf reference `r`.
#[inline]
pub fn leaf_parts(r: ChildRef) -> (usize, usize) {
    ((r & (MAX_BLOCKS as u32 - 1)) as usize, (((r >> COUNT_SHIFT) & 3) + 1) as usize)
}

/// An 8-wide node: 6 rows of 8 bounds (`lo x, lo y, lo z, hi x, hi y, hi z`) and 8 child
/// references. Valid children are packed at the front; the rest are [`EMPTY`] with
/// `lo = +inf, hi = -inf`. 256 bytes, cache-line aligned.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub struct Node8 {
    /// Child boxes, structure-of-arrays: `bounds[row][child]`.
    pub bounds: [[f32; WIDTH]; 6],
    /// Child references.
    pub child: [ChildRef; WIDTH],
    /// Bit `c` set when slot `c` holds a child (group tests, whose interval bounds can
    /// pass inverted boxes, mask with it).
    pub valid: u32,
}

impl Node8 {
    /// A node with every slot empty.
    pub fn empty() -> Self {
        let mut bounds = [[f32::INFINITY; WIDTH]; 6];
        for row in &mut bounds[HI_X..] {
            *row = [f32::NEG_INFINITY; WIDTH];
        }
        Self { bounds, child: [EMPTY; WIDTH], valid: 0 }
    }

    /// Stores child `c` with box `lo..hi`.
    pub fn set(&mut self, c: usize, lo: [f32; 3], hi: [f32; 3], r: ChildRef) {
        for a in 0..3 {
            self.bounds[LO_X + a][c] = lo[a];
            self.bounds[HI_X + a][c] = hi[a];
        }
        self.child[c] = r;
        self.valid |= 1 << c;
    }

    /// Box of child `c`.
    #[inline]
    pub fn child_box(&self, c: usize) -> ([f32; 3], [f32; 3]) {
        let b = &self.bounds;
        ([b[0][c], b[1][c], b[2][c]], [b[3][c], b[4][c], b[5][c]])
    }

    /// Number of valid (packed) children.
    #[inline]
    pub fn len(&self) -> usize {
        self.child.iter().take_while(|&&r| r != EMPTY).count()
    }

    /// Whether the node has no children (only the root of an empty scene).
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.child[0] == EMPTY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn leaf_refs_round_trip() {
        for &(b, c) in &[(0, 1), (7, 4), (MAX_BLOCKS - 1, 3), (12345, 2)] {
            let r = leaf_ref(b, c);
            assert!(is_leaf(r));
            assert_ne!(r, EMPTY);
            assert_eq!(leaf_parts(r), (b, c));
        }
        assert!(!is_leaf(5));
        assert_eq!(std::mem::size_of::<Node8>(), 256);
    }
}
