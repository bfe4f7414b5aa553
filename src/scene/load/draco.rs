//! KHR_draco_mesh_compression: each compressed primitive's bufferView is decoded
//! with the pure-Rust `draco-core` decoder into the bytes its accessors would hold
//! uncompressed (the extension's spec: the primitive's accessors describe the decoded
//! data, their `bufferView` is undefined). The accessor reader then treats those bytes
//! like any bufferView, so decoded data gets the same type, count, normalisation and
//! index checks as plain data.

use super::buffers::Buffers;
use super::error::{Diag, SceneError};
use draco_core::{DataType, DecodeLimits, DecoderBuffer, MeshDecoder, PointIndex};
use gltf::json::accessor::ComponentType;
use gltf::json::validation::Checked;
use gltf::json::Root;
use std::collections::HashMap;

/// The extension's name.
pub(crate) const EXTENSION: &str = "KHR_draco_mesh_compression";

/// Decoded accessor bytes, by accessor index: tightly packed elements of the
/// accessor's own type and component type.
pub(crate) type Decoded = HashMap<usize, Vec<u8>>;

/// Decodes every Draco-compressed primitive of `root` (each mesh once, however many
/// nodes draw it). `max_bytes` bounds what one decode may produce.
pub(crate) fn decode_all(
    root: &Root,
    buffers: &Buffers<'_>,
    max_bytes: u64,
    diag: &Diag,
) -> Result<Decoded, SceneError> {
    let mut out = Decoded::new();
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let Some(ext) = prim.extensions.as_ref().and_then(|e| e.others.get(EXTENSION)) else {
                continue;
            };
            let path = format!("meshes[{m}].primitives[{p}].extensions.{EXTENSION}");
            decode_primitive(root, buffers, prim, ext, &path, max_bytes, diag, &mut out)?;
        }
    }
    Ok(out)
}

