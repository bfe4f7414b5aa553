//! Accessors (spec 3.6.2): typed views of buffer bytes, decoded by hand so that every
//! component type, `normalized`, `byteStride` and sparse substitution is supported —
//! including the integer vertex attributes of `KHR_mesh_quantization`, which the
//! `gltf` crate's readers do not decode.

use super::buffers::Buffers;
use super::draco::Decoded;
use super::error::{Diag, SceneError};
use gltf::json::accessor::{ComponentType, Type};
use gltf::json::validation::Checked;
use gltf::json::Root;

/// Everything an accessor read needs.
pub(crate) struct AccessorSource<'a> {
    /// The document.
    pub root: &'a Root,
    /// Its loaded buffers.
    pub buffers: &'a Buffers<'a>,
    /// Largest decoded array accepted, in bytes.
    pub max_bytes: u64,
    /// Accessors whose data was decompressed (KHR_draco_mesh_compression): read from
    /// these bytes instead of their (undefined) bufferView.
    pub decoded: &'a Decoded,
}

/// The vertex attributes the loader reads, each with its own allowed formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Semantic {
    /// `POSITION`.
    Position,
    /// `NORMAL`.
    Normal,
    /// `TANGENT`.
    Tangent,
    /// `TEXCOORD_n`.
    TexCoord,
    /// `COLOR_0`.
    Color,
    /// `JOINTS_n`: unsigned byte or short joint indices.
    Joints,
    /// `WEIGHTS_n`: float or normalized unsigned skin weights.
    Weights,
    /// Animation sampler input: float seconds.
    Time,
    /// A rotation quaternion (animation output, instance ROTATION): float or
    /// normalized integers.
    Rotation,
    /// A translation, scale or morph-target displacement: float, or integers under
    /// KHR_mesh_quantization.
    Vector3,
    /// Morph weights (animation output): float or normalized integers.
    Scalars,
    /// Inverse bind matrices: float 4x4.
    Matrix,
}

impl Semantic {
    fn name(self) -> &'static str {
        match self {
            Semantic::Position => "POSITION",
            Semantic::Normal => "NORMAL",
            Semantic::Tangent => "TANGENT",
            Semantic::TexCoord => "TEXCOORD",
            Semantic::Color => "COLOR",
            Semantic::Joints => "JOINTS",
            Semantic::Weights => "WEIGHTS",
            Semantic::Time => "animation input",
            Semantic::Rotation => "rotation",
            Semantic::Vector3 => "translation/scale/displacement",
            Semantic::Scalars => "morph weights",
            Semantic::Matrix => "inverseBindMatrices",
        }
    }

    /// Whether `(type, componentType, normalized)` is allowed: the core table of spec
    /// section 3.7.2.1, widened by the KHR_mesh_quantization table. Returns whether
    /// the combination needs KHR_mesh_quantization.
    fn check(self, ty: Type, ct: ComponentType, normalized: bool) -> Result<bool, String> {
        use ComponentType::*;
        let type_ok = match self {
            Semantic::Position | Semantic::Normal => ty == Type::Vec3,
            Semantic::Tangent => ty == Type::Vec4,
            Semantic::TexCoord => ty == Type::Vec2,
            Semantic::Color => matches!(ty, Type::Vec3 | Type::Vec4),
            Semantic::Joints | Semantic::Weights | Semantic::Rotation => ty == Type::Vec4,
            Semantic::Time | Semantic::Scalars => ty == Type::Scalar,
            Semantic::Vector3 => ty == Type::Vec3,
            Semantic::Matrix => ty == Type::Mat4,
        };
        if !type_ok {
            return Err(format!("{} cannot have type {}", self.name(), type_name(ty)));
        }
        let core = match self {
            Semantic::Position
            | Semantic::Normal
            | Semantic::Tangent
            | Semantic::Time
            | Semantic::Vector3
            | Semantic::Matrix => ct == F32,
            Semantic::TexCoord | Semantic::Color | Semantic::Weights => {
                ct == F32 || (normalized && matches!(ct, U8 | U16))
            }
            Semantic::Joints => !normalized && matches!(ct, U8 | U16),
            Semantic::Rotation | Semantic::Scalars => {
                ct == F32 || (normalized && matches!(ct, I8 | U8 | I16 | U16))
            }
        };
        if core {
            return Ok(false);
        }
        let quantized = match self {
            Semantic::Position | Semantic::Vector3 => matches!(ct, I8 | U8 | I16 | U16),
            Semantic::Normal | Semantic::Tangent => normalized && matches!(ct, I8 | I16),
            Semantic::TexCoord => matches!(ct, I8 | U8 | I16 | U16),
            Semantic::Color
            | Semantic::Joints
            | Semantic::Weights
            | Semantic::Time
            | Semantic::Rotation
            | Semantic::Scalars
            | Semantic::Matrix => false,
        };
        if quantized {
            Ok(true)
        } else {
            Err(format!(
                "{} cannot use componentType {}{}",
                self.name(),
                component_name(ct),
                if normalized { " (normalized)" } else { "" }
            ))
        }
    }
}

