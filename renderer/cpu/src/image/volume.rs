//! 1D and 3D textures on the CPU: line textures (an image row, a ramp, stripes), volumes
//! (slices, `.npy` arrays, procedural noise, wood and marble) and the 3D mip chain, the
//! reference the GPU's chain is tested against. A volume's texels are an `Rgba8` of width W
//! and height H·D: its D slices stacked top to bottom, as a cube's faces are.

use super::mips::{mip_weights, Taps};
use super::{from_linear, linear_to_srgb, to_linear, to_unorm8, Rgba8};
use footprint_scene::limits::MAX_VOLUME_SIDE;
use footprint_scene::limits::{read_regular_file, MAX_ASSET_FILE_BYTES};
use footprint_scene::{LineTexture, MipKernel, Texture, VolumeTexture};
use std::path::Path;
use std::sync::Arc;

fn encode(c: [f32; 4], srgb: bool, out: &mut Vec<u8>) {
    for (i, ch) in c.iter().enumerate() {
        out.push(to_unorm8(if srgb && i < 3 { linear_to_srgb(*ch) } else { *ch }));
    }
}

/// Where a problem is (a pointer below the texture) and what it is.
type Located = (String, String);

/// The image cache's lookup: the texels of a source key, made by the function on a miss.
pub type CacheLookup<'a> = dyn FnMut(&str, &dyn Fn() -> Result<Rgba8, String>) -> Result<Arc<Rgba8>, String> + 'a;

/// A line's or volume's size as stored, (W, 1) or (W, H·D), from the scene and file headers.
pub fn kind_size(t: &Texture, base_dir: &Path) -> Result<(u32, u32), Located> {
    if let Some(l) = &t.line {
        return match l {
            LineTexture::Row { file, row } => {
                let (w, h) = super::file_dimensions(&base_dir.join(file)).map_err(|e| ("/line/row/file".into(), e))?;
                if *row >= h {
                    return Err(("/line/row/row".into(), format!("row {row} is outside the image's {h} rows")));
                }
                Ok((w, 1))
            }
            _ => Ok((line_size(l), 1)),
        };
    }
    let v = t.volume.as_ref().expect("a line or a volume");
    let [w, h, d] = volume_size(v, base_dir)?;
    if let Some(side) = [w, h, d].into_iter().find(|&s| s > MAX_VOLUME_SIDE) {
        return Err((
            format!("/volume/{}", v.kind()),
            format!(
                "a side of {side} texels is over the device's 3D texture limit of {MAX_VOLUME_SIDE} (WebGPU's max_texture_dimension_3d)"
            ),
        ));
    }
    Ok((w, h * d))
}

/// A volume's [W, H, D].
pub fn volume_size(v: &VolumeTexture, base_dir: &Path) -> Result<[u32; 3], Located> {
    match v {
        VolumeTexture::Npy(f) => npy_volume_size(&base_dir.join(f)).map_err(|e| ("/volume/npy".into(), e)),
        VolumeTexture::Slices(files) => {
            let mut first = None;
            for (k, f) in files.iter().enumerate() {
                let d = super::file_dimensions(&base_dir.join(f)).map_err(|e| (format!("/volume/slices/{k}"), e))?;
                match first {
                    None => first = Some(d),
                    Some(f0) if f0 != d => {
                        return Err((
                            format!("/volume/slices/{k}"),
                            format!("slice {k} is {}×{}, slice 0 {}×{}: a volume's slices are of one size", d.0, d.1, f0.0, f0.1),
                        ))
                    }
                    _ => {}
                }
            }
            let (w, h) = first.ok_or(("/volume/slices".to_string(), "give at least one slice".to_string()))?;
            Ok([w, h, files.len() as u32])
        }
        _ => Ok(v.procedural_size().expect("procedural")),
    }
}

