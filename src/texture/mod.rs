//! Textures: decoded linear texel images with glTF samplers, and the filters that
//! average them over a pixel's UV footprint (summed-area table by default).
//!
//! Layout: [`wrap`] (glTF wrap modes on texel indices), [`sat`] (exact summed-area
//! tables and O(1) wrapped box queries), [`level`] (an image level as `f32` texels),
//! [`mip_chain`] (the pyramid and its level convention), [`filter`] (nearest, bilinear,
//! trilinear, EWA and SAT behind one [`filter::Filter`] trait), [`moments`] (a normal
//! map's slope moments for LEAN mapping, in summed-area tables), [`store`] (large
//! texels and tables in mapped pages), and `prepared`
//! ([`PreparedTexture`]: builds what one [`FilterKind`] needs, expands channels).
//!
//! Conventions: glTF UV (0,0) is the top-left corner of the image; texel `(i, j)` covers
//! `[i, i+1) x [j, j+1)` of texel space, which is `uv * (W, H)`.

pub mod filter;
pub mod level;
pub mod mip_chain;
pub mod moments;
mod prepared;
pub mod sat;
pub mod store;
pub mod wrap;

pub use filter::LookupCache;
pub use prepared::{expand, PreparedTexture};
pub use store::Store;

/// Texel storage. Values are linear; integer formats are normalised (`x / 255`,
/// `x / 65535`). sRGB images are decoded to linear `U16` on load so the 8-bit
/// quantisation of the encoded values is not compounded. Large images live in mapped
/// pages ([`Store`]), so that freeing them after their tables are built returns the
/// memory (`Store::from(vec)` keeps a vector as it is).
#[derive(Clone, Debug, PartialEq)]
pub enum Texels {
    /// 8-bit linear data (normal maps, metallic-roughness, occlusion).
    U8(Store<u8>),
    /// 16-bit linear data (16-bit PNGs, and sRGB images decoded to linear).
    U16(Store<u16>),
    /// Floating-point linear data.
    F32(Store<f32>),
}

/// A decoded image: `width * height * channels` interleaved texels, rows top to
/// bottom (glTF UV (0,0) is the top-left corner of the first texel).
#[derive(Clone, Debug, PartialEq)]
pub struct TexelImage {
    /// Width in texels (>= 1).
    pub width: u32,
    /// Height in texels (>= 1).
    pub height: u32,
    /// Channels per texel, 1 to 4.
    pub channels: u8,
    /// The texel data.
    pub texels: Texels,
}

/// glTF sampler wrap mode, per axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub enum WrapMode {
    /// 10497: the texture tiles.
    #[default]
    Repeat,
    /// 33648: the texture tiles, every other copy mirrored.
    MirroredRepeat,
    /// 33071: the edge texels extend forever.
    ClampToEdge,
}

/// glTF magnification filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MagFilter {
    /// 9728.
    Nearest,
    /// 9729.
    Linear,
}

/// glTF minification filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MinFilter {
    /// 9728.
    Nearest,
    /// 9729.
    Linear,
    /// 9984.
    NearestMipmapNearest,
    /// 9985.
    LinearMipmapNearest,
    /// 9986.
    NearestMipmapLinear,
    /// 9987.
    LinearMipmapLinear,
}

/// glTF sampler.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Sampler {
    /// Wrap along U (glTF `wrapS`).
    pub wrap_s: WrapMode,
    /// Wrap along V (glTF `wrapT`).
    pub wrap_t: WrapMode,
    /// Magnification filter hint from the file.
    pub mag_filter: Option<MagFilter>,
    /// Minification filter hint from the file.
    pub min_filter: Option<MinFilter>,
}

/// The colour space the image was stored in before decoding to linear.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColorSpace {
    /// sRGB transfer function (base colour, emissive); decoded on load.
    Srgb,
    /// Linear data (normals, metallic-roughness, occlusion).
    Linear,
}

/// Which values of a texture's lookups a renderer reads: a set of the R, G, B, A
/// results after glTF channel expansion ([`expand`]). Tables store only the image
/// channels these need ([`ChannelMask::source_channels`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ChannelMask(u8);

