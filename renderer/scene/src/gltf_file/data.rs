//! A glTF 2.0 file's bytes: the GLB container (checked here, so that every problem has its byte
//! offset), the JSON document (parsed and validated by the `gltf` crate), the buffers (the BIN
//! chunk, data URIs, files beside the glTF), accessors read with every range checked first, and
//! the bytes of images. Everything is read within `limits`; nothing here panics on bad bytes.

use crate::error::Problem;
use crate::limits::{read_regular_file, MAX_ASSET_FILE_BYTES};
use base64::Engine as _;
use std::path::{Path, PathBuf};

/// The extensions footprint reads; a file that requires another is refused.
pub const SUPPORTED_EXTENSIONS: [&str; 3] = ["KHR_lights_punctual", "KHR_materials_unlit", "KHR_texture_transform"];

const GLB_MAGIC: u32 = 0x4654_6C67; // "glTF"
const CHUNK_JSON: u32 = 0x4E4F_534A; // "JSON"
const CHUNK_BIN: u32 = 0x004E_4942; // "BIN\0"

/// A glTF file, parsed and validated, with its buffers loaded.
pub struct GltfData {
    pub document: ::gltf::Document,
    pub buffers: Vec<Vec<u8>>,
    /// The folder relative URIs resolve from.
    pub base_dir: PathBuf,
}

/// The JSON pointer of a path of the `gltf` crate's validation (`meshes[0].primitives[1]`,
/// `attributes["POSITION"]`): `/meshes/0/primitives/1`, `/attributes/POSITION`.
pub fn pointer_of_path(path: &str) -> String {
    let path = path.split(" = ").next().unwrap_or(path);
    let mut out = String::new();
    for part in path.split('.') {
        let mut rest = part;
        let name_end = rest.find('[').unwrap_or(rest.len());
        if name_end > 0 {
            out.push('/');
            out.push_str(&crate::error::pointer_token(&rest[..name_end]));
        }
        rest = &rest[name_end..];
        while let Some(end) = rest.find(']') {
            let token = rest[1..end].trim_matches('"');
            out.push('/');
            out.push_str(&crate::error::pointer_token(token));
            rest = &rest[end + 1..];
        }
    }
    out
}

