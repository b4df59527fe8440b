//! Reading accessors (glTF 2.0 §3.6): every accessor goes through one checked reader, dense from
//! its bufferView (zeros without one) with the sparse substitution on top (§3.6.2.3), every byte
//! range checked against its bufferView and buffer first, and integer components dequantized as
//! `KHR_mesh_quantization` and §3.11 say. Owns the table of component types each attribute may
//! have, and the typed readers on top: vertex attributes, texture coordinates, colours, indices.
//!
//! Quantized types are accepted whether or not the file lists `KHR_mesh_quantization`.

use glam::Vec2;
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Semantic;
use gltf::Accessor;

use super::Importer;
use crate::scene::SceneError;

/// Most elements of an accessor without a bufferView (all zeros but its sparse ones).
const MAX_VIEWLESS_COUNT: usize = 1 << 22;

/// Component types an attribute may have, each with whether it must be `normalized` (Some) or
/// may be either (None): glTF 2.0 §3.7.2.1 and the KHR_mesh_quantization table.
pub(super) type AllowedTypes = &'static [(DataType, Option<bool>)];

const POSITION_TYPES: AllowedTypes = &[
    (DataType::F32, Some(false)),
    (DataType::I8, None),
    (DataType::U8, None),
    (DataType::I16, None),
    (DataType::U16, None),
];

pub(super) const NORMAL_TYPES: AllowedTypes = &[
    (DataType::F32, Some(false)),
    (DataType::I8, Some(true)),
    (DataType::I16, Some(true)),
];

const TEXCOORD_TYPES: AllowedTypes = &[
    (DataType::F32, Some(false)),
    (DataType::I8, None),
    (DataType::U8, None),
    (DataType::I16, None),
    (DataType::U16, None),
];

/// COLOR_n (glTF 2.0 §3.7.2.1): float, or normalized unsigned byte or short.
const COLOR_TYPES: AllowedTypes = &[
    (DataType::F32, Some(false)),
    (DataType::U8, Some(true)),
    (DataType::U16, Some(true)),
];

/// Morph target POSITION deltas (KHR_mesh_quantization: signed types only).
pub(super) const POSITION_DELTA_TYPES: AllowedTypes = &[
    (DataType::F32, Some(false)),
    (DataType::I8, None),
    (DataType::I16, None),
];

pub(super) const JOINT_TYPES: AllowedTypes =
    &[(DataType::U8, Some(false)), (DataType::U16, Some(false))];

pub(super) const WEIGHT_TYPES: AllowedTypes = &[
    (DataType::F32, Some(false)),
    (DataType::U8, Some(true)),
    (DataType::U16, Some(true)),
];

const INDEX_TYPES: AllowedTypes = &[
    (DataType::U8, Some(false)),
    (DataType::U16, Some(false)),
    (DataType::U32, Some(false)),
];

pub(super) const MATRIX_TYPES: AllowedTypes = &[(DataType::F32, Some(false))];

/// glTF 2.0 §3.11: normalized integers to floats, `max(c / (2^(b-1) - 1), -1)` for signed and
/// `c / (2^b - 1)` for unsigned; other integers convert as they are.
fn dequantize(value: f64, data_type: DataType, normalized: bool) -> f32 {
    if !normalized {
        return value as f32;
    }
    let c = value as f32;
    match data_type {
        DataType::I8 => (c / 127.0).max(-1.0),
        DataType::U8 => c / 255.0,
        DataType::I16 => (c / 32767.0).max(-1.0),
        DataType::U16 => c / 65535.0,
        _ => c,
    }
}

/// One little-endian component of `data_type` at the start of `bytes` (which is long enough).
fn component(bytes: &[u8], data_type: DataType) -> f64 {
    let b = |n: usize| bytes.get(n).copied().unwrap_or(0);
    match data_type {
        DataType::I8 => b(0) as i8 as f64,
        DataType::U8 => b(0) as f64,
        DataType::I16 => i16::from_le_bytes([b(0), b(1)]) as f64,
        DataType::U16 => u16::from_le_bytes([b(0), b(1)]) as f64,
        DataType::U32 => u32::from_le_bytes([b(0), b(1), b(2), b(3)]) as f64,
        DataType::F32 => f32::from_le_bytes([b(0), b(1), b(2), b(3)]) as f64,
    }
}

