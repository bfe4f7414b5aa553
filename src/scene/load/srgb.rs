//! The sRGB electro-optical transfer function (IEC 61966-2-1:1999, section 5.2),
//! applied exactly (in f64) through look-up tables to 16-bit linear fixed point.

use crate::texture::Store;
use std::sync::OnceLock;

/// sRGB-encoded value in [0, 1] to linear light in [0, 1].
fn eotf(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn to_u16(linear: f64) -> u16 {
    (linear.clamp(0.0, 1.0) * 65535.0).round() as u16
}

/// Linear 16-bit value of every 8-bit sRGB code.
pub(crate) fn lut8() -> &'static [u16; 256] {
    static LUT: OnceLock<[u16; 256]> = OnceLock::new();
    LUT.get_or_init(|| std::array::from_fn(|i| to_u16(eotf(i as f64 / 255.0))))
}

/// Linear 16-bit value of every 16-bit sRGB code.
pub(crate) fn lut16() -> &'static [u16] {
    static LUT: OnceLock<Vec<u16>> = OnceLock::new();
    LUT.get_or_init(|| (0..=u16::MAX).map(|i| to_u16(eotf(i as f64 / 65535.0))).collect())
}

/// Decodes interleaved sRGB texels with `channels` channels to linear 16-bit. The
/// alpha channel (the last of 2 or 4) is linear already and only widened.
pub(crate) fn decode_u8(data: &[u8], channels: usize) -> Store<u16> {
    let lut = lut8();
    let has_alpha = channels == 2 || channels == 4;
    let mut out = Store::zeroed(data.len());
    for (i, (o, &v)) in out.iter_mut().zip(data).enumerate() {
        *o = if has_alpha && i % channels == channels - 1 {
            u16::from(v) * 257
        } else {
            lut[v as usize]
        };
    }
    out
}

/// As [`decode_u8`] for 16-bit sRGB texels.
pub(crate) fn decode_u16(data: &[u16], channels: usize) -> Store<u16> {
    let lut = lut16();
    let has_alpha = channels == 2 || channels == 4;
    let mut out = Store::zeroed(data.len());
    for (i, (o, &v)) in out.iter_mut().zip(data).enumerate() {
        *o = if has_alpha && i % channels == channels - 1 { v } else { lut[v as usize] };
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_matches_the_standard() {
        let lut = lut8();
        assert_eq!(lut[0], 0);
        assert_eq!(lut[255], 65535);
        // 128/255 = 0.50196 -> ((0.50196 + 0.055) / 1.055)^2.4 = 0.21586 -> 14146.
        assert_eq!(lut[128], 14146);
        // Linear segment: 10/255 / 12.92 * 65535 = 198.9 -> 199.
        assert_eq!(lut[10], 199);
        assert!(lut.windows(2).all(|w| w[0] < w[1]), "strictly increasing");
    }

    #[test]
    fn alpha_is_only_widened() {
        assert_eq!(decode_u8(&[255, 128], 2)[..], [65535, 128 * 257]);
        assert_eq!(decode_u16(&[65535, 1234, 0, 7], 4)[..], [65535, lut16()[1234], 0, 7]);
    }
}
