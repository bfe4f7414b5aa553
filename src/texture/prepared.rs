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
    /// The filter over the image's channels; `None` for a normal map whose every value
    /// comes from its slope moments.
    filter: Option<Box<dyn Filter>>,
    /// A base normal map's slope moments (SAT filter, [`ChannelMask::NORMAL_MAP`]).
    moments: Option<SlopeMoments>,
    /// Whether the RGB values are the normal of the slope moments
    /// ([`SlopeStats::encoded_normal`]) rather than the table's.
    normal_from_moments: bool,
}

impl PreparedTexture {
    /// [`PreparedTexture::with_moments`] with slope moments for base normal maps.
    pub fn new(texture: Arc<Texture>, kind: FilterKind) -> Self {
        Self::with_moments(texture, kind, true)
    }

    /// Builds whatever `kind` needs for `texture`, and nothing else: a summed-area table
    /// of the channels the scene reads ([`Texture::channels_used`]) for
    /// [`FilterKind::Sat`] (which also serves magnification), a mip chain for
    /// trilinear and EWA, an `f32` copy of the image for nearest and bilinear.
    ///
    /// With `slope_moments`, a SAT of a base normal map ([`ChannelMask::NORMAL_MAP`])
    /// keeps its slope moments instead of an RGB table ([`SlopeMoments`], 20 instead of
    /// 12 bytes a texel where LEAN mapping needs both): its RGB lookups return the
    /// moments' filtered normal ([`SlopeStats::encoded_normal`]). An image that is also
    /// read as colour keeps its RGB table for those lookups.
    pub fn with_moments(texture: Arc<Texture>, kind: FilterKind, slope_moments: bool) -> Self {
        let image = &texture.image;
        let (ws, wt) = (texture.sampler.wrap_s, texture.sampler.wrap_t);
        let used = texture.channels_used;
        let moments =
            (kind == FilterKind::Sat && slope_moments && used.contains(ChannelMask::NORMAL_MAP))
                .then(|| SlopeMoments::new(image, ws, wt))
                .flatten();
        // With moments, the normal map's RGB needs no table unless read otherwise too.
        let table_mask =
            if moments.is_some() { used.without(ChannelMask::NORMAL_MAP) } else { used };
        let normal_from_moments = moments.is_some() && !table_mask.contains(ChannelMask::RGB);
        let filter: Option<Box<dyn Filter>> = match kind {
            FilterKind::Nearest => {
                Some(Box::new(NearestFilter::new(TexelLevel::from_image(image), ws, wt)))
            }
            FilterKind::Bilinear => {
                Some(Box::new(BilinearFilter::new(TexelLevel::from_image(image), ws, wt)))
            }
            FilterKind::Trilinear => {
                Some(Box::new(TrilinearFilter::new(MipChain::new(image), ws, wt)))
            }
            FilterKind::Ewa => Some(Box::new(EwaFilter::new(MipChain::new(image), ws, wt))),
            FilterKind::Sat
                if normal_from_moments && table_mask.source_channels(image.channels).1 == 0 =>
            {
                None
            }
            FilterKind::Sat => {
                let sat = SummedAreaTable::with_channels(image, table_mask);
                Some(Box::new(SatFilter::new(sat, ws, wt)))
            }
        };
        Self {
            width: image.width,
            height: image.height,
            channels: image.channels,
            kind,
            filter,
            moments,
            normal_from_moments,
        }
    }

    /// The slope statistics of a normal map over `footprint` (LEAN mapping,
    /// [`super::moments`]), when its moment tables were built; `cache` as in
    /// [`PreparedTexture::sample_cached`] (the normal map's own lookup of the same
    /// footprint leaves its boxes and its statistics there).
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
        let v = self.filter.as_ref().map_or(Vec4::W, |f| expand(f.filter(&fp), self.channels));
        self.with_moment_normal(v, &fp, &mut LookupCache::default())
    }

    /// [`PreparedTexture::sample`] for one of several lookups of the same footprint
    /// (a material's textures at one shading point): what `cache` holds from the
    /// previous lookup is reused when the texel-space footprint is the same (equal
    /// sizes and UV transforms), else replaced. The same value as `sample`.
    pub fn sample_cached(&self, footprint: &UvFootprint, cache: &mut LookupCache) -> Vec4 {
        let fp = TexelFootprint::from_uv(footprint, self.width, self.height);
        let v = match &self.filter {
            Some(f) => expand(f.filter_cached(&fp, cache), self.channels),
            None => Vec4::W,
        };
        self.with_moment_normal(v, &fp, cache)
    }

    /// `v` with its RGB replaced by the slope moments' normal where that is the
    /// texture's RGB ([`PreparedTexture::with_moments`]).
    fn with_moment_normal(&self, v: Vec4, fp: &TexelFootprint, cache: &mut LookupCache) -> Vec4 {
        match (&self.moments, self.normal_from_moments) {
            (Some(m), true) => m.stats(fp, cache).encoded_normal().extend(v.w),
            _ => v,
        }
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
        let table = self.filter.as_ref().map_or(0.0, |f| f.bytes_per_texel());
        table + self.moments.as_ref().map_or(0.0, |m| m.bytes_per_texel())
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
