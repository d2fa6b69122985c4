//! Textures from NumPy arrays.
//!
//! A scene given to the binding may name an array instead of a file: a texture entry
//! `{"array": NAME, ...}` (NAME a call's own array or one registered with
//! `Renderer.texture`). The scene format itself has no such source, so the entry is checked
//! and budgeted as a placeholder procedural of the array's size — the same limits, the same
//! budget, the same sampler and mip settings — and once the scene is prepared the array's
//! texels take the placeholder's place. The engine keeps textures by their key, and an array's
//! key is a hash of its texels: an array is uploaded again only when its contents changed.
//!
//! The engine's textures are 8-bit RGBA, so uint16 and float32 arrays are rounded to 8 bits
//! (uint16 by /257, float32 clamped to [0, 1] then ×255); 1 channel is grey, 2 grey and alpha,
//! 3 RGB, 4 RGBA.

use footprint_cpu::image::Rgba8;
use footprint_cpu::prepare::Prepared;
use footprint_scene::error::{pointer_token, Failure, Problem};
use numpy::prelude::*;
use numpy::PyReadonlyArrayDyn;
use pyo3::prelude::*;
use serde_json::{json, Value};
use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::sync::Arc;

/// An array's texels, ready for the engine.
#[derive(Clone)]
pub struct ArrayTexture {
    pub image: Arc<Rgba8>,
    pub srgb: bool,
    /// `array:<hash of the texels>:<width>x<height>`: the engine's cache key.
    pub key: String,
}

/// An array of 2 or 3 dimensions (H×W or H×W×C, C in 1..=4) of uint8, uint16 or float32.
pub fn from_array(array: &Bound<'_, PyAny>, srgb: bool) -> Result<ArrayTexture, String> {
    let image = if let Ok(a) = array.extract::<PyReadonlyArrayDyn<'_, u8>>() {
        to_rgba8(a.shape(), a.as_array().iter().copied())?
    } else if let Ok(a) = array.extract::<PyReadonlyArrayDyn<'_, u16>>() {
        to_rgba8(a.shape(), a.as_array().iter().map(|&v| ((v as u32 + 128) / 257) as u8))?
    } else if let Ok(a) = array.extract::<PyReadonlyArrayDyn<'_, f32>>() {
        if a.as_array().iter().any(|v| !v.is_finite()) {
            return Err("the float32 array has a NaN or infinite value".into());
        }
        to_rgba8(a.shape(), a.as_array().iter().map(|&v| (v.clamp(0.0, 1.0) * 255.0).round() as u8))?
    } else {
        let what = array.getattr("dtype").map(|d| d.to_string()).unwrap_or_else(|_| array.get_type().to_string());
        return Err(format!("a texture array is a NumPy array of uint8, uint16 or float32, not {what}"));
    };
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    image.texels.hash(&mut hasher);
    let key = format!("array:{:016x}:{}x{}", hasher.finish(), image.width, image.height);
    Ok(ArrayTexture { image: Arc::new(image), srgb, key })
}

/// Texels in row order (C order), `channels` per texel, expanded to RGBA.
fn to_rgba8(shape: &[usize], values: impl Iterator<Item = u8>) -> Result<Rgba8, String> {
    let (h, w, c) = match *shape {
        [h, w] => (h, w, 1),
        [h, w, c] if (1..=4).contains(&c) => (h, w, c),
        _ => return Err(format!("a texture array is H×W or H×W×C with C from 1 to 4, not {shape:?}")),
    };
    let max = footprint_scene::limits::MAX_DIMENSION as usize;
    if h == 0 || w == 0 || h > max || w > max {
        return Err(format!("a texture array is 1 to {max} texels on a side, not {w}×{h}"));
    }
    let values: Vec<u8> = values.collect();
    let mut texels = Vec::with_capacity(w * h * 4);
    for px in values.chunks_exact(c) {
        texels.extend_from_slice(&match *px {
            [g] => [g, g, g, 255],
            [g, a] => [g, g, g, a],
            [r, g, b] => [r, g, b, 255],
            [r, g, b, a] => [r, g, b, a],
            _ => unreachable!("chunks of 1 to 4"),
        });
    }
    Ok(Rgba8 { width: w as u32, height: h as u32, texels })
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
            fields.insert("procedural".into(), json!({"uv_gradient": {"size": [texture.image.width, texture.image.height]}}));
            placed.push((name.clone(), ArrayTexture { srgb, ..texture.clone() }));
        }
    }
    if !problems.is_empty() {
        return Err(Failure::BadInput { file: file.to_owned(), problems });
    }
    Ok((scene.to_string(), placed))
}

/// Put each array's texels in place of its placeholder (a texture the frame does not use was
/// not prepared and takes nothing).
pub fn place(prepared: &mut Prepared, placed: Placed) {
    for (name, texture) in placed {
        if let Some(t) = prepared.textures.get_mut(&name) {
            t.image = texture.image;
            t.srgb = texture.srgb;
            t.key = texture.key;
        }
    }
}
