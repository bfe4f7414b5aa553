//! [`PreparedTexture`]: a texture with the data structure its filter needs, built once
//! and shared read-only by all render threads.

use super::filter::{
    BilinearFilter, EwaFilter, Filter, LookupCache, NearestFilter, SatFilter, TexelFootprint,
    TrilinearFilter,
};
use super::level::TexelLevel;
use super::mip_chain::MipChain;
use super::moments::{SlopeMoments, SlopeStats};
use super::sat::SummedAreaTable;
use super::{ChannelMask, FilterKind, Texture};
use crate::footprint::UvFootprint;
use glam::Vec4;
use std::sync::Arc;

/// A texture made ready for one filter (tables or mip chains built once).
///
/// It keeps only its filter's data structure and the image's shape, not the source
/// texels: every filter builds its own copy, so a caller that hands over the last
/// reference to a [`Texture`] frees the decoded image as soon as the structure is built
/// ([`crate::render::Renderer::with_textures`]).
pub struct PreparedTexture {
    width: u32,
    height: u32,
    channels: u8,
    kind: FilterKind,
    filter: Box<dyn Filter>,
    /// A normal map's slope moments (SAT filter, [`ChannelMask::SLOPE_MOMENTS`]).
    moments: Option<SlopeMoments>,
}

impl PreparedTexture {
    /// Builds whatever `kind` needs for `texture`, and nothing else: a summed-area table
    /// of the channels the scene reads ([`Texture::channels_used`]) for
    /// [`FilterKind::Sat`] (which also serves magnification), a mip chain for
    /// trilinear and EWA, an `f32` copy of the image for nearest and bilinear. A SAT
    /// of a texture marked [`ChannelMask::SLOPE_MOMENTS`] gets its slope-moment tables
    /// as well ([`SlopeMoments`]).
    pub fn new(texture: Arc<Texture>, kind: FilterKind) -> Self {
        let image = &texture.image;
        let (ws, wt) = (texture.sampler.wrap_s, texture.sampler.wrap_t);
        let filter: Box<dyn Filter> = match kind {
            FilterKind::Nearest => {
                Box::new(NearestFilter::new(TexelLevel::from_image(image), ws, wt))
            }
            FilterKind::Bilinear => {
                Box::new(BilinearFilter::new(TexelLevel::from_image(image), ws, wt))
            }
            FilterKind::Trilinear => Box::new(TrilinearFilter::new(MipChain::new(image), ws, wt)),
            FilterKind::Ewa => Box::new(EwaFilter::new(MipChain::new(image), ws, wt)),
            FilterKind::Sat => {
                let sat = SummedAreaTable::with_channels(image, texture.channels_used);
                Box::new(SatFilter::new(sat, ws, wt))
            }
        };
        let moments = (kind == FilterKind::Sat
            && texture.channels_used.contains(ChannelMask::SLOPE_MOMENTS))
        .then(|| SlopeMoments::new(image, ws, wt))
        .flatten();
        Self {
            width: image.width,
            height: image.height,
            channels: image.channels,
            kind,
            filter,
            moments,
        }
    }

    /// The slope statistics of a normal map over `footprint` (LEAN mapping,
    /// [`super::moments`]), when its moment tables were built; `cache` as in
    /// [`PreparedTexture::sample_cached`] (the normal map's own lookup of the same
    /// footprint leaves its boxes there).
    pub fn slope_stats_cached(
        &self,
        footprint: &UvFootprint,
        cache: &mut LookupCache,
    ) -> Option<SlopeStats> {
        let m = self.moments.as_ref()?;
        let fp = TexelFootprint::from_uv(footprint, self.width, self.height);
        Some(m.stats(&fp, cache))
    }

    /// The filtered RGBA value over `footprint` (channels expanded: 1 -> LLL1,
    /// 2 -> LLLA, 3 -> RGB1). The footprint is in the texture's UV space, i.e. after
    /// `KHR_texture_transform` ([`UvFootprint::transformed`]).
    pub fn sample(&self, footprint: &UvFootprint) -> Vec4 {
        let fp = TexelFootprint::from_uv(footprint, self.width, self.height);
        expand(self.filter.filter(&fp), self.channels)
    }

    /// [`PreparedTexture::sample`] for one of several lookups of the same footprint
    /// (a material's textures at one shading point): what `cache` holds from the
    /// previous lookup is reused when the texel-space footprint is the same (equal
    /// sizes and UV transforms), else replaced. The same value as `sample`.
    pub fn sample_cached(&self, footprint: &UvFootprint, cache: &mut LookupCache) -> Vec4 {
        let fp = TexelFootprint::from_uv(footprint, self.width, self.height);
        expand(self.filter.filter_cached(&fp, cache), self.channels)
    }

    /// The filter this texture was prepared for.
    pub fn kind(&self) -> FilterKind {
        self.kind
    }

    /// Width and height of the source image, in texels.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Bytes of the filter's data structure per texel (slope-moment tables included).
    pub fn bytes_per_texel(&self) -> f64 {
        self.filter.bytes_per_texel() + self.moments.as_ref().map_or(0.0, |m| m.bytes_per_texel())
    }
}

/// glTF channel expansion (spec §3.8.4 / §5.24 "images": grey, grey-alpha, RGB, RGBA).
pub fn expand(v: [f32; 4], channels: u8) -> Vec4 {
    match channels {
        0 | 1 => Vec4::new(v[0], v[0], v[0], 1.0),
        2 => Vec4::new(v[0], v[0], v[0], v[1]),
        3 => Vec4::new(v[0], v[1], v[2], 1.0),
        _ => Vec4::from_array(v),
    }
}
