//! A group of up to 16 rays in structure-of-arrays form, as the packet traversal
//! ([`super::packet`]) and the packet kernels ([`super::kernels`], [`super::simd`]) see
//! it: the [`Packet`] itself, its lane [`Mask`], the per-lane results of a triangle test
//! ([`TriLanes`]) and the group's interval bounds ([`Frustum`]). Plain data, no
//! traversal: the kernels and the loops both build on it.

use crate::accel::MAX_PACKET;
use crate::ray::Ray;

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
    ///
    /// Written lane-parallel (structure-of-arrays loops of selects, no per-lane
    /// branches) so that, inlined into the AVX traversal, it vectorises; the values
    /// are those of [`super::triangle::safe_rcp`] and
    /// [`crate::accel::triangle::WatertightRay::new`] (the same divisions).
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // Lane loops over several arrays in lockstep.
    pub fn new(rays: &[Ray]) -> (Self, Mask) {
        let mut p = Packet {
            o: [[0.0; MAX_PACKET]; 3],
            inv: [[1.0; MAX_PACKET]; 3],
            tnear: [1.0; MAX_PACKET],
            tfar: [f32::NEG_INFINITY; MAX_PACKET],
            shear: [[0.0; MAX_PACKET]; 3],
            perm: None,
        };
        // Padding lanes get direction +z: harmless, and inactive anyway.
        let mut d = [[0.0; MAX_PACKET], [0.0; MAX_PACKET], [1.0; MAX_PACKET]];
        let n = rays.len().min(MAX_PACKET);
        for (l, r) in rays[..n].iter().enumerate() {
            for a in 0..3 {
                p.o[a][l] = r.org[a];
                d[a][l] = r.dir[a];
            }
            p.tnear[l] = r.tnear;
            p.tfar[l] = r.tfar;
        }
        const TINY: f32 = 1e-18;
        for a in 0..3 {
            for l in 0..MAX_PACKET {
                let x = d[a][l];
                let r = 1.0 / x;
                p.inv[a][l] = if x.abs() < TINY { (1.0 / TINY).copysign(x) } else { r };
            }
        }
        // The watertight permutation per lane (as `WatertightRay::new`), as a key
        // `kz | (dir[kz] < 0) << 2`, and the shear constants.
        let mut key = [0u8; MAX_PACKET];
        let mut active: Mask = 0;
        for l in 0..MAX_PACKET {
            let (x, y, z) = (d[0][l], d[1][l], d[2][l]);
            let (ax, ay, az) = (x.abs(), y.abs(), z.abs());
            let kz: u8 = if ax > ay {
                if ax > az {
                    0
                } else {
                    2
                }
            } else if ay > az {
                1
            } else {
                2
            };
            let dz = if kz == 0 {
                x
            } else if kz == 1 {
                y
            } else {
                z
            };
            let neg = dz < 0.0;
            // (kx, ky) = (kz + 1, kz + 2) mod 3, swapped when dir[kz] < 0.
            let (d1, d2) = if kz == 0 {
                (y, z)
            } else if kz == 1 {
                (z, x)
            } else {
                (x, y)
            };
            let (dx, dy) = if neg { (d2, d1) } else { (d1, d2) };
            p.shear[0][l] = dx / dz;
            p.shear[1][l] = dy / dz;
            p.shear[2][l] = 1.0 / dz;
            key[l] = kz | (neg as u8) << 2;
            active |= ((l < n && p.tnear[l] <= p.tfar[l]) as Mask) << l;
        }
        if active != 0 {
            let k0 = key[active.trailing_zeros() as usize];
            let mut same = true;
            for (l, &k) in key.iter().enumerate() {
                same &= k == k0 || active & (1 << l) == 0;
            }
            if same {
                let kz = (k0 & 3) as usize;
                let (kx, ky) = ((kz + 1) % 3, (kz + 2) % 3);
                p.perm = Some(if k0 & 4 != 0 { [ky, kx, kz] } else { [kx, ky, kz] });
            }
        }
        (p, active)
    }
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
    /// Bounds the rays of `active` in `p` (at least one).
    pub fn new(p: &Packet, active: Mask) -> Self {
        let mut f = Frustum {
            near: [0, 1, 2],
            far: [3, 4, 5],
            o_near: [0.0; 3],
            o_far: [0.0; 3],
            imin: [f32::INFINITY; 3],
            imax: [f32::NEG_INFINITY; 3],
            mixed: [false; 3],
            tnear: f32::INFINITY,
        };
        let mut omin = [f32::INFINITY; 3];
        let mut omax = [f32::NEG_INFINITY; 3];
        let mut m = active;
        while m != 0 {
            let l = m.trailing_zeros() as usize;
            m &= m - 1;
            for a in 0..3 {
                omin[a] = omin[a].min(p.o[a][l]);
                omax[a] = omax[a].max(p.o[a][l]);
                f.imin[a] = f.imin[a].min(p.inv[a][l]);
                f.imax[a] = f.imax[a].max(p.inv[a][l]);
            }
            f.tnear = f.tnear.min(p.tnear[l]);
        }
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
