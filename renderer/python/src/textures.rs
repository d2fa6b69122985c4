//! Textures from NumPy arrays.
//!
//! A scene given to the binding may name an array instead of a file: a texture entry
//! `{"array": NAME, ...}` (NAME a call's own array or one registered with
//! `Renderer.texture`). The scene format itself has no such source, so the entry is checked
//! and budgeted as a placeholder procedural of the array's size — the same limits, the same
//! sampler and mip settings — and once the scene is prepared the array's texels take the
//! placeholder's place (and the budget is charged what their format takes beyond 8 bits). The
//! engine keeps textures by their key, and an array's key is a hash of its values: an array is
//! uploaded again only when its contents changed.
//!
//! uint8 arrays are 8-bit RGBA texels, as a PNG's; uint16 arrays keep their 16 bits
//! (`rgba16unorm`) and float32 arrays their float32 values (`rgba32float`, values above 1
//! allowed), both in linear light (with `srgb`, colour is decoded from sRGB when the scene is
//! prepared), as 16-bit PNGs and EXR files are (`footprint_cpu::image::format`). 1 channel is
//! grey, 2 grey and alpha, 3 RGB, 4 RGBA.

use footprint_cpu::image::format::{self, LinearImage, TexelFormat};
use footprint_cpu::image::{srgb_to_linear, Rgba8};
use footprint_cpu::plan::Plan;
use footprint_cpu::prepare::{Prepared, StoredTexels};
use footprint_scene::error::{pointer_token, Failure, Problem};
use numpy::prelude::*;
use numpy::PyReadonlyArrayDyn;
use pyo3::prelude::*;
use serde_json::{json, Value};
use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::sync::{Arc, OnceLock};

/// An array's texels, ready for the engine.
#[derive(Clone)]
pub struct ArrayTexture {
    pub texels: ArrayTexels,
    pub srgb: bool,
    /// `array:<format>:<hash of the values>:<width>x<height>`: the engine's cache key.
    pub key: String,
}

/// uint8 arrays as 8-bit RGBA; uint16 and float32 arrays as their values, decoded to linear
/// light once per `srgb` flag they are read with.
#[derive(Clone)]
pub enum ArrayTexels {
    Rgba8(Arc<Rgba8>),
    Wide(Arc<WideArray>),
}

/// A uint16 or float32 array's RGBA values (uint16 as v / 65535), and its linear texels with
/// their nearest 8-bit ones, made when first read as sRGB (index 1) or linear (index 0).
pub struct WideArray {
    width: u32,
    height: u32,
    values: Vec<[f32; 4]>,
    format: TexelFormat,
    decoded: [OnceLock<(Arc<LinearImage>, Arc<Rgba8>)>; 2],
}

impl WideArray {
    fn texels(&self, srgb: bool) -> &(Arc<LinearImage>, Arc<Rgba8>) {
        self.decoded[srgb as usize].get_or_init(|| {
            let px = self
                .values
                .iter()
                .map(|&[r, g, b, a]| if srgb { [srgb_to_linear(r), srgb_to_linear(g), srgb_to_linear(b), a] } else { [r, g, b, a] })
                .collect();
            let img = LinearImage { width: self.width, height: self.height, px, format: self.format };
            let eight = format::to_rgba8(&img, srgb);
            (Arc::new(img), Arc::new(eight))
        })
    }
}

impl ArrayTexels {
    fn size(&self) -> (u32, u32) {
        match self {
            ArrayTexels::Rgba8(i) => (i.width, i.height),
            ArrayTexels::Wide(w) => (w.width, w.height),
        }
    }
}