/// A line's or volume's texels through the image cache: (image, srgb, source key, depth).
pub fn load_kind(t: &Texture, base_dir: &Path, cache: &mut CacheLookup) -> Result<(Arc<Rgba8>, bool, String, u32), Located> {
    let procedural_key = |what: String, srgb: bool| format!("{what}:srgb={srgb}");
    if let Some(l) = &t.line {
        return match l {
            LineTexture::Row { file, row } => {
                let path = base_dir.join(file);
                let key = format!("line:row{row}:{}", path.display());
                let image = super::load_file(&path).map_err(|e| ("/line/row/file".to_string(), e))?;
                let srgb = t.srgb.unwrap_or(true);
                Ok((Arc::new(row_of(&image, *row)), srgb, key, 1))
            }
            _ => {
                let srgb = t.srgb.unwrap_or(false);
                let key = procedural_key(format!("line:{}", serde_json::to_string(l).expect("serialisable")), srgb);
                let image = cache(&key, &|| Ok(line(l, srgb))).map_err(|e| (String::new(), e))?;
                Ok((image, srgb, key, 1))
            }
        };
    }
    let v = t.volume.as_ref().expect("a line or a volume");
    let [_, _, depth] = volume_size(v, base_dir)?;
    match v {
        VolumeTexture::Npy(f) => {
            let path = base_dir.join(f);
            let key = format!("volume:npy:{}", path.display());
            let image = load_npy_volume(&path).map_err(|e| ("/volume/npy".to_string(), e))?;
            Ok((Arc::new(image), t.srgb.unwrap_or(false), key, depth))
        }
        VolumeTexture::Slices(files) => {
            let mut texels = Vec::new();
            let (mut w, mut h) = (0, 0);
            for (k, f) in files.iter().enumerate() {
                let img = super::load_file(&base_dir.join(f)).map_err(|e| (format!("/volume/slices/{k}"), e))?;
                (w, h) = (img.width, img.height);
                texels.extend(img.texels);
            }
            let key =
                format!("volume:slices:{}", files.iter().map(|f| base_dir.join(f).display().to_string()).collect::<Vec<_>>().join("|"));
            Ok((Arc::new(Rgba8 { width: w, height: h * depth, texels }), t.srgb.unwrap_or(true), key, depth))
        }
        _ => {
            let srgb = t.srgb.unwrap_or(false);
            let key = procedural_key(format!("volume:{}", serde_json::to_string(v).expect("serialisable")), srgb);
            let image = cache(&key, &|| Ok(procedural_volume(v, srgb))).map_err(|e| (String::new(), e))?;
            Ok((image, srgb, key, depth))
        }
    }
}

/// A procedural line texture as a W×1 image (a `row` is cut from its file by `prepare`).
pub fn line(l: &LineTexture, srgb: bool) -> Rgba8 {
    let (n, mut texels) = (line_size(l), Vec::new());
    for i in 0..n {
        let c = match l {
            LineTexture::Ramp { size, from, to } => {
                let f = (i as f32 + 0.5) / *size as f32;
                std::array::from_fn(|k| from[k] + (to[k] - from[k]) * f)
            }
            LineTexture::Stripes { period, width, color, background, .. } => {
                if i % period < *width {
                    *color
                } else {
                    *background
                }
            }
            LineTexture::Row { .. } => [0.0; 4],
        };
        encode(c, srgb, &mut texels);
    }
    Rgba8 { width: n, height: 1, texels }
}

/// A procedural line texture's length (a row's is its file's width).
pub fn line_size(l: &LineTexture) -> u32 {
    match l {
        LineTexture::Ramp { size, .. } | LineTexture::Stripes { size, .. } => *size,
        LineTexture::Row { .. } => 0,
    }
}

/// Row `row` of an image as a W×1 image.
pub fn row_of(img: &Rgba8, row: u32) -> Rgba8 {
    let w = img.width as usize * 4;
    Rgba8 { width: img.width, height: 1, texels: img.texels[row as usize * w..(row as usize + 1) * w].to_vec() }
}

/// Trilinear value noise, periodic with period 1 in each coordinate of p (see `VolumeTexture`).
pub struct Noise3 {
    pub cell: u32,
    pub octaves: u32,
    pub seed: u32,
}

impl Noise3 {
    /// A lattice value in [0, 1), from an integer hash.
    fn lattice(&self, i: [u32; 3], octave: u32) -> f32 {
        super::procedural::lattice_value(
            i[0].wrapping_mul(0x9E37_79B9)
                ^ i[1].wrapping_mul(0x85EB_CA6B)
                ^ i[2].wrapping_mul(0x27D4_EB2F)
                ^ octave.wrapping_mul(0xC2B2_AE35)
                ^ self.seed,
        )
    }

