//! A group of up to 16 rays in structure-of-arrays form, as the packet traversal
//! ([`super::packet`]) and the packet kernels ([`super::kernels`], [`super::simd`]) see
//! it: the [`Packet`] itself, its lane [`Mask`], the per-lane results of a triangle test
//! ([`TriLanes`]) and the group's interval bounds ([`Frustum`]). Plain data, no
//! traversal: the kernels and the loops both build on it.

use crate::accel::MAX_PACKET;
use crate::ray::{Ray, RayBlock};

/// Lane mask of a packet.
pub type Mask = u16;

/// Up to 16 rays, structure-of-arrays, for box tests and triangle tests over rays.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub struct Packet {
    /// Origins `o[axis][lane]`.
    pub o: [[f32; MAX_PACKET]; 3],
    /// Safe reciprocal directions `inv[axis][lane]`.
    pub inv: [[f32; MAX_PACKET]; 3],
    /// Lower bounds of the ray intervals.
    pub tnear: [f32; MAX_PACKET],
    /// Upper bounds: the current closest hit (or `-inf` for finished any-hit rays).
    pub tfar: [f32; MAX_PACKET],
    /// Watertight shear constants per lane (`WatertightRay::{sx, sy, sz}`).
    pub shear: [[f32; MAX_PACKET]; 3],
    /// The axis permutation `(kx, ky, kz)` of the watertight test, when every active
    /// ray shares it (then one triangle can be tested against all rays at once).
    pub perm: Option<[usize; 3]>,
}

impl Packet {
    /// Packs `rays` (at most 16); lanes past the end and rays with an empty interval
    /// are inactive. Returns the packet and its active mask.
    #[inline(always)]
    pub fn new(rays: &[Ray]) -> (Self, Mask) {
        let mut o = [[0.0; MAX_PACKET]; 3];
        // Padding lanes get direction +z and an empty interval: harmless, and inactive.
        let mut d = [[0.0; MAX_PACKET], [0.0; MAX_PACKET], [1.0; MAX_PACKET]];
        let mut tnear = [1.0; MAX_PACKET];
        let mut tfar = [f32::NEG_INFINITY; MAX_PACKET];
        let n = rays.len().min(MAX_PACKET);
        for (l, r) in rays[..n].iter().enumerate() {
            for a in 0..3 {
                o[a][l] = r.org[a];
                d[a][l] = r.dir[a];
            }
            tnear[l] = r.tnear;
            tfar[l] = r.tfar;
        }
        Self::from_lanes(o, d, tnear, tfar)
    }

    /// Packs a structure-of-arrays block: whole-array copies, no per-ray conversion.
    /// Lanes with an empty (or NaN) interval are inactive, as in [`Packet::new`].
    #[inline(always)]
    pub fn from_block(b: &RayBlock) -> (Self, Mask) {
        Self::from_lanes([b.org_x, b.org_y, b.org_z], [b.dir_x, b.dir_y, b.dir_z], b.tnear, b.tfar)
    }

    /// The packet of rays given lane by lane: origins `o[axis][lane]`, directions
    /// `d[axis][lane]` and intervals.
    ///
    /// Written lane-parallel (loops over all 16 lanes of selects, no per-lane branches)
    /// so that, inlined into the AVX traversal, it vectorises; the values are those of
    /// [`super::triangle::safe_rcp`] and [`crate::accel::triangle::WatertightRay::new`]
    /// (the same comparisons and divisions).
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // Lane loops over several arrays in lockstep.
    fn from_lanes(
        o: [[f32; MAX_PACKET]; 3],
        d: [[f32; MAX_PACKET]; 3],
        tnear: [f32; MAX_PACKET],
        tfar: [f32; MAX_PACKET],
    ) -> (Self, Mask) {
        const TINY: f32 = 1e-18;
        // Built in place (the arrays are large; temporaries would be copied in).
        let mut p = Packet {
            o,
            inv: [[0.0; MAX_PACKET]; 3],
            tnear,
            tfar,
            shear: [[0.0; MAX_PACKET]; 3],
            perm: None,
        };
        for a in 0..3 {
            for l in 0..MAX_PACKET {
                let x = d[a][l];
                let r = 1.0 / x;
                p.inv[a][l] = if x.abs() < TINY { (1.0 / TINY).copysign(x) } else { r };
            }
        }
        // The watertight permutation per lane (as `WatertightRay::new`), as a key
        // `kz | (dir[kz] < 0) << 2`, and the shear constants.
        let mut key = [0u32; MAX_PACKET];
        let mut live = [0u32; MAX_PACKET];
        for l in 0..MAX_PACKET {
            let (x, y, z) = (d[0][l], d[1][l], d[2][l]);
            let (ax, ay, az) = (x.abs(), y.abs(), z.abs());
            // kz = 0 if |x| is largest, 1 if |y|, else 2 (ties as WatertightRay::new).
            let zx = ax > ay && ax > az;
            let x_over_y = ax > ay;
            let zy = !x_over_y && ay > az;
            let dz = if zx {
                x
            } else if zy {
                y
            } else {
                z
            };
            // (kx, ky) = (kz + 1, kz + 2) mod 3, swapped when dir[kz] < 0.
            let d1 = if zx {
                y
            } else if zy {
                z
            } else {
                x
            };
            let d2 = if zx {
                z
            } else if zy {
                x
            } else {
                y
            };
            let neg = dz < 0.0;
            let (dx, dy) = if neg { (d2, d1) } else { (d1, d2) };
            p.shear[0][l] = dx / dz;
            p.shear[1][l] = dy / dz;
            p.shear[2][l] = 1.0 / dz;
            let kz = if zx {
                0
            } else if zy {
                1
            } else {
                2
            };
            key[l] = kz | (neg as u32) << 2;
            live[l] = (p.tnear[l] <= p.tfar[l]) as u32;
        }
        let mut active: Mask = 0;
        for l in 0..MAX_PACKET {
            active |= (live[l] as Mask) << l;
        }
        if active != 0 {
            let k0 = key[active.trailing_zeros() as usize];
            let mut differ = 0u32;
            for l in 0..MAX_PACKET {
                differ |= (key[l] != k0) as u32 & live[l];
            }
            if differ == 0 {
                let kz = (k0 & 3) as usize;
                let (kx, ky) = ((kz + 1) % 3, (kz + 2) % 3);
                p.perm = Some(if k0 & 4 != 0 { [ky, kx, kz] } else { [kx, ky, kz] });
            }
        }
        (p, active)
    }
}