impl Importer<'_> {
    /// The bytes of `view` inside its buffer.
    fn view_bytes(&self, view: &gltf::buffer::View, element: &str) -> Result<&[u8], SceneError> {
        let buffer_index = view.buffer().index();
        let buffer = self
            .buffers
            .get(buffer_index)
            .map_or(&[][..], Vec::as_slice);
        let end = view.offset().checked_add(view.length());
        match end {
            Some(end) if end <= buffer.len() => Ok(&buffer[view.offset()..end]),
            _ => Err(self.err(
                element,
                format!(
                    "bufferView {} (bytes {}..{}) exceeds buffers[{buffer_index}], which has {} \
                     bytes",
                    view.index(),
                    view.offset(),
                    end.map_or("overflow".into(), |e| e.to_string()),
                    buffer.len()
                ),
            )),
        }
    }

    /// `count` elements of `size` bytes every `stride` bytes from `offset` of `view`.
    fn strided_bytes<'b>(
        &self,
        bytes: &'b [u8],
        (offset, stride, size, count): (usize, usize, usize, usize),
        view_index: usize,
        element: &str,
    ) -> Result<&'b [u8], SceneError> {
        let end = count
            .checked_sub(1)
            .and_then(|n| stride.checked_mul(n))
            .and_then(|n| n.checked_add(size))
            .and_then(|n| n.checked_add(offset));
        match end {
            Some(end) if end <= bytes.len() => Ok(&bytes[offset..end]),
            _ => Err(self.err(
                element,
                format!(
                    "needs bytes {offset}..{} (offset {offset} + stride {stride} x (count {count} \
                     - 1) + element size {size}) of bufferView {view_index}, which has {} bytes",
                    end.map_or("overflow".into(), |e| e.to_string()),
                    bytes.len()
                ),
            )),
        }
    }

    /// Every component of `accessor`, element by element (`count * components` values, exact in
    /// f64): its bufferView's elements, or zeros without one, then the sparse substitution.
    pub(super) fn accessor_components(
        &self,
        accessor: &Accessor,
        element: &str,
    ) -> Result<Vec<f64>, SceneError> {
        let data_type = accessor.data_type();
        let components = accessor.dimensions().multiplicity();
        let component_size = data_type.size();
        let size = accessor.size();
        let count = accessor.count();
        if count == 0 {
            return Err(self.err(element, "has count 0"));
        }
        if matches!(
            accessor.dimensions(),
            Dimensions::Mat2 | Dimensions::Mat3 | Dimensions::Mat4
        ) && data_type != DataType::F32
        {
            return Err(self.err(element, "integer matrices are not supported"));
        }
        let read = |bytes: &[u8], stride: usize, n: usize, out: &mut Vec<f64>| {
            for i in 0..n {
                for c in 0..components {
                    let at = i * stride + c * component_size;
                    out.push(component(bytes.get(at..).unwrap_or(&[]), data_type));
                }
            }
        };
        let mut values = Vec::new();
        match accessor.view() {
            Some(view) => {
                let stride = view.stride().unwrap_or(size);
                if stride < size {
                    return Err(self.err(
                        element,
                        format!(
                            "bufferView {} has byteStride {stride}, smaller than the element \
                             size {size}",
                            view.index()
                        ),
                    ));
                }
                let bytes = self.view_bytes(&view, element)?;
                let shape = (accessor.offset(), stride, size, count);
                let bytes = self.strided_bytes(bytes, shape, view.index(), element)?;
                values.reserve_exact(count * components);
                read(bytes, stride, count, &mut values);
            }
            // All zeros: the count is bounded, as a bufferView's size bounds the others.
            None if count > MAX_VIEWLESS_COUNT => {
                return Err(self.err(
                    element,
                    format!(
                        "has no bufferView and count {count}; at most {MAX_VIEWLESS_COUNT} \
                         elements are accepted without one"
                    ),
                ))
            }
            None => values.resize(count * components, 0.0),
        }
        if let Some(sparse) = accessor.sparse() {
            let indices = self.sparse_indices(&sparse, count, element)?;
            let values_view = sparse.values().view();
            let values_element = format!("{element} sparse.values");
            let bytes = self.view_bytes(&values_view, &values_element)?;
            let shape = (sparse.values().offset(), size, size, indices.len());
            let bytes = self.strided_bytes(bytes, shape, values_view.index(), &values_element)?;
            let mut substituted = Vec::with_capacity(indices.len() * components);
            read(bytes, size, indices.len(), &mut substituted);
            for (k, &index) in indices.iter().enumerate() {
                let (to, from) = (index * components, k * components);
                values[to..to + components].copy_from_slice(&substituted[from..from + components]);
            }
        }
        Ok(values)
    }

    /// The sparse indices of an accessor with `count` elements: 1..=count of them, strictly
    /// increasing, each below `count` (§3.6.2.3).
    fn sparse_indices(
        &self,
        sparse: &gltf::accessor::sparse::Sparse,
        count: usize,
        element: &str,
    ) -> Result<Vec<usize>, SceneError> {
        let element = format!("{element} sparse.indices");
        let sparse_count = sparse.count();
        if sparse_count == 0 || sparse_count > count {
            return Err(self.err(
                element,
                format!("sparse.count is {sparse_count}; it must be in 1..={count} (the accessor's count)"),
            ));
        }
        let indices = sparse.indices();
        let data_type = match indices.index_type() {
            gltf::accessor::sparse::IndexType::U8 => DataType::U8,
            gltf::accessor::sparse::IndexType::U16 => DataType::U16,
            gltf::accessor::sparse::IndexType::U32 => DataType::U32,
        };
        let size = data_type.size();
        let view = indices.view();
        let bytes = self.view_bytes(&view, &element)?;
        let shape = (indices.offset(), size, size, sparse_count);
        let bytes = self.strided_bytes(bytes, shape, view.index(), &element)?;
        let mut out = Vec::with_capacity(sparse_count);
        for k in 0..sparse_count {
            let index = component(&bytes[k * size..], data_type) as usize;
            if index >= count {
                return Err(self.err(
                    element,
                    format!("index {k} is {index}, out of range for {count} elements"),
                ));
            }
            if let Some(&previous) = out.last() {
                if index <= previous {
                    return Err(self.err(
                        element,
                        format!(
                            "indices must strictly increase: index {k} is {index} after {previous}"
                        ),
                    ));
                }
            }
            out.push(index);
        }
        Ok(out)
    }

    /// `accessor` checked against `allowed` and `dimensions`, as `N`-vectors of floats
    /// (dequantized), every one finite.
    pub(super) fn read_floats<const N: usize>(
        &self,
        accessor: &Accessor,
        element: &str,
        allowed: AllowedTypes,
        dimensions: Dimensions,
    ) -> Result<Vec<[f32; N]>, SceneError> {
        let (data_type, normalized) = (accessor.data_type(), accessor.normalized());
        let type_ok = allowed
            .iter()
            .any(|&(t, n)| t == data_type && n.is_none_or(|n| n == normalized));
        if !type_ok || accessor.dimensions() != dimensions {
            let allowed: Vec<String> = allowed
                .iter()
                .map(|(t, n)| match n {
                    Some(true) => format!("{t:?} normalized"),
                    Some(false) => format!("{t:?}"),
                    None => format!("{t:?} (normalized or not)"),
                })
                .collect();
            return Err(self.err(
                element,
                format!(
                    "has componentType {data_type:?}{} type {:?}, expected {dimensions:?} of {}",
                    if normalized { " normalized" } else { "" },
                    accessor.dimensions(),
                    allowed.join(", ")
                ),
            ));
        }
        let components = self.accessor_components(accessor, element)?;
        let mut out = Vec::with_capacity(components.len() / N.max(1));
        for (i, chunk) in components.chunks_exact(N).enumerate() {
            let mut v = [0.0f32; N];
            for (slot, &c) in v.iter_mut().zip(chunk) {
                *slot = dequantize(c, data_type, normalized);
            }
            if v.iter().any(|c| !c.is_finite()) {
                let noun = if N == 16 { "matrix" } else { "vertex" };
                return Err(self.err(element, format!("{noun} {i} is not finite: {v:?}")));
            }
            out.push(v);
        }
        Ok(out)
    }

    /// `accessor`'s `N` floats per element, with `count` elements (`what` names the count).
    pub(super) fn read_counted<const N: usize>(
        &self,
        accessor: &Accessor,
        element: &str,
        (allowed, dimensions): (AllowedTypes, Dimensions),
        (count, what): (usize, &str),
    ) -> Result<Vec<[f32; N]>, SceneError> {
        if accessor.count() != count {
            return Err(self.err(
                element,
                format!("has {} elements for {count} {what}", accessor.count()),
            ));
        }
        self.read_floats(accessor, element, allowed, dimensions)
    }

    /// POSITION, NORMAL, TANGENT or TEXCOORD_n, dequantized (KHR_mesh_quantization).
    pub(super) fn read_attribute<const N: usize>(
        &self,
        accessor: &Accessor,
        element: &str,
        semantic: &Semantic,
    ) -> Result<Vec<[f32; N]>, SceneError> {
        let (allowed, dimensions) = match semantic {
            Semantic::Positions => (POSITION_TYPES, Dimensions::Vec3),
            Semantic::Normals => (NORMAL_TYPES, Dimensions::Vec3),
            Semantic::Tangents => (NORMAL_TYPES, Dimensions::Vec4),
            Semantic::TexCoords(_) => (TEXCOORD_TYPES, Dimensions::Vec2),
            other => return Err(self.err(element, format!("{other:?} is not a vertex attribute"))),
        };
        self.read_floats(accessor, element, allowed, dimensions)
    }

    /// TEXCOORD_n as vectors, one per vertex.
    pub(super) fn read_texcoords(
        &self,
        accessor: &Accessor,
        element: &str,
        set: u32,
        vertex_count: usize,
    ) -> Result<Vec<Vec2>, SceneError> {
        if accessor.count() != vertex_count {
            return Err(self.err(
                element,
                format!(
                    "has {} texture coordinates for {vertex_count} positions",
                    accessor.count()
                ),
            ));
        }
        let uvs: Vec<[f32; 2]> =
            self.read_attribute(accessor, element, &Semantic::TexCoords(set))?;
        Ok(uvs.into_iter().map(Vec2::from).collect())
    }

    /// COLOR_n as RGBA, one per vertex (VEC3 gets alpha 1).
    pub(super) fn read_colors(
        &self,
        accessor: &Accessor,
        element: &str,
        vertex_count: usize,
    ) -> Result<Vec<glam::Vec4>, SceneError> {
        if accessor.count() != vertex_count {
            return Err(self.err(
                element,
                format!(
                    "has {} colours for {vertex_count} positions",
                    accessor.count()
                ),
            ));
        }
        Ok(match accessor.dimensions() {
            Dimensions::Vec3 => {
                let rgb: Vec<[f32; 3]> =
                    self.read_floats(accessor, element, COLOR_TYPES, Dimensions::Vec3)?;
                rgb.into_iter()
                    .map(|[r, g, b]| glam::Vec4::new(r, g, b, 1.0))
                    .collect()
            }
            _ => {
                let rgba: Vec<[f32; 4]> =
                    self.read_floats(accessor, element, COLOR_TYPES, Dimensions::Vec4)?;
                rgba.into_iter().map(glam::Vec4::from).collect()
            }
        })
    }

    /// A primitive's vertex indices (u8, u16 or u32; sparse or not).
    pub(super) fn read_indices(
        &self,
        accessor: &Accessor,
        element: &str,
    ) -> Result<Vec<u32>, SceneError> {
        let data_type = accessor.data_type();
        if !INDEX_TYPES.iter().any(|&(t, _)| t == data_type)
            || accessor.dimensions() != Dimensions::Scalar
            || accessor.normalized()
        {
            return Err(self.err(
                element,
                format!(
                    "has componentType {data_type:?} type {:?}, expected Scalar of U8, U16 or U32",
                    accessor.dimensions()
                ),
            ));
        }
        // Exact: every u32 is an f64.
        Ok(self
            .accessor_components(accessor, element)?
            .into_iter()
            .map(|c| c as u32)
            .collect())
    }

    /// Checks that `accessor` has the expected type and that all its bytes lie inside its buffer
    /// view and buffer, so the gltf reader cannot read out of bounds or panic.
    pub(super) fn check_accessor(
        &self,
        accessor: &Accessor,
        element: &str,
        data_types: &[DataType],
        dimensions: Dimensions,
    ) -> Result<(), SceneError> {
        let err = |message: String| Err(self.err(element, message));
        if !data_types.contains(&accessor.data_type()) || accessor.dimensions() != dimensions {
            return err(format!(
                "has componentType {:?} type {:?}, expected {dimensions:?} of {data_types:?}",
                accessor.data_type(),
                accessor.dimensions()
            ));
        }
        let count = accessor.count();
        if count == 0 {
            return err("has count 0".into());
        }
        if accessor.sparse().is_some() {
            // The sparse reader checks every range and index (§3.6.2.3).
            return self.accessor_components(accessor, element).map(|_| ());
        }
        let Some(view) = accessor.view() else {
            return err("has no bufferView".into());
        };
        let element_size = accessor.size();
        let stride = view.stride().unwrap_or(element_size);
        if stride < element_size {
            return err(format!(
                "bufferView {} has byteStride {stride}, smaller than the element size {element_size}",
                view.index()
            ));
        }
        let end = stride
            .checked_mul(count - 1)
            .and_then(|n| n.checked_add(element_size))
            .and_then(|n| n.checked_add(accessor.offset()));
        let view_length = view.length();
        match end {
            Some(end) if end <= view_length => {}
            _ => {
                return err(format!(
                    "needs bytes {}..{} (offset {} + stride {stride} x (count {count} - 1) + \
                     element size {element_size}) of bufferView {}, which has {view_length} bytes",
                    accessor.offset(),
                    end.map_or("overflow".into(), |e| e.to_string()),
                    accessor.offset(),
                    view.index()
                ))
            }
        }
        let buffer_index = view.buffer().index();
        let buffer_length = self.buffers.get(buffer_index).map_or(0, Vec::len);
        let view_end = view.offset().checked_add(view_length);
        if view_end.is_none_or(|e| e > buffer_length) {
            return err(format!(
                "bufferView {} (bytes {}..{}) exceeds buffers[{buffer_index}], which has \
                 {buffer_length} bytes",
                view.index(),
                view.offset(),
                view_end.map_or("overflow".into(), |e| e.to_string()),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// §3.11's formulas at the ends and in between.
    #[test]
    fn dequantize_follows_the_spec() {
        assert_eq!(dequantize(-128.0, DataType::I8, true), -1.0);
        assert_eq!(dequantize(127.0, DataType::I8, true), 1.0);
        assert_eq!(dequantize(-32768.0, DataType::I16, true), -1.0);
        assert_eq!(dequantize(255.0, DataType::U8, true), 1.0);
        assert_eq!(dequantize(65535.0, DataType::U16, true), 1.0);
        assert_eq!(dequantize(51.0, DataType::U8, true), 0.2);
        assert_eq!(dequantize(-64.0, DataType::I8, false), -64.0);
        assert_eq!(dequantize(1000.0, DataType::U16, false), 1000.0);
    }
}
