//! glTF wrap modes applied to integer texel indices (glTF 2.0 spec §3.8.4 "Samplers";
//! the same rules as OpenGL 4.6 §8.14.2, Table 8.20).

use super::WrapMode;

/// Maps a (possibly out-of-range) texel index `i` onto `0..n` under `mode`.
///
/// `n` must be at least 1. REPEAT takes `i mod n`; MIRRORED_REPEAT reflects every other
/// copy (period `2n`, so indices `-1` and `n` map to `0` and `n - 1`); CLAMP_TO_EDGE
/// extends the edge texels.
pub fn wrap_index(i: i64, n: u32, mode: WrapMode) -> u32 {
    let n = i64::from(n.max(1));
    let w = match mode {
        WrapMode::Repeat => i.rem_euclid(n),
        WrapMode::MirroredRepeat => {
            let m = i.rem_euclid(2 * n);
            if m < n {
                m
            } else {
                2 * n - 1 - m
            }
        }
        WrapMode::ClampToEdge => i.clamp(0, n - 1),
    };
    // `w` is in 0..n by construction, and n fits u32.
    w as u32
}

/// `floor(x)` without a library call (baseline x86-64 has no rounding instruction, so
/// `f64::floor` is a call into libm): exact for every finite `x` (beyond `2^52` every
/// float is an integer already); NaN and infinities pass through.
#[inline]
pub fn floor(x: f64) -> f64 {
    const INTEGRAL: f64 = 4_503_599_627_370_496.0; // 2^52
    if x.is_nan() || x.abs() >= INTEGRAL {
        return x;
    }
    // |x| < 2^52: the truncation fits i64 exactly.
    let t = x as i64 as f64;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

/// `ceil(x)`, as [`floor`].
#[inline]
pub fn ceil(x: f64) -> f64 {
    -floor(-x)
}

/// `floor(x)` as an index, saturating far outside the i64 range and mapping NaN to 0,
/// so wrapping never sees an undefined conversion.
pub fn floor_index(x: f64) -> i64 {
    if x.is_nan() {
        0
    } else {
        // `as` saturates for out-of-range floats.
        floor(x).clamp(-(2f64.powi(52)), 2f64.powi(52)) as i64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repeat_wraps_negative_indices() {
        assert_eq!(wrap_index(-1, 4, WrapMode::Repeat), 3);
        assert_eq!(wrap_index(4, 4, WrapMode::Repeat), 0);
        assert_eq!(wrap_index(-9, 4, WrapMode::Repeat), 3);
    }

    #[test]
    fn mirrored_repeat_reflects_every_other_copy() {
        let got: Vec<u32> = (-4..8).map(|i| wrap_index(i, 3, WrapMode::MirroredRepeat)).collect();
        // Indices -4..8 over copies [-6,-3) [-3,0) [0,3) [3,6) [6,9):
        // plain, mirrored, plain, mirrored, plain.
        assert_eq!(got, vec![2, 2, 1, 0, 0, 1, 2, 2, 1, 0, 0, 1]);
        assert_eq!(wrap_index(5, 1, WrapMode::MirroredRepeat), 0);
    }

    #[test]
    fn clamp_to_edge_extends_edges() {
        assert_eq!(wrap_index(-7, 5, WrapMode::ClampToEdge), 0);
        assert_eq!(wrap_index(70, 5, WrapMode::ClampToEdge), 4);
        assert_eq!(wrap_index(2, 5, WrapMode::ClampToEdge), 2);
    }

    #[test]
    fn floor_and_ceil_match_the_library() {
        let xs = [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            2.5e15,
            -2.5e15,
            1e300,
            -1e300,
            4503599627370495.5,
            -7.25,
            3.0 - 1e-16,
        ];
        for x in xs {
            assert_eq!(floor(x), x.floor(), "floor {x}");
            assert_eq!(ceil(x), x.ceil(), "ceil {x}");
        }
        assert!(floor(f64::NAN).is_nan());
        assert_eq!(floor(f64::NEG_INFINITY), f64::NEG_INFINITY);
    }

    #[test]
    fn floor_index_is_total() {
        assert_eq!(floor_index(-0.5), -1);
        assert_eq!(floor_index(f64::NAN), 0);
        assert!(floor_index(f64::INFINITY) > 0);
        assert!(floor_index(f64::NEG_INFINITY) < 0);
    }
}