fn u32_at(bytes: &[u8], offset: usize) -> Option<u32> {
    bytes.get(offset..offset + 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// The JSON chunk and the BIN chunk (if any) of a GLB file, every field checked against the
/// bytes there are (glTF 2.0 §4.4: a 12-byte header, then JSON, then an optional BIN chunk).
fn split_glb(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>), Problem> {
    let at = |offset: usize, msg: String| Problem::new("", format!("byte offset {offset}: {msg}"));
    if bytes.len() < 12 {
        return Err(at(bytes.len(), format!("the GLB header needs 12 bytes; the file has {}", bytes.len())));
    }
    let version = u32_at(bytes, 4).unwrap_or(0);
    if version != 2 {
        return Err(at(4, format!("GLB version {version}; only 2 exists")));
    }
    let length = u32_at(bytes, 8).unwrap_or(0) as usize;
    if length != bytes.len() {
        return Err(at(8, format!("the header says the file is {length} bytes; it is {}", bytes.len())));
    }
    let mut chunks: Vec<(usize, u32, &[u8])> = Vec::new();
    let mut offset = 12;
    while offset < bytes.len() {
        let (Some(len), Some(kind)) = (u32_at(bytes, offset), u32_at(bytes, offset + 4)) else {
            return Err(at(offset, "a chunk header needs 8 bytes; the file ends first".into()));
        };
        let start = offset + 8;
        let end = start.checked_add(len as usize).filter(|&e| e <= bytes.len());
        let Some(end) = end else {
            return Err(at(offset, format!("the chunk is {len} bytes long; the file ends {} bytes after its header", bytes.len() - start)));
        };
        chunks.push((offset, kind, &bytes[start..end]));
        offset = end;
    }
    let mut json = None;
    let mut bin = None;
    for (i, &(offset, kind, data)) in chunks.iter().enumerate() {
        match (i, kind) {
            (0, CHUNK_JSON) => json = Some(data),
            (0, _) => return Err(at(offset + 4, format!("the first chunk's type is 0x{kind:08X}; it must be JSON (0x{CHUNK_JSON:08X})"))),
            (1, CHUNK_BIN) => bin = Some(data),
            (_, CHUNK_JSON | CHUNK_BIN) => return Err(at(offset + 4, "a second JSON chunk, or BIN not right after JSON".into())),
            // Chunks of unknown types are ignored (glTF 2.0 §4.4.3.1).
            _ => {}
        }
    }
    json.map(|j| (j, bin)).ok_or_else(|| at(12, "the GLB has no JSON chunk".into()))
}

/// The data of a `data:` URI: base64 after `;base64,` (glTF writes only that form).
fn decode_data_uri(uri: &str) -> Result<Vec<u8>, String> {
    let (_, payload) = uri.split_once(";base64,").ok_or("a data URI must be base64 (\"data:<type>;base64,<data>\")")?;
    base64::engine::general_purpose::STANDARD.decode(payload).map_err(|e| format!("the data URI does not decode: {e}"))
}

/// A relative URI's file, beside the glTF (percent-escapes decoded); absolute and remote
/// URIs are refused: a scene reads only files next to it.
fn uri_path(base_dir: &Path, uri: &str) -> Result<PathBuf, String> {
    if uri.contains("://") || uri.starts_with('/') {
        return Err(format!("\"{uri}\" is not a relative path; footprint reads only files beside the glTF file"));
    }
    let mut bytes = Vec::with_capacity(uri.len());
    let raw = uri.as_bytes();
    let mut i = 0;
    while i < raw.len() {
        if raw[i] == b'%' {
            if let Some(b) = uri.get(i + 1..i + 3).and_then(|h| u8::from_str_radix(h, 16).ok()) {
                bytes.push(b);
                i += 3;
                continue;
            }
        }
        bytes.push(raw[i]);
        i += 1;
    }
    let decoded = String::from_utf8(bytes).map_err(|_| format!("\"{uri}\" is not UTF-8 once its escapes are decoded"))?;
    Ok(base_dir.join(decoded))
}

impl GltfData {
    /// Read a `.gltf` or `.glb` file: container, JSON, validation, required extensions, buffers.
    pub fn open(path: &Path) -> Result<GltfData, Vec<Problem>> {
        Self::open_with(path, true)
    }

    /// The document alone (container, JSON, validation, required extensions), without its
    /// buffers: what the import into a scene reads; the meshes are read when the scene is loaded.
    pub fn open_document(path: &Path) -> Result<GltfData, Vec<Problem>> {
        Self::open_with(path, false)
    }

    fn open_with(path: &Path, buffers: bool) -> Result<GltfData, Vec<Problem>> {
        let bytes = read_regular_file(path, MAX_ASSET_FILE_BYTES).map_err(|e| vec![Problem::new("", e)])?;
        let base_dir = path.parent().map(Path::to_owned).unwrap_or_default();
        Self::from_bytes_with(&bytes, base_dir, buffers)
    }

    pub fn from_bytes(bytes: &[u8], base_dir: PathBuf) -> Result<GltfData, Vec<Problem>> {
        Self::from_bytes_with(bytes, base_dir, true)
    }

    fn from_bytes_with(bytes: &[u8], base_dir: PathBuf, load_buffers: bool) -> Result<GltfData, Vec<Problem>> {
        let is_glb = u32_at(bytes, 0) == Some(GLB_MAGIC);
        let (json, bin) = if is_glb { split_glb(bytes).map_err(|p| vec![p])? } else { (bytes, None) };
        // Through serde_path_to_error (as `Root::from_slice` without it) so that a value of the
        // wrong type (a negative index, say) keeps its pointer.
        let root: ::gltf::json::Root = serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_slice(json))
            .map_err(|e| vec![Problem::new(crate::check::path_to_pointer(e.path()), format!("not glTF JSON: {}", e.inner()))])?;
        let mut problems = Vec::new();
        for (i, ext) in root.extensions_required.iter().enumerate() {
            if !SUPPORTED_EXTENSIONS.contains(&ext.as_str()) {
                problems.push(Problem::new(
                    format!("/extensionsRequired/{i}"),
                    format!(
                        "the file requires extension {ext}, which footprint does not support (supported: {})",
                        SUPPORTED_EXTENSIONS.join(", ")
                    ),
                ));
            }
        }
        // The `gltf` crate's validation (1.4.1) reads each primitive's POSITION accessor before
        // it checks the index, and panics on one past the accessors: checked here first.
        for (m, mesh) in root.meshes.iter().enumerate() {
            for (k, p) in mesh.primitives.iter().enumerate() {
                let position = p.attributes.get(&::gltf::json::validation::Checked::Valid(::gltf::Semantic::Positions));
                if let Some(index) = position.filter(|i| i.value() >= root.accessors.len()) {
                    problems.push(Problem::new(
                        format!("/meshes/{m}/primitives/{k}/attributes/POSITION"),
                        format!("accessor {} does not exist (the file has {})", index.value(), root.accessors.len()),
                    ));
                }
            }
        }
        // Likewise `Image::source` (1.4.1) unwraps the `uri` of an image without a buffer view
        // and the `mimeType` of one with a buffer view, which its validation does not require
        // (glTF 2.0 §5.17 does): found by cargo-fuzz.
        for (i, image) in root.images.iter().enumerate() {
            match (&image.buffer_view, &image.mime_type, &image.uri) {
                (Some(_), None, _) => problems
                    .push(Problem::new(format!("/images/{i}"), "an image in a buffer view needs a mimeType (image/png or image/jpeg)")),
                (None, _, None) => problems.push(Problem::new(format!("/images/{i}"), "an image needs a uri or a bufferView")),
                _ => {}
            }
        }
        if !problems.is_empty() {
            return Err(problems);
        }
        let document = ::gltf::Document::from_json(root).map_err(|e| match e {
            ::gltf::Error::Validation(errors) => {
                errors.iter().map(|(path, err)| Problem::new(pointer_of_path(path.as_str()), err.to_string())).collect()
            }
            other => vec![Problem::new("", other.to_string())],
        })?;
        let mut buffers = Vec::new();
        if !load_buffers {
            return Ok(GltfData { document, buffers, base_dir });
        }
        for buffer in document.buffers() {
            let at = format!("/buffers/{}", buffer.index());
            let data = match buffer.source() {
                ::gltf::buffer::Source::Bin => match bin {
                    Some(b) => Ok(b.to_vec()),
                    None => Err(Problem::new(at.clone(), "the buffer is the GLB's BIN chunk, and the file has none")),
                },
                ::gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                    decode_data_uri(uri).map_err(|e| Problem::new(format!("{at}/uri"), e))
                }
                ::gltf::buffer::Source::Uri(uri) => uri_path(&base_dir, uri)
                    .and_then(|p| read_regular_file(&p, MAX_ASSET_FILE_BYTES))
                    .map_err(|e| Problem::new(format!("{at}/uri"), e)),
            };
            match data {
                Ok(d) if d.len() < buffer.length() => {
                    problems.push(Problem::new(
                        format!("{at}/byteLength"),
                        format!("the buffer declares {} bytes; its data has {}", buffer.length(), d.len()),
                    ));
                    buffers.push(Vec::new());
                }
                Ok(d) => buffers.push(d),
                Err(p) => {
                    problems.push(p);
                    buffers.push(Vec::new());
                }
            }
        }
        for view in document.views() {
            let end = view.offset().checked_add(view.length());
            if end.is_none_or(|e| e > view.buffer().length()) {
                problems.push(Problem::new(
                    format!("/bufferViews/{}", view.index()),
                    format!(
                        "bytes {}..{} are beyond buffer {}'s {} bytes",
                        view.offset(),
                        view.offset().saturating_add(view.length()),
                        view.buffer().index(),
                        view.buffer().length()
                    ),
                ));
            }
        }
        if problems.is_empty() {
            Ok(GltfData { document, buffers, base_dir })
        } else {
            Err(problems)
        }
    }

    /// The bytes of a buffer view (checked in `open` to lie in its buffer).
    fn view_bytes(&self, view: &::gltf::buffer::View) -> &[u8] {
        &self.buffers[view.buffer().index()][view.offset()..view.offset() + view.length()]
    }

    /// An accessor's elements as f32 (normalised integers mapped as glTF §3.11 says), each of
    /// `n` components, after checking the accessor lies in its view. Sparse accessors and
    /// accessors without a view (all zeros) are read too.
    pub fn read_f32(&self, accessor: &::gltf::Accessor, n: usize) -> Result<Vec<f32>, Problem> {
        let at = format!("/accessors/{}", accessor.index());
        if accessor.dimensions().multiplicity() != n {
            return Err(Problem::new(format!("{at}/type"), format!("{:?}: {n} components were expected", accessor.dimensions())));
        }
        if accessor.sparse().is_some() {
            return Err(Problem::new(format!("{at}/sparse"), "sparse accessors are not supported"));
        }
        let comp = accessor.data_type();
        let size = comp.size();
        let count = accessor.count();
        let Some(view) = accessor.view() else {
            return Ok(vec![0.0; count * n]);
        };
        let bytes = self.view_bytes(&view);
        let elem = size * n;
        let stride = view.stride().unwrap_or(elem);
        let needed = if count == 0 { 0 } else { accessor.offset() as u128 + stride as u128 * (count as u128 - 1) + elem as u128 };
        if needed > bytes.len() as u128 || stride < elem {
            return Err(Problem::new(
                at,
                format!(
                    "{count} elements of {elem} bytes every {stride} from byte {} need {needed} bytes; buffer view {} has {}",
                    accessor.offset(),
                    view.index(),
                    bytes.len()
                ),
            ));
        }
        use ::gltf::accessor::DataType;
        let norm = accessor.normalized();
        let mut out = Vec::with_capacity(count * n);
        for i in 0..count {
            let base = accessor.offset() + i * stride;
            for c in 0..n {
                let b = &bytes[base + c * size..base + (c + 1) * size];
                out.push(match comp {
                    DataType::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
                    DataType::U8 if norm => b[0] as f32 / 255.0,
                    DataType::U8 => b[0] as f32,
                    DataType::I8 if norm => (b[0] as i8 as f32 / 127.0).max(-1.0),
                    DataType::I8 => b[0] as i8 as f32,
                    DataType::U16 if norm => u16::from_le_bytes([b[0], b[1]]) as f32 / 65535.0,
                    DataType::U16 => u16::from_le_bytes([b[0], b[1]]) as f32,
                    DataType::I16 if norm => (i16::from_le_bytes([b[0], b[1]]) as f32 / 32767.0).max(-1.0),
                    DataType::I16 => i16::from_le_bytes([b[0], b[1]]) as f32,
                    DataType::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
                });
            }
        }
        Ok(out)
    }

    /// An index accessor's values (unsigned bytes, shorts or ints; glTF allows nothing else).
    pub fn read_indices(&self, accessor: &::gltf::Accessor) -> Result<Vec<u32>, Problem> {
        let at = format!("/accessors/{}", accessor.index());
        use ::gltf::accessor::DataType;
        if accessor.dimensions() != ::gltf::accessor::Dimensions::Scalar
            || !matches!(accessor.data_type(), DataType::U8 | DataType::U16 | DataType::U32)
        {
            return Err(Problem::new(at, "indices must be scalar unsigned bytes, shorts or ints"));
        }
        if accessor.sparse().is_some() {
            return Err(Problem::new(format!("{at}/sparse"), "sparse accessors are not supported"));
        }
        let size = accessor.data_type().size();
        let count = accessor.count();
        let Some(view) = accessor.view() else {
            return Ok(vec![0; count]);
        };
        let bytes = self.view_bytes(&view);
        let stride = view.stride().unwrap_or(size);
        let needed = if count == 0 { 0 } else { accessor.offset() as u128 + stride as u128 * (count as u128 - 1) + size as u128 };
        if needed > bytes.len() as u128 || stride < size {
            return Err(Problem::new(
                at,
                format!(
                    "{count} indices from byte {} need {needed} bytes; buffer view {} has {}",
                    accessor.offset(),
                    view.index(),
                    bytes.len()
                ),
            ));
        }
        Ok((0..count)
            .map(|i| {
                let b = &bytes[accessor.offset() + i * stride..];
                match size {
                    1 => b[0] as u32,
                    2 => u16::from_le_bytes([b[0], b[1]]) as u32,
                    _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
                }
            })
            .collect())
    }

    /// The encoded bytes of an image (PNG or JPEG, decoded by the caller): a buffer view, a
    /// data URI, or a file beside the glTF.
    pub fn image_bytes(&self, index: usize) -> Result<Vec<u8>, Problem> {
        let at = format!("/images/{index}");
        let image = self.document.images().nth(index).ok_or_else(|| Problem::new(at.clone(), "no such image"))?;
        match image.source() {
            ::gltf::image::Source::View { view, .. } => Ok(self.view_bytes(&view).to_vec()),
            ::gltf::image::Source::Uri { uri, .. } if uri.starts_with("data:") => {
                decode_data_uri(uri).map_err(|e| Problem::new(format!("{at}/uri"), e))
            }
            ::gltf::image::Source::Uri { uri, .. } => uri_path(&self.base_dir, uri)
                .and_then(|p| read_regular_file(&p, MAX_ASSET_FILE_BYTES))
                .map_err(|e| Problem::new(format!("{at}/uri"), e)),
        }
    }
}

