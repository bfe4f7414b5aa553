//! The raw-C Embree baseline: `benches/embree_c/trace16.c`, compiled by `build.rs`
//! against the same Embree headers and library as the wrapper.
//!
//! `satrender bench` times it beside the wrapper on the same scene and the same ray
//! blocks (row `"backend": "embree-c"`), so the wrapper's overhead over plain C is
//! measured in every run. It is not used for rendering: unlike the wrapper it does not
//! re-trace edge ties singly (a few in 10^5 rays may name the other triangle of an
//! edge). Like the wrapper it checks each lane for Embree's preconditions.

use super::scene::CommittedScene;
use super::sys;
use crate::ray::{HitBlock, RayBlock};

extern "C" {
    fn satrender_embree_c_trace16(
        scene: sys::RTCScene,
        rays: *const RayBlock,
        hits: *mut HitBlock,
        n: usize,
    );
    fn satrender_embree_c_ray_block_size() -> usize;
    fn satrender_embree_c_hit_block_size() -> usize;
}

/// Whether the C file's block structs have the Rust structs' sizes (their fields are
/// declared in the same order with the same types; see the C file).
pub fn layouts_agree() -> bool {
    // SAFETY: both functions take nothing and return a constant.
    let (r, h) =
        unsafe { (satrender_embree_c_ray_block_size(), satrender_embree_c_hit_block_size()) };
    r == std::mem::size_of::<RayBlock>() && h == std::mem::size_of::<HitBlock>()
}

/// Closest hits of `rays` into `hits` (the shorter length counts) through the C code:
/// `rtcIntersect16`, COHERENT, one block per call. Lanes Embree would not accept
/// (non-finite, `tnear < 0`, `tnear > tfar`) miss.
pub fn trace_blocks(scene: &CommittedScene, rays: &[RayBlock], hits: &mut [HitBlock]) {
    let n = rays.len().min(hits.len());
    assert!(layouts_agree(), "C and Rust ray/hit block layouts differ");
    // SAFETY: the scene is committed and alive for the borrow; `rays` and `hits` point
    // to `n` valid, 64-byte aligned blocks (RayBlock/HitBlock are align(64), as
    // RTCRayHit16 needs only for the C function's own stack packet) whose layouts the
    // C structs match (sizes checked above, same field order and types); `hits` is
    // exclusively borrowed. The C code passes Embree only lanes that meet its
    // preconditions (finite, 0 <= tnear <= tfar).
    unsafe { satrender_embree_c_trace16(scene.raw(), rays.as_ptr(), hits.as_mut_ptr(), n) }
}

#[cfg(test)]
mod tests {
    #[test]
    fn c_block_structs_match_the_rust_ones() {
        assert!(super::layouts_agree());
    }
}