    pub fn at(&self, p: [f32; 3]) -> f32 {
        let (mut sum, mut weight, mut amplitude) = (0.0, 0.0, 1.0);
        for o in 0..self.octaves {
            let cells = self.cell.max(1) << o.min(20);
            let f = p.map(|x| x.rem_euclid(1.0) * cells as f32);
            let i0 = f.map(|x| x.floor() as u32);
            let t: [f32; 3] = std::array::from_fn(|k| f[k] - i0[k] as f32);
            let mut v = 0.0;
            for corner in 0..8u32 {
                let d = [corner & 1, (corner >> 1) & 1, (corner >> 2) & 1];
                let w: f32 = (0..3).map(|k| if d[k] == 1 { t[k] } else { 1.0 - t[k] }).product();
                v += w * self.lattice(std::array::from_fn(|k| (i0[k] + d[k]) % cells), o);
            }
            sum += amplitude * v;
            weight += amplitude;
            amplitude *= 0.5;
        }
        sum / weight
    }
}

fn mix(a: [f32; 4], b: [f32; 4], f: f32) -> [f32; 4] {
    std::array::from_fn(|k| a[k] + (b[k] - a[k]) * f)
}

/// A procedural volume (noise, wood, marble), W×H·D, sRGB-encoded when `srgb`.
pub fn procedural_volume(v: &VolumeTexture, srgb: bool) -> Rgba8 {
    let [w, h, d] = v.procedural_size().expect("a procedural volume");
    let noise = match v {
        VolumeTexture::Noise { cell, octaves, seed, .. }
        | VolumeTexture::Wood { cell, octaves, seed, .. }
        | VolumeTexture::Marble { cell, octaves, seed, .. } => Noise3 { cell: *cell, octaves: *octaves, seed: *seed },
        _ => unreachable!("procedural_size is Some"),
    };
    let mut texels = Vec::with_capacity((w * h * d * 4) as usize);
    for k in 0..d {
        for j in 0..h {
            for i in 0..w {
                let p = [(i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32, (k as f32 + 0.5) / d as f32];
                let c = match v {
                    VolumeTexture::Noise { .. } => {
                        let n = noise.at(p);
                        [n, n, n, 1.0]
                    }
                    VolumeTexture::Wood { rings, turbulence, light, dark, .. } => {
                        let r = ((p[0] - 0.5).powi(2) + (p[2] - 0.5).powi(2)).sqrt();
                        let g = (rings * r + turbulence * noise.at(p)).rem_euclid(1.0);
                        mix(*light, *dark, g * g)
                    }
                    VolumeTexture::Marble { veins, turbulence, base, vein, .. } => {
                        let m = 0.5 + 0.5 * (std::f32::consts::TAU * (veins * p[0] + turbulence * noise.at(p))).sin();
                        mix(*vein, *base, m.cbrt())
                    }
                    _ => unreachable!(),
                };
                encode(c, srgb, &mut texels);
            }
        }
    }
    Rgba8 { width: w, height: h * d, texels }
}

/// The header of a `.npy` file: element type and shape, and where the data starts.
pub struct NpyHeader {
    pub float: bool,
    pub shape: Vec<u64>,
    pub data_offset: usize,
}

/// Parse a `.npy` header (format versions 1–3): little-endian `uint8` or `float32`, C order.
pub fn npy_header(bytes: &[u8]) -> Result<NpyHeader, String> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err("not a .npy file (no \\x93NUMPY magic)".into());
    }
    let (len, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize, 12),
        v => return Err(format!(".npy format version {v} is not 1, 2 or 3")),
    };
    let header = bytes.get(start..start + len).ok_or("the .npy header is cut short")?;
    let header = std::str::from_utf8(header).map_err(|_| "the .npy header is not text")?;
    let field = |name: &str| -> Result<&str, String> {
        let at = header.find(&format!("'{name}'")).ok_or(format!("the .npy header has no '{name}'"))?;
        Ok(header[at + name.len() + 2..].trim_start().trim_start_matches(':').trim_start())
    };
    let descr = field("descr")?;
    let float = if descr.starts_with("'<f4'") {
        true
    } else if descr.starts_with("'|u1'") || descr.starts_with("'<u1'") {
        false
    } else {
        return Err(format!("dtype {} is neither uint8 nor little-endian float32", descr.split(',').next().unwrap_or("")));
    };
    if !field("fortran_order")?.starts_with("False") {
        return Err("the array is in Fortran order; save it in C order".into());
    }
    let shape = field("shape")?;
    let shape = shape.strip_prefix('(').and_then(|s| s.split(')').next()).ok_or("the .npy shape is not a tuple")?;
    let shape = shape
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<u64>().map_err(|_| format!("shape entry {s:?} is not a number")))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(NpyHeader { float, shape, data_offset: start + len })
}