/// A triangle primitive's vertex data: positions, normals where the file has them, the UV set
/// asked for and the second one if asked (zeros where the file has none), and
/// counter-clockwise triangles.
pub struct PrimitiveData {
    pub positions: Vec<[f32; 3]>,
    pub normals: Option<Vec<[f32; 3]>>,
    pub uvs: Vec<[f32; 2]>,
    pub second_uvs: Option<Vec<[f32; 2]>>,
    pub indices: Vec<u32>,
}

fn chunks<const N: usize>(v: Vec<f32>) -> Vec<[f32; N]> {
    v.chunks_exact(N).map(|c| std::array::from_fn(|i| c[i])).collect()
}

impl GltfData {
    /// Primitive `primitive` of mesh `mesh`, with TEXCOORD_`uv_set` as its UVs (and
    /// TEXCOORD_`second_uv_set` as its second). Every index is checked against the vertex
    /// count and every position, normal and coordinate for finiteness.
    pub fn primitive(&self, mesh: usize, primitive: usize, uv_set: u32, second_uv_set: Option<u32>) -> Result<PrimitiveData, Problem> {
        let at = format!("/meshes/{mesh}/primitives/{primitive}");
        let m = self.document.meshes().nth(mesh).ok_or_else(|| Problem::new(format!("/meshes/{mesh}"), "no such mesh"))?;
        let p = m.primitives().nth(primitive).ok_or_else(|| Problem::new(at.clone(), "no such primitive"))?;
        if p.mode() != ::gltf::mesh::Mode::Triangles {
            return Err(Problem::new(format!("{at}/mode"), format!("{:?}: only triangles (4) are drawn", p.mode())));
        }
        let attribute = |semantic: ::gltf::Semantic| p.attributes().find(|(s, _)| *s == semantic).map(|(_, a)| a);
        let pos = attribute(::gltf::Semantic::Positions)
            .ok_or_else(|| Problem::new(format!("{at}/attributes"), "the primitive has no POSITION"))?;
        let positions = chunks::<3>(self.read_f32(&pos, 3)?);
        let count = positions.len();
        if let Some(k) = positions.iter().position(|v| !v.iter().all(|c| c.is_finite())) {
            return Err(Problem::new(format!("/accessors/{}", pos.index()), format!("POSITION {k} is not finite: {:?}", positions[k])));
        }
        let normals = match attribute(::gltf::Semantic::Normals) {
            Some(a) => {
                let n = chunks::<3>(self.read_f32(&a, 3)?);
                if n.len() != count {
                    return Err(Problem::new(format!("{at}/attributes/NORMAL"), format!("{} normals for {count} positions", n.len())));
                }
                if let Some(k) = n.iter().position(|v| !v.iter().all(|c| c.is_finite())) {
                    return Err(Problem::new(format!("/accessors/{}", a.index()), format!("NORMAL {k} is not finite")));
                }
                Some(n)
            }
            None => None,
        };
        let texcoords = |set: u32| -> Result<Vec<[f32; 2]>, Problem> {
            let Some(a) = attribute(::gltf::Semantic::TexCoords(set)) else { return Ok(vec![[0.0, 0.0]; count]) };
            let uv = chunks::<2>(self.read_f32(&a, 2)?);
            if uv.len() != count {
                return Err(Problem::new(
                    format!("{at}/attributes/TEXCOORD_{set}"),
                    format!("{} coordinates for {count} positions", uv.len()),
                ));
            }
            if let Some(k) = uv.iter().position(|v| !v.iter().all(|c| c.is_finite())) {
                return Err(Problem::new(format!("/accessors/{}", a.index()), format!("TEXCOORD_{set} {k} is not finite")));
            }
            Ok(uv)
        };
        let uvs = texcoords(uv_set)?;
        let second_uvs = second_uv_set.map(texcoords).transpose()?;
        let indices = match p.indices() {
            Some(a) => {
                let idx = self.read_indices(&a)?;
                if let Some(k) = idx.iter().position(|&i| i as usize >= count) {
                    return Err(Problem::new(
                        format!("/accessors/{}", a.index()),
                        format!("index {k} is {}; the primitive has {count} vertices", idx[k]),
                    ));
                }
                idx
            }
            None => (0..count as u32).collect(),
        };
        if indices.len() % 3 != 0 {
            return Err(Problem::new(at, format!("{} indices do not make whole triangles", indices.len())));
        }
        Ok(PrimitiveData { positions, normals, uvs, second_uvs, indices })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_paths_become_json_pointers() {
        assert_eq!(pointer_of_path("meshes[0].primitives[1].attributes[\"POSITION\"]"), "/meshes/0/primitives/1/attributes/POSITION");
        assert_eq!(pointer_of_path("nodes[3].children[0] = \"x\""), "/nodes/3/children/0");
        assert_eq!(pointer_of_path("asset"), "/asset");
    }

    fn glb(chunks: &[(u32, &[u8])]) -> Vec<u8> {
        let body: usize = chunks.iter().map(|(_, d)| 8 + d.len()).sum();
        let mut out = Vec::new();
        out.extend(GLB_MAGIC.to_le_bytes());
        out.extend(2u32.to_le_bytes());
        out.extend(((12 + body) as u32).to_le_bytes());
        for (kind, data) in chunks {
            out.extend((data.len() as u32).to_le_bytes());
            out.extend(kind.to_le_bytes());
            out.extend(*data);
        }
        out
    }

    #[test]
    fn glb_chunks_are_split_and_every_damage_has_its_offset() {
        let good = glb(&[(CHUNK_JSON, b"{}  "), (CHUNK_BIN, &[1, 2, 3, 4])]);
        let (json, bin) = split_glb(&good).unwrap();
        assert_eq!((json, bin), (&b"{}  "[..], Some(&[1u8, 2, 3, 4][..])));
        // An unknown chunk after BIN is ignored.
        assert!(split_glb(&glb(&[(CHUNK_JSON, b"{}  "), (CHUNK_BIN, &[0; 4]), (7, &[0; 4])])).is_ok());
        let err = |b: &[u8]| split_glb(b).unwrap_err().message;
        assert!(err(&good[..good.len() - 1]).starts_with("byte offset 8:"));
        assert!(err(&good[..5]).starts_with("byte offset 5:"));
        assert!(err(&glb(&[(CHUNK_BIN, b"{}  ")])).starts_with("byte offset 16:"));
        let mut long = good.clone();
        long[12] = 200;
        assert!(err(&long).starts_with("byte offset 12:"), "{}", err(&long));
        let mut v1 = good.clone();
        v1[4] = 1;
        assert!(err(&v1).starts_with("byte offset 4:"));
    }

    #[test]
    fn data_uris_decode_and_bad_ones_are_refused() {
        assert_eq!(decode_data_uri("data:application/octet-stream;base64,AQID").unwrap(), vec![1, 2, 3]);
        assert!(decode_data_uri("data:application/octet-stream;base64,@@").is_err());
        assert!(decode_data_uri("data:text/plain,abc").is_err());
    }

    #[test]
    fn uris_are_relative_files_with_escapes_decoded() {
        assert_eq!(uri_path(Path::new("d"), "a%20b.png").unwrap(), Path::new("d/a b.png"));
        assert_eq!(uri_path(Path::new("d"), "%zz%2").unwrap(), Path::new("d/%zz%2"));
        assert!(uri_path(Path::new("d"), "/etc/passwd").is_err());
        assert!(uri_path(Path::new("d"), "https://example.com/x.png").is_err());
    }
}