/// An array of 2 or 3 dimensions (H×W or H×W×C, C in 1..=4) of uint8, uint16 or float32.
pub fn from_array(array: &Bound<'_, PyAny>, srgb: bool) -> Result<ArrayTexture, String> {
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    let texels = if let Ok(a) = array.extract::<PyReadonlyArrayDyn<'_, u8>>() {
        let (w, h, texels) = to_rgba(a.shape(), a.as_array().iter().copied(), 255)?;
        texels.hash(&mut hasher);
        ArrayTexels::Rgba8(Arc::new(Rgba8 { width: w, height: h, texels: texels.into_flattened() }))
    } else if let Ok(a) = array.extract::<PyReadonlyArrayDyn<'_, u16>>() {
        let (w, h, values) = to_rgba(a.shape(), a.as_array().iter().copied(), u16::MAX)?;
        values.hash(&mut hasher);
        let values = values.iter().map(|t| t.map(|v| v as f32 / 65535.0)).collect();
        wide(w, h, values, TexelFormat::Rgba16Unorm)
    } else if let Ok(a) = array.extract::<PyReadonlyArrayDyn<'_, f32>>() {
        if a.as_array().iter().any(|v| !v.is_finite() || *v < 0.0) {
            return Err("the float32 array has a NaN, infinite or negative value".into());
        }
        let (w, h, values) = to_rgba(a.shape(), a.as_array().iter().copied(), 1.0)?;
        values.iter().flatten().for_each(|v| v.to_bits().hash(&mut hasher));
        wide(w, h, values, TexelFormat::Rgba32Float)
    } else {
        let what = array.getattr("dtype").map(|d| d.to_string()).unwrap_or_else(|_| array.get_type().to_string());
        return Err(format!("a texture array is a NumPy array of uint8, uint16 or float32, not {what}"));
    };
    let (w, h) = texels.size();
    let format = match &texels {
        ArrayTexels::Rgba8(_) => "rgba8",
        ArrayTexels::Wide(a) => a.format.name(),
    };
    let key = format!("array:{format}:{:016x}:{w}x{h}", hasher.finish());
    Ok(ArrayTexture { texels, srgb, key })
}

fn wide(width: u32, height: u32, values: Vec<[f32; 4]>, format: TexelFormat) -> ArrayTexels {
    ArrayTexels::Wide(Arc::new(WideArray { width, height, values, format, decoded: Default::default() }))
}

/// Texels in row order (C order), `channels` per texel, expanded to RGBA (`opaque` the alpha
/// of arrays without one).
fn to_rgba<T: Copy>(shape: &[usize], values: impl Iterator<Item = T>, opaque: T) -> Result<(u32, u32, Vec<[T; 4]>), String> {
    let (h, w, c) = match *shape {
        [h, w] => (h, w, 1),
        [h, w, c] if (1..=4).contains(&c) => (h, w, c),
        _ => return Err(format!("a texture array is H×W or H×W×C with C from 1 to 4, not {shape:?}")),
    };
    let max = footprint_scene::limits::MAX_DIMENSION as usize;
    if h == 0 || w == 0 || h > max || w > max {
        return Err(format!("a texture array is 1 to {max} texels on a side, not {w}×{h}"));
    }
    let values: Vec<T> = values.collect();
    let texels = values
        .chunks_exact(c)
        .map(|px| match *px {
            [g] => [g, g, g, opaque],
            [g, a] => [g, g, g, a],
            [r, g, b] => [r, g, b, opaque],
            [r, g, b, a] => [r, g, b, a],
            _ => unreachable!("chunks of 1 to 4"),
        })
        .collect();
    Ok((w as u32, h as u32, texels))
}

/// Which texture of the scene takes which array once the scene is prepared.
pub type Placed = Vec<(String, ArrayTexture)>;