/// A `.npy` volume's [W, H, D] from its header alone (D×H×W×C, C in 1, 3, 4).
pub fn npy_volume_size(path: &std::path::Path) -> Result<[u32; 3], String> {
    use std::io::Read;
    footprint_scene::limits::check_regular_file(path, MAX_ASSET_FILE_BYTES)?;
    let mut head = vec![0u8; 4096];
    let mut f = std::fs::File::open(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let n = f.read(&mut head).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    head.truncate(n);
    volume_shape(&npy_header(&head)?)
}

fn volume_shape(h: &NpyHeader) -> Result<[u32; 3], String> {
    match h.shape[..] {
        [d, hh, w, c] if [1, 3, 4].contains(&c) && d > 0 && hh > 0 && w > 0 => {
            let side = |x: u64| u32::try_from(x).map_err(|_| format!("side {x} is too large"));
            Ok([side(w)?, side(hh)?, side(d)?])
        }
        _ => Err(format!("shape {:?} is not D×H×W×C with C = 1, 3 or 4", h.shape)),
    }
}

/// A `.npy` volume's texels (uint8 as they are, float32 clamped to [0, 1] and rounded).
pub fn load_npy_volume(path: &std::path::Path) -> Result<Rgba8, String> {
    let bytes = read_regular_file(path, MAX_ASSET_FILE_BYTES)?;
    let h = npy_header(&bytes)?;
    let [w, hh, d] = volume_shape(&h)?;
    let c = h.shape[3] as usize;
    let count = w as usize * hh as usize * d as usize * c;
    let data = &bytes[h.data_offset..];
    let need = count * if h.float { 4 } else { 1 };
    if data.len() < need {
        return Err(format!("the array needs {need} bytes of data, the file has {}", data.len()));
    }
    let value = |i: usize| -> u8 {
        if h.float {
            to_unorm8(f32::from_le_bytes([data[4 * i], data[4 * i + 1], data[4 * i + 2], data[4 * i + 3]]))
        } else {
            data[i]
        }
    };
    let mut texels = Vec::with_capacity(count / c * 4);
    for t in 0..count / c {
        let v: Vec<u8> = (0..c).map(|k| value(t * c + k)).collect();
        texels.extend(match c {
            1 => [v[0], v[0], v[0], 255],
            3 => [v[0], v[1], v[2], 255],
            _ => [v[0], v[1], v[2], v[3]],
        });
    }
    Ok(Rgba8 { width: w, height: hh * d, texels })
}

/// Taps per output texel and axis the GPU chain's table entries hold (Lanczos-3 needs 12).
pub const MIPGEN_MAX_TAPS: usize = 12;

/// Level `l`'s size of a `size` volume: every axis halved, down to 1.
pub fn volume_level_size([w, h, d]: [u32; 3], l: u32) -> [u32; 3] {
    [(w >> l).max(1), (h >> l).max(1), (d >> l).max(1)]
}

/// Number of levels of a full 3D chain down to 1×1×1.
pub fn volume_level_count(w: u32, h: u32, d: u32) -> u32 {
    32 - w.max(h).max(d).leading_zeros()
}

/// One level down along all three axes with `kernel`'s weights per axis (the 2D chain's
/// tables), in whatever space `px` is in, clamped to [0, 1].
pub fn downsample_volume(kernel: MipKernel, [w, h, d]: [u32; 3], px: &[[f32; 4]]) -> ([u32; 3], Vec<[f32; 4]>) {
    let taps: [Vec<Taps>; 3] = [mip_weights(kernel, w), mip_weights(kernel, h), mip_weights(kernel, d)];
    let n = [taps[0].len() as u32, taps[1].len() as u32, taps[2].len() as u32];
    let mut out = Vec::with_capacity((n[0] * n[1] * n[2]) as usize);
    for tz in &taps[2] {
        for ty in &taps[1] {
            for tx in &taps[0] {
                let mut acc = [0.0f32; 4];
                for &(z, wz) in tz {
                    for &(y, wy) in ty {
                        for &(x, wx) in tx {
                            let s = px[((z * h + y) * w + x) as usize];
                            let wgt = wz * wy * wx;
                            for c in 0..4 {
                                acc[c] += s[c] * wgt;
                            }
                        }
                    }
                }
                out.push(acc.map(|v| v.clamp(0.0, 1.0)));
            }
        }
    }
    (n, out)
}

/// The full 3D mip chain of a W×H·D volume, each level filtered in linear light when `srgb`
/// from the float values of the level above; each level stacked as its base is.
pub fn volume_mip_chain(base: &Rgba8, depth: u32, srgb: bool, kernel: MipKernel) -> Vec<Rgba8> {
    let mut levels = vec![base.clone()];
    let (mut size, mut px) = ([base.width, base.height / depth, depth], to_linear(base, srgb));
    while size.iter().any(|&s| s > 1) {
        let (next_size, next) = downsample_volume(kernel, size, &px);
        levels.push(from_linear(next_size[0], next_size[1] * next_size[2], &next, srgb));
        (size, px) = (next_size, next);
    }
    levels
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stripes_and_ramp_put_each_texel_where_the_formula_says() {
        let s = line(&LineTexture::Stripes { size: 8, period: 4, width: 1, color: [1.0; 4], background: [0.0, 0.0, 0.0, 1.0] }, false);
        let red: Vec<u8> = s.texels.chunks(4).map(|t| t[0]).collect();
        assert_eq!(red, [255, 0, 0, 0, 255, 0, 0, 0]);
        let r = line(&LineTexture::Ramp { size: 4, from: [0.0; 4], to: [1.0; 4] }, false);
        let red: Vec<u8> = r.texels.chunks(4).map(|t| t[0]).collect();
        assert_eq!(red, [32, 96, 159, 223]);
    }

    #[test]
    fn noise_is_periodic_and_depends_on_the_seed() {
        let n = Noise3 { cell: 3, octaves: 3, seed: 7 };
        for p in [[0.1, 0.2, 0.3], [0.77, 0.05, 0.5]] {
            assert!((n.at(p) - n.at([p[0] + 1.0, p[1], p[2] + 1.0])).abs() < 1e-5);
        }
        assert_ne!(n.at([0.3, 0.3, 0.3]), Noise3 { seed: 8, ..n }.at([0.3, 0.3, 0.3]));
    }

    #[test]
    fn volume_chain_keeps_the_mean_down_to_one_texel() {
        let v = procedural_volume(&VolumeTexture::Noise { size: [8, 4, 6], cell: 2, octaves: 2, seed: 1 }, false);
        let chain = volume_mip_chain(&v, 6, false, MipKernel::Box);
        assert_eq!(chain.len(), 4);
        assert_eq!((chain[1].width, chain[1].height), (4, 2 * 3));
        assert_eq!((chain[3].width, chain[3].height), (1, 1));
        let mean = v.texels.chunks(4).map(|t| t[0] as f64).sum::<f64>() / (8 * 4 * 6) as f64;
        assert!((chain[3].texels[0] as f64 - mean).abs() <= 1.0, "{} vs {mean}", chain[3].texels[0]);
    }

    #[test]
    fn npy_headers_give_shape_and_type() {
        let mut f = b"\x93NUMPY\x01\x00".to_vec();
        let h = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3, 4, 1), }";
        f.extend((h.len() as u16).to_le_bytes());
        f.extend(h.as_bytes());
        let parsed = npy_header(&f).unwrap();
        assert!(parsed.float);
        assert_eq!(parsed.shape, [2, 3, 4, 1]);
        assert_eq!(volume_shape(&parsed).unwrap(), [4, 3, 2]);
        assert!(volume_shape(&NpyHeader { float: false, shape: vec![2, 3, 4, 2], data_offset: 0 }).is_err());
    }
}