#[allow(clippy::too_many_arguments)]
fn decode_primitive(
    root: &Root,
    buffers: &Buffers<'_>,
    prim: &gltf::json::mesh::Primitive,
    ext: &serde_json::Value,
    path: &str,
    max_bytes: u64,
    diag: &Diag,
    out: &mut Decoded,
) -> Result<(), SceneError> {
    let view = ext
        .get("bufferView")
        .and_then(serde_json::Value::as_u64)
        .ok_or_else(|| diag.json(format!("{path}.bufferView"), "missing or not an index"))?;
    let ids = ext
        .get("attributes")
        .and_then(serde_json::Value::as_object)
        .ok_or_else(|| diag.json(format!("{path}.attributes"), "missing or not an object"))?;
    let bytes = buffers.view(root, view as usize, &format!("{path}.bufferView"), diag)?;
    let limits = DecodeLimits::default()
        .with_max_decoded_bytes(max_bytes)
        .with_max_points(max_bytes / 12)
        .with_max_faces(max_bytes / 12);
    let mut buffer = DecoderBuffer::new(bytes).with_limits(limits);
    let mut mesh = draco_core::Mesh::new();
    MeshDecoder::new()
        .decode(&mut buffer, &mut mesh)
        .map_err(|e| diag.json(path, format!("the Draco data cannot be decoded: {e}")))?;
    let points = mesh.num_points();

    for (name, id) in ids {
        let at = format!("{path}.attributes.{name}");
        let id = id
            .as_u64()
            .and_then(|v| u32::try_from(v).ok())
            .ok_or_else(|| diag.json(&at, "not a Draco attribute id"))?;
        let accessor = prim
            .attributes
            .iter()
            .find(|(s, _)| matches!(s, Checked::Valid(s) if s.to_string() == *name))
            .map(|(_, i)| i.value())
            .ok_or_else(|| {
                diag.json(&at, format!("the primitive has no {name} attribute to decode into"))
            })?;
        let attr = mesh.attribute_by_unique_id(id).ok_or_else(|| {
            diag.json(&at, format!("the Draco data has no attribute with id {id}"))
        })?;
        let (ct, components, count) = accessor_layout(root, accessor, &at, diag)?;
        if count != points as u64 {
            return Err(diag.json(
                format!("accessors[{accessor}].count"),
                format!("is {count} but the Draco data of {at} decodes {points} vertices"),
            ));
        }
        if usize::from(attr.num_components()) != components
            || component_type(attr.data_type()) != Some(ct)
        {
            return Err(diag.json(
                &at,
                format!(
                    "the Draco attribute holds {} components of {:?}, but accessors[{accessor}] \
                     declares {components} of {ct:?}",
                    attr.num_components(),
                    attr.data_type()
                ),
            ));
        }
        let width = components * ct.size();
        let stride = usize::try_from(attr.byte_stride()).unwrap_or(0);
        let data = attr.buffer().data();
        let mut packed = Vec::with_capacity(points * width);
        for point in 0..points {
            let value = attr.mapped_index(PointIndex(point as u32)).0 as usize;
            // A decoded attribute's values start at byte 0 of its own buffer.
            let start = value.checked_mul(stride);
            let run = start.and_then(|s| data.get(s..s.checked_add(width)?));
            let run = run.ok_or_else(|| {
                diag.json(&at, format!("the Draco data has no value for vertex {point}"))
            })?;
            packed.extend_from_slice(run);
        }
        out.insert(accessor, packed);
    }

    if let Some(indices) = prim.indices.map(|i| i.value()) {
        let at = format!("{path} (indices)");
        let (ct, components, count) = accessor_layout(root, indices, &at, diag)?;
        let faces = mesh.faces();
        if components != 1 || count != faces.len() as u64 * 3 {
            return Err(diag.json(
                format!("accessors[{indices}]"),
                format!(
                    "declares {count} elements of {components} components but the Draco data \
                     decodes {} triangles ({} indices)",
                    faces.len(),
                    faces.len() * 3
                ),
            ));
        }
        let mut packed = Vec::with_capacity(faces.len() * 3 * ct.size());
        let max = match ct {
            ComponentType::U8 => u32::from(u8::MAX),
            ComponentType::U16 => u32::from(u16::MAX),
            _ => u32::MAX,
        };
        for &v in faces.iter().flatten() {
            let v = v.0;
            if v > max {
                return Err(diag.json(
                    format!("accessors[{indices}].componentType"),
                    format!("the Draco data has index {v}, which does not fit {ct:?}"),
                ));
            }
            match ct {
                ComponentType::U8 => packed.push(v as u8),
                ComponentType::U16 => packed.extend_from_slice(&(v as u16).to_le_bytes()),
                _ => packed.extend_from_slice(&v.to_le_bytes()),
            }
        }
        out.insert(indices, packed);
    }
    Ok(())
}

/// Component type, component count and element count of `accessors[index]`.
fn accessor_layout(
    root: &Root,
    index: usize,
    from: &str,
    diag: &Diag,
) -> Result<(ComponentType, usize, u64), SceneError> {
    let acc = root.accessors.get(index).ok_or_else(|| {
        diag.json(
            from,
            format!("accessor {index} does not exist ({} accessors)", root.accessors.len()),
        )
    })?;
    let (Checked::Valid(ty), Checked::Valid(ct)) = (acc.type_, acc.component_type) else {
        return Err(diag.json(format!("accessors[{index}]"), "not a valid type or componentType"));
    };
    Ok((ct.0, ty.multiplicity(), acc.count.0))
}

/// The glTF component type of a Draco data type, when there is one.
fn component_type(t: DataType) -> Option<ComponentType> {
    Some(match t {
        DataType::Int8 => ComponentType::I8,
        DataType::Uint8 => ComponentType::U8,
        DataType::Int16 => ComponentType::I16,
        DataType::Uint16 => ComponentType::U16,
        DataType::Uint32 => ComponentType::U32,
        DataType::Float32 => ComponentType::F32,
        _ => return None,
    })
}