/// The scene text with each `{"array": NAME}` texture replaced by its placeholder; the call's
/// arrays are found first, then the registered ones. Text without array textures is returned
/// as it is, so its parse errors keep their offsets.
pub fn substitute(
    file: &str,
    text: String,
    call: &HashMap<String, ArrayTexture>,
    registered: &HashMap<String, ArrayTexture>,
) -> Result<(String, Placed), Failure> {
    if !text.contains("\"array\"") {
        return Ok((text, Vec::new()));
    }
    let Ok(mut scene) = serde_json::from_str::<Value>(&text) else {
        return Ok((text, Vec::new())); // the parser reports it with its position
    };
    let mut placed = Vec::new();
    let mut problems = Vec::new();
    if let Some(Value::Object(textures)) = scene.get_mut("textures") {
        for (name, entry) in textures.iter_mut() {
            let Some(fields) = entry.as_object_mut() else { continue };
            let Some(array) = fields.remove("array") else { continue };
            let at = format!("/textures/{}/array", pointer_token(name));
            let Some(texture) = array.as_str().and_then(|key| call.get(key).or_else(|| registered.get(key))) else {
                problems.push(Problem::new(at, format!("{array} names no array: pass one, or register it with Renderer.texture")));
                continue;
            };
            if let Some(other) = ["file", "procedural", "cube", "baked"].into_iter().find(|k| fields.contains_key(*k)) {
                problems.push(Problem::new(at, format!("a texture is an array or a {other}, not both")));
                continue;
            }
            let srgb = fields.get("srgb").and_then(Value::as_bool).unwrap_or(texture.srgb);
            fields.insert("srgb".into(), json!(srgb));
            let (w, h) = texture.texels.size();
            fields.insert("procedural".into(), json!({"uv_gradient": {"size": [w, h]}}));
            placed.push((name.clone(), ArrayTexture { srgb, ..texture.clone() }));
        }
    }
    if !problems.is_empty() {
        return Err(Failure::BadInput { file: file.to_owned(), problems });
    }
    Ok((scene.to_string(), placed))
}

/// Put each array's texels in place of its placeholder (a texture the frame does not use was
/// not prepared and takes nothing). A uint16 or float32 array is refused where the texture is
/// read by what works on 8-bit texels, and the budget is charged the bytes its format takes
/// beyond the placeholder's RGBA8.
pub fn place(file: &str, prepared: &mut Prepared, placed: Placed) -> Result<(), Failure> {
    let plan = Plan::of(&prepared.scene);
    let mut problems = Vec::new();
    for (name, texture) in placed {
        let Some(t) = prepared.textures.get_mut(&name) else { continue };
        t.srgb = texture.srgb;
        t.key = texture.key;
        match &texture.texels {
            ArrayTexels::Rgba8(img) => t.image = img.clone(),
            ArrayTexels::Wide(array) => {
                let (linear, eight) = array.texels(texture.srgb);
                t.image = eight.clone();
                t.stored = Some(StoredTexels::Linear(linear.clone()));
                let at = format!("/textures/{}/array", pointer_token(&name));
                let what = if array.format == TexelFormat::Rgba16Unorm { "a uint16 array" } else { "a float32 array" };
                problems.extend(
                    footprint_cpu::prepare::beyond_8_bit_problems(&prepared.scene, &plan, &name, what, false, (array.width, array.height))
                        .into_iter()
                        .map(|p| Problem::new(at.clone(), p.message)),
                );
                let mips = plan.textures.get(&name).is_some_and(|n| n.mips);
                let eight_bytes = TexelFormat::Rgba8Unorm.texture_bytes(array.width, array.height, mips);
                prepared.estimated_gpu_bytes += array.format.texture_bytes(array.width, array.height, mips) - eight_bytes;
                if prepared.estimated_gpu_bytes > footprint_scene::limits::MAX_GPU_BYTES {
                    problems.push(Problem::new(
                        at,
                        format!(
                            "the frame would need about {} bytes of GPU memory with this {} texture; the limit is {}",
                            prepared.estimated_gpu_bytes,
                            array.format.name(),
                            footprint_scene::limits::MAX_GPU_BYTES
                        ),
                    ));
                }
            }
        }
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(Failure::BadInput { file: file.to_owned(), problems })
    }
}