/// Scalar reference of a masked lane range: the smallest and largest of `x` over the
/// lanes of `mask`, NaN lanes skipped (as `f32::min`/`max` skip them); `(+inf, -inf)`
/// when no lane counts. The SIMD form is [`super::kernels::Kernels::lane_range`].
#[inline]
pub fn lane_range_scalar(x: &[f32; MAX_PACKET], mask: Mask) -> (f32, f32) {
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    let mut m = mask;
    while m != 0 {
        let l = m.trailing_zeros() as usize;
        m &= m - 1;
        (lo, hi) = (lo.min(x[l]), hi.max(x[l]));
    }
    (lo, hi)
}

/// Per-lane results of one triangle against a packet ([`super::kernels::scalar::packet_tri_scalar`]).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub struct TriLanes {
    /// Distance per lane (meaningful on hit lanes).
    pub t: [f32; MAX_PACKET],
    /// Weight of vertex 1 per lane.
    pub u: [f32; MAX_PACKET],
    /// Weight of vertex 2 per lane.
    pub v: [f32; MAX_PACKET],
}

impl TriLanes {
    /// All zeros.
    pub const fn new() -> Self {
        Self { t: [0.0; MAX_PACKET], u: [0.0; MAX_PACKET], v: [0.0; MAX_PACKET] }
    }
}

impl Default for TriLanes {
    fn default() -> Self {
        Self::new()
    }
}

/// Interval bounds of a group's rays, per axis, for [`super::kernels::scalar::frustum_scalar`].
#[derive(Clone, Copy, Debug)]
pub struct Frustum {
    /// Row of the node bounds holding each axis's near plane (for the group's sign).
    pub near: [usize; 3],
    /// Row holding the far plane.
    pub far: [usize; 3],
    /// Origin bound that minimises the near distance (`max o` for positive directions).
    pub o_near: [f32; 3],
    /// Origin bound that maximises the far distance.
    pub o_far: [f32; 3],
    /// Smallest and largest reciprocal direction.
    pub imin: [f32; 3],
    /// See `imin`.
    pub imax: [f32; 3],
    /// Axes whose direction signs differ within the group: they do not cull.
    pub mixed: [bool; 3],
    /// Smallest `tnear` of the group.
    pub tnear: f32,
}

impl Frustum {
    /// Bounds the rays of `active` in `p` (at least one), with the scalar reference
    /// reductions ([`lane_range_scalar`]); the traversal computes the same ranges with
    /// its kernels and calls [`Frustum::from_ranges`].
    pub fn new(p: &Packet, active: Mask) -> Self {
        let r = |x: &[f32; MAX_PACKET]| lane_range_scalar(x, active);
        let o = [r(&p.o[0]), r(&p.o[1]), r(&p.o[2])];
        let inv = [r(&p.inv[0]), r(&p.inv[1]), r(&p.inv[2])];
        Self::from_ranges(o, inv, r(&p.tnear).0)
    }

    /// The bounds from the `(min, max)` ranges of the rays' origins and reciprocal
    /// directions per axis and their smallest `tnear`.
    #[inline(always)]
    pub fn from_ranges(o: [(f32, f32); 3], inv: [(f32, f32); 3], tnear: f32) -> Self {
        let mut f = Frustum {
            near: [0, 1, 2],
            far: [3, 4, 5],
            o_near: [0.0; 3],
            o_far: [0.0; 3],
            imin: [inv[0].0, inv[1].0, inv[2].0],
            imax: [inv[0].1, inv[1].1, inv[2].1],
            mixed: [false; 3],
            tnear,
        };
        let omin = [o[0].0, o[1].0, o[2].0];
        let omax = [o[0].1, o[1].1, o[2].1];
        for a in 0..3 {
            if f.imin[a] >= 0.0 {
                // (lo - o) * inv is smallest at o = max o; (hi - o) * inv largest at min o.
                (f.near[a], f.far[a], f.o_near[a], f.o_far[a]) = (a, a + 3, omax[a], omin[a]);
            } else if f.imax[a] < 0.0 {
                (f.near[a], f.far[a], f.o_near[a], f.o_far[a]) = (a + 3, a, omin[a], omax[a]);
            } else {
                f.mixed[a] = true;
            }
        }
        f
    }
}