impl ChannelMask {
    /// Nothing is read.
    pub const NONE: Self = Self(0);
    /// Red.
    pub const R: Self = Self(1);
    /// Green.
    pub const G: Self = Self(2);
    /// Blue.
    pub const B: Self = Self(4);
    /// Alpha.
    pub const A: Self = Self(8);
    /// Red, green and blue (normal, emissive and opaque base colour textures).
    pub const RGB: Self = Self(7);
    /// Green and blue: roughness and metalness (glTF 2.0 spec 3.9.2).
    pub const METAL_ROUGH: Self = Self(6);
    /// Every channel.
    pub const ALL: Self = Self(15);
    /// The RGB values, read as the base tangent-space normal map: a SAT-filtered
    /// texture can answer them from its slope moments ([`moments`], which LEAN mapping
    /// reads too) instead of an RGB table; without moment tables it stands for
    /// [`ChannelMask::RGB`].
    pub const NORMAL_MAP: Self = Self(16);

    /// Both sets.
    pub const fn union(self, other: Self) -> Self {
        Self(self.0 | other.0)
    }

    /// `self` without the values of `other`.
    pub const fn without(self, other: Self) -> Self {
        Self(self.0 & !other.0)
    }

    /// Whether every value of `other` is in `self`.
    pub const fn contains(self, other: Self) -> bool {
        self.0 & other.0 == other.0
    }

    /// The channels of an image with `channels` channels that hold these values, in
    /// ascending order, and how many there are. Expansion ([`expand`]): grey feeds R, G
    /// and B, grey-alpha's second channel is A, RGB images have no A.
    pub fn source_channels(self, channels: u8) -> ([usize; 4], usize) {
        let this = if self.contains(Self::NORMAL_MAP) { self.union(Self::RGB) } else { self };
        let rgb = this.0 & 7 != 0;
        let alpha = this.contains(Self::A);
        let wanted: [bool; 4] = match channels {
            0 | 1 => [rgb, false, false, false],
            2 => [rgb, alpha, false, false],
            3 => [this.contains(Self::R), this.contains(Self::G), this.contains(Self::B), false],
            _ => std::array::from_fn(|k| this.0 & (1 << k) != 0),
        };
        let mut out = [0usize; 4];
        let mut n = 0;
        for (k, _) in wanted.iter().enumerate().filter(|(_, &w)| w) {
            out[n] = k;
            n += 1;
        }
        (out, n)
    }
}

impl Default for ChannelMask {
    /// Every channel: a texture nobody described is read in full (not as a normal map).
    fn default() -> Self {
        Self::ALL
    }
}

/// A texture of the scene: one decoded image and its sampler.
#[derive(Clone, Debug)]
pub struct Texture {
    /// Image name or URI, for messages.
    pub name: String,
    /// Linear texels.
    pub image: TexelImage,
    /// Wrap modes and filter hints.
    pub sampler: Sampler,
    /// How the source image was encoded.
    pub source_color_space: ColorSpace,
    /// The values the scene's materials read from it (the loader sets this; tables
    /// store only these channels).
    pub channels_used: ChannelMask,
}

/// Which filter turns a footprint into a texture value (`--filter`, by
/// [`clap::ValueEnum`] like every enum of the command line).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, clap::ValueEnum)]
pub enum FilterKind {
    /// The texel under the footprint's centre.
    Nearest,
    /// Bilinear interpolation at the centre.
    Bilinear,
    /// Trilinear mip-mapping.
    #[value(alias = "mipmap")]
    Trilinear,
    /// Summed-area table box averages over the footprint (the default); anisotropic: long
    /// footprints are cut into up to 16 pieces along their major axis, one box each.
    #[default]
    Sat,
    /// Elliptical weighted average (pbrt-v4's parameters), the quality anchor.
    Ewa,
}

#[cfg(test)]
mod channel_mask_tests {
    use super::ChannelMask;

    #[test]
    fn without_removes_only_the_given_values() {
        let m = ChannelMask::A.union(ChannelMask::NORMAL_MAP);
        let w = m.without(ChannelMask::NORMAL_MAP);
        assert_eq!(w, ChannelMask::A);
        assert!(!w.contains(ChannelMask::NORMAL_MAP));
        assert_eq!(ChannelMask::ALL.without(ChannelMask::A), ChannelMask::RGB);
        assert_eq!(ChannelMask::RGB.without(ChannelMask::NORMAL_MAP), ChannelMask::RGB);
    }

    #[test]
    fn a_normal_map_reads_the_rgb_channels() {
        let n = ChannelMask::NORMAL_MAP;
        for channels in 1..=4 {
            assert_eq!(n.source_channels(channels), ChannelMask::RGB.source_channels(channels));
        }
        assert_eq!(n.union(ChannelMask::A).source_channels(4), ([0, 1, 2, 3], 4));
        assert_eq!(n.without(n).source_channels(3).1, 0);
    }
}