fn type_name(ty: Type) -> &'static str {
    match ty {
        Type::Scalar => "SCALAR",
        Type::Vec2 => "VEC2",
        Type::Vec3 => "VEC3",
        Type::Vec4 => "VEC4",
        Type::Mat2 => "MAT2",
        Type::Mat3 => "MAT3",
        Type::Mat4 => "MAT4",
    }
}

fn component_name(ct: ComponentType) -> &'static str {
    match ct {
        ComponentType::I8 => "BYTE",
        ComponentType::U8 => "UNSIGNED_BYTE",
        ComponentType::I16 => "SHORT",
        ComponentType::U16 => "UNSIGNED_SHORT",
        ComponentType::U32 => "UNSIGNED_INT",
        ComponentType::F32 => "FLOAT",
    }
}

/// A decoded float attribute: `values.len() == count * components`.
pub(crate) struct Floats {
    /// Components per element.
    pub components: usize,
    /// Interleaved decoded values.
    pub values: Vec<f32>,
}

impl Floats {
    /// Element count.
    pub fn count(&self) -> usize {
        self.values.len().checked_div(self.components).unwrap_or(0)
    }
}

/// One component as f32, applying the normalisation of spec 3.11
/// ("Animations", the table used for all normalized integers): signed values map
/// with `max(c / MAX, -1)`, unsigned with `c / MAX`.
fn component_f32(b: &[u8], ct: ComponentType, normalized: bool) -> f32 {
    let byte = |i: usize| b.get(i).copied().unwrap_or(0);
    match ct {
        ComponentType::F32 => f32::from_le_bytes([byte(0), byte(1), byte(2), byte(3)]),
        ComponentType::U32 => u32::from_le_bytes([byte(0), byte(1), byte(2), byte(3)]) as f32,
        ComponentType::I8 => {
            let v = byte(0) as i8 as f32;
            if normalized {
                (v / 127.0).max(-1.0)
            } else {
                v
            }
        }
        ComponentType::U8 => {
            let v = byte(0) as f32;
            if normalized {
                v / 255.0
            } else {
                v
            }
        }
        ComponentType::I16 => {
            let v = i16::from_le_bytes([byte(0), byte(1)]) as f32;
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        ComponentType::U16 => {
            let v = u16::from_le_bytes([byte(0), byte(1)]) as f32;
            if normalized {
                v / 65535.0
            } else {
                v
            }
        }
    }
}

fn component_u32(b: &[u8], ct: ComponentType) -> u32 {
    let byte = |i: usize| b.get(i).copied().unwrap_or(0);
    match ct {
        ComponentType::U8 => byte(0) as u32,
        ComponentType::U16 => u16::from_le_bytes([byte(0), byte(1)]) as u32,
        _ => u32::from_le_bytes([byte(0), byte(1), byte(2), byte(3)]),
    }
}

/// Reads `count` tightly packed or strided elements of `components` components each
/// starting at `offset` of `bytes`, checking every byte is inside `bytes`.
#[allow(clippy::too_many_arguments)]
fn read_strided<T>(
    bytes: &[u8],
    offset: u64,
    stride: u64,
    count: u64,
    components: usize,
    csize: usize,
    decode: impl Fn(&[u8]) -> T,
    out: &mut Vec<T>,
) -> Result<(), String> {
    if count == 0 {
        return Ok(());
    }
    let elem = (components * csize) as u64;
    let last = stride
        .checked_mul(count - 1)
        .and_then(|x| x.checked_add(offset))
        .and_then(|x| x.checked_add(elem));
    match last {
        Some(end) if end <= bytes.len() as u64 => {}
        _ => {
            return Err(format!(
                "{count} elements of {elem} bytes with stride {stride} from byte {offset} need more than the {} bytes of the buffer view",
                bytes.len()
            ))
        }
    }
    out.reserve(count as usize * components);
    for i in 0..count as usize {
        let start = offset as usize + i * stride as usize;
        for c in 0..components {
            let at = start + c * csize;
            out.push(decode(bytes.get(at..at + csize).unwrap_or(&[])));
        }
    }
    Ok(())
}

/// The validated layout of an accessor.
struct Layout {
    ty: Type,
    ct: ComponentType,
    count: u64,
    components: usize,
}

impl AccessorSource<'_> {
    fn layout(&self, index: usize, from: &str, diag: &Diag) -> Result<Layout, SceneError> {
        let acc = self.root.accessors.get(index).ok_or_else(|| {
            diag.json(
                from,
                format!(
                    "accessor {index} does not exist ({} accessors)",
                    self.root.accessors.len()
                ),
            )
        })?;
        let path = format!("accessors[{index}]");
        let Checked::Valid(ty) = acc.type_ else {
            return Err(diag.json(format!("{path}.type"), "not a valid accessor type"));
        };
        let Checked::Valid(ct) = acc.component_type else {
            return Err(diag.json(format!("{path}.componentType"), "not a valid component type"));
        };
        let ct = ct.0;
        if acc.normalized && matches!(ct, ComponentType::F32 | ComponentType::U32) {
            return Err(diag.json(
                format!("{path}.normalized"),
                format!("{} accessors cannot be normalized", component_name(ct)),
            ));
        }
        let components = ty.multiplicity();
        let count = acc.count.0;
        let out_bytes = count.saturating_mul(components as u64 * 4);
        if out_bytes > self.max_bytes {
            return Err(diag.too_large(
                format!("{path} ({count} elements)"),
                out_bytes,
                self.max_bytes,
            ));
        }
        Ok(Layout { ty, ct, count, components })
    }

    /// Decodes accessor `index` for `semantic` (found at JSON path `from`), returning
    /// the values and whether they needed KHR_mesh_quantization.
    pub fn floats(
        &self,
        index: usize,
        semantic: Semantic,
        from: &str,
        diag: &Diag,
    ) -> Result<(Floats, bool), SceneError> {
        let layout = self.layout(index, from, diag)?;
        let normalized = self.root.accessors[index].normalized;
        let quantized = semantic.check(layout.ty, layout.ct, normalized).map_err(|m| {
            diag.json(format!("accessors[{index}]"), format!("{m} (used as {from})"))
        })?;
        let (ct, norm) = (layout.ct, normalized);
        let values = self.decode(index, &layout, |b| component_f32(b, ct, norm), diag)?;
        Ok((Floats { components: layout.components, values }, quantized))
    }

    /// Decodes index accessor `index` (found at `from`).
    pub fn indices(&self, index: usize, from: &str, diag: &Diag) -> Result<Vec<u32>, SceneError> {
        let layout = self.layout(index, from, diag)?;
        let acc = &self.root.accessors[index];
        if layout.ty != Type::Scalar
            || !matches!(layout.ct, ComponentType::U8 | ComponentType::U16 | ComponentType::U32)
            || acc.normalized
        {
            return Err(diag.json(
                format!("accessors[{index}]"),
                format!(
                    "indices must be SCALAR UNSIGNED_BYTE/SHORT/INT, found {} {} (used as {from})",
                    type_name(layout.ty),
                    component_name(layout.ct)
                ),
            ));
        }
        let ct = layout.ct;
        self.decode(index, &layout, |b| component_u32(b, ct), diag)
    }

    fn decode<T: Copy + Default>(
        &self,
        index: usize,
        layout: &Layout,
        decode: impl Fn(&[u8]) -> T + Copy,
        diag: &Diag,
    ) -> Result<Vec<T>, SceneError> {
        let acc = &self.root.accessors[index];
        let path = format!("accessors[{index}]");
        let csize = layout.ct.size();
        let elem = layout.components * csize;
        // Reserved only once the byte range is known to exist (in `read_strided`), so a
        // huge declared count cannot allocate before it is refused.
        let n = layout.count as usize * layout.components;
        let mut out = Vec::new();
        match (self.decoded.get(&index), acc.buffer_view) {
            (Some(bytes), _) => read_strided(
                bytes,
                0,
                elem as u64,
                layout.count,
                layout.components,
                csize,
                decode,
                &mut out,
            )
            .map_err(|m| diag.json(format!("{path} (decompressed)"), m))?,
            (None, Some(view)) => {
                let bytes = self.buffers.view(
                    self.root,
                    view.value(),
                    &format!("{path}.bufferView"),
                    diag,
                )?;
                let declared = self.root.buffer_views[view.value()].byte_stride.map(|s| s.0);
                let stride = declared.unwrap_or(elem);
                if let Some(s) = declared {
                    if s < elem || s % csize != 0 || !(4..=252).contains(&s) {
                        return Err(diag.json(
                            format!("bufferViews[{}].byteStride", view.value()),
                            format!(
                                "byteStride {s} is invalid for {path} ({} {}, {elem} bytes per element): it must be at least the element size, a multiple of the component size, and within 4..=252",
                                type_name(layout.ty),
                                component_name(layout.ct)
                            ),
                        ));
                    }
                }
                let offset = acc.byte_offset.map_or(0, |o| o.0);
                read_strided(
                    bytes,
                    offset,
                    stride as u64,
                    layout.count,
                    layout.components,
                    csize,
                    decode,
                    &mut out,
                )
                .map_err(|m| diag.json(&path, m))?;
            }
            // Spec 3.6.2.3: without a bufferView the accessor starts as zeros.
            (None, None) => out.resize(n, T::default()),
        }
        if let Some(sparse) = &acc.sparse {
            self.apply_sparse(index, layout, sparse, decode, &mut out, diag)?;
        }
        Ok(out)
    }

    fn apply_sparse<T: Copy>(
        &self,
        index: usize,
        layout: &Layout,
        sparse: &gltf::json::accessor::sparse::Sparse,
        decode: impl Fn(&[u8]) -> T,
        out: &mut [T],
        diag: &Diag,
    ) -> Result<(), SceneError> {
        let path = format!("accessors[{index}].sparse");
        let count = sparse.count.0;
        if count > layout.count {
            return Err(diag.json(
                format!("{path}.count"),
                format!("{count} sparse values for an accessor of {} elements", layout.count),
            ));
        }
        let Checked::Valid(ict) = sparse.indices.component_type else {
            return Err(diag.json(
                format!("{path}.indices.componentType"),
                "not a valid index component type",
            ));
        };
        let ict = ict.0;
        let ibytes = self.buffers.view(
            self.root,
            sparse.indices.buffer_view.value(),
            &format!("{path}.indices.bufferView"),
            diag,
        )?;
        let mut targets = Vec::new();
        read_strided(
            ibytes,
            sparse.indices.byte_offset.0,
            ict.size() as u64,
            count,
            1,
            ict.size(),
            |b| component_u32(b, ict),
            &mut targets,
        )
        .map_err(|m| diag.json(format!("{path}.indices"), m))?;
        let vbytes = self.buffers.view(
            self.root,
            sparse.values.buffer_view.value(),
            &format!("{path}.values.bufferView"),
            diag,
        )?;
        let csize = layout.ct.size();
        let elem = (layout.components * csize) as u64;
        let mut values = Vec::new();
        read_strided(
            vbytes,
            sparse.values.byte_offset.0,
            elem,
            count,
            layout.components,
            csize,
            decode,
            &mut values,
        )
        .map_err(|m| diag.json(format!("{path}.values"), m))?;
        for (k, &target) in targets.iter().enumerate() {
            if u64::from(target) >= layout.count {
                return Err(diag.json(
                    format!("{path}.indices"),
                    format!(
                        "sparse index {target} (entry {k}) is past the accessor's {} elements",
                        layout.count
                    ),
                ));
            }
            let dst = target as usize * layout.components;
            let src = k * layout.components;
            out[dst..dst + layout.components]
                .copy_from_slice(&values[src..src + layout.components]);
        }
        Ok(())
    }
}
