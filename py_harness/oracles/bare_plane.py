"""The bare-driver baseline: the foundation scene's textured plane drawn by a minimal program
on the `wgpu` Python package (wgpu-native) on the same Vulkan driver, with nothing of
footprint in it. `python -m py_harness.oracles.bare_plane --frames N` prints JSON timings.

It draws what `scenes/gravel_plane.json` draws — the same quad, camera, 384×384 rgba16float
target with depth, the gravel photo as rgba8unorm-srgb with a full linear-light box mip chain,
and a repeat/trilinear sampler — so footprint's warm frame time can be put against it.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

T_START = time.perf_counter()

import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402

from ..core.paths import SCENES_DIR  # noqa: E402

SHADER = """
struct Uniforms { view_proj: mat4x4<f32> }
@group(0) @binding(0) var<uniform> u: Uniforms;
@group(0) @binding(1) var tex: texture_2d<f32>;
@group(0) @binding(2) var samp: sampler;
struct Out { @builtin(position) clip: vec4<f32>, @location(0) uv: vec2<f32> }
@vertex fn vs(@location(0) p: vec3<f32>, @location(1) uv: vec2<f32>) -> Out {
    return Out(u.view_proj * vec4<f32>(p, 1.0), uv);
}
@fragment fn fs(i: Out) -> @location(0) vec4<f32> { return textureSample(tex, samp, i.uv); }
"""

SIZE = 384
EYE, TARGET, UP = np.array([0, 0.6, 2.0]), np.array([0, 0, -6.0]), np.array([0, 1.0, 0])
FOV_Y_DEG, NEAR, FAR = 50.0, 0.1, 100.0
CORNERS = [[-2, 0, 2], [2, 0, 2], [2, 0, -30], [-2, 0, -30]]
UVS = [[-1, -1], [1, -1], [1, 15], [-1, 15]]


def view_proj() -> np.ndarray:
    """Right-handed look-at and a perspective with WebGPU depth 0..1 (column vectors)."""
    back = (EYE - TARGET) / np.linalg.norm(EYE - TARGET)
    right = np.cross(UP, back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = right, up, back
    view[:3, 3] = -view[:3, :3] @ EYE
    f = 1 / np.tan(np.radians(FOV_Y_DEG) / 2)
    proj = np.array([[f, 0, 0, 0], [0, f, 0, 0], [0, 0, FAR / (NEAR - FAR), NEAR * FAR / (NEAR - FAR)], [0, 0, -1, 0]])
    return proj @ view


def mip_levels(path) -> list[np.ndarray]:
    """sRGB RGBA8 levels, each a 2×2 mean of the last in linear light (the photo is 512²)."""
    rgba = np.asarray(Image.open(path).convert("RGBA"), dtype=np.float64) / 255
    lin = np.where(rgba <= 0.04045, rgba / 12.92, ((rgba + 0.055) / 1.055) ** 2.4)
    lin[..., 3] = rgba[..., 3]
    levels = []
    while True:
        enc = np.where(lin <= 0.0031308, lin * 12.92, 1.055 * lin ** (1 / 2.4) - 0.055)
        enc[..., 3] = lin[..., 3]
        levels.append(np.round(np.clip(enc, 0, 1) * 255).astype(np.uint8))
        if lin.shape[0] == 1 and lin.shape[1] == 1:
            return levels
        lin = lin.reshape(lin.shape[0] // 2, 2, lin.shape[1] // 2, 2, 4).mean(axis=(1, 3))


def run(frames: int) -> dict:
    t_import = time.perf_counter()
    import wgpu

    t0 = time.perf_counter()
    adapters = [a for a in wgpu.gpu.enumerate_adapters_sync() if a.info["backend_type"] == "Vulkan"]
    adapter = next((a for a in adapters if "llvmpipe" in a.info["device"]), adapters[0])
    t_adapter = time.perf_counter()
    device = adapter.request_device_sync()
    t_device = time.perf_counter()

    levels = mip_levels(SCENES_DIR / "textures" / "gravel.png")
    texture = device.create_texture(
        size=(levels[0].shape[1], levels[0].shape[0], 1), format="rgba8unorm-srgb", mip_level_count=len(levels),
        usage=wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_DST,
    )
    for k, lv in enumerate(levels):
        device.queue.write_texture({"texture": texture, "mip_level": k}, lv.tobytes(),
                                   {"bytes_per_row": 4 * lv.shape[1], "rows_per_image": lv.shape[0]},
                                   (lv.shape[1], lv.shape[0], 1))
    sampler = device.create_sampler(address_mode_u="repeat", address_mode_v="repeat", mag_filter="linear",
                                    min_filter="linear", mipmap_filter="linear")
    vertices = np.array([c + uv for c, uv in zip(CORNERS, UVS)], dtype=np.float32)
    indices = np.array([0, 1, 2, 0, 2, 3], dtype=np.uint32)
    vbuf = device.create_buffer_with_data(data=vertices.tobytes(), usage=wgpu.BufferUsage.VERTEX)
    ibuf = device.create_buffer_with_data(data=indices.tobytes(), usage=wgpu.BufferUsage.INDEX)
    ubuf = device.create_buffer_with_data(data=view_proj().T.astype(np.float32).tobytes(), usage=wgpu.BufferUsage.UNIFORM)
    module = device.create_shader_module(code=SHADER)
    pipeline = device.create_render_pipeline(
        layout="auto",
        vertex={"module": module, "entry_point": "vs", "buffers": [{
            "array_stride": 20, "attributes": [{"format": "float32x3", "offset": 0, "shader_location": 0},
                                               {"format": "float32x2", "offset": 12, "shader_location": 1}]}]},
        primitive={"topology": "triangle-list"},
        depth_stencil={"format": "depth32float", "depth_write_enabled": True, "depth_compare": "less"},
        fragment={"module": module, "entry_point": "fs", "targets": [{"format": "rgba16float"}]},
    )
    bind = device.create_bind_group(layout=pipeline.get_bind_group_layout(0), entries=[
        {"binding": 0, "resource": {"buffer": ubuf}}, {"binding": 1, "resource": texture.create_view()},
        {"binding": 2, "resource": sampler}])
    colour = device.create_texture(size=(SIZE, SIZE, 1), format="rgba16float",
                                   usage=wgpu.TextureUsage.RENDER_ATTACHMENT | wgpu.TextureUsage.COPY_SRC)
    depth = device.create_texture(size=(SIZE, SIZE, 1), format="depth32float", usage=wgpu.TextureUsage.RENDER_ATTACHMENT)
    colour_view, depth_view = colour.create_view(), depth.create_view()
    t_setup = time.perf_counter()

    frame_ms = []
    for _ in range(frames + 1):  # the first frame pays the driver's lazy shader compilation
        t = time.perf_counter()
        enc = device.create_command_encoder()
        rp = enc.begin_render_pass(
            color_attachments=[{"view": colour_view, "clear_value": (0.2, 0.3, 0.5, 1), "load_op": "clear", "store_op": "store"}],
            depth_stencil_attachment={"view": depth_view, "depth_clear_value": 1.0, "depth_load_op": "clear", "depth_store_op": "discard"},
        )
        rp.set_pipeline(pipeline)
        rp.set_bind_group(0, bind)
        rp.set_vertex_buffer(0, vbuf)
        rp.set_index_buffer(ibuf, "uint32")
        rp.draw_indexed(6)
        rp.end()
        device.queue.submit([enc.finish()])
        # Wait for the GPU as footprint does (wgpuDevicePoll with wait). wgpu-py 0.32's
        # public on_submitted_work_done_sync() fails against its bundled wgpu-native (a
        # callback signature mismatch), so the poll is called through its internal name.
        device._poll_wait()
        frame_ms.append((time.perf_counter() - t) * 1000)
    pixels = np.frombuffer(device.queue.read_texture({"texture": colour}, {"bytes_per_row": SIZE * 8}, (SIZE, SIZE, 1)),
                           dtype=np.float16).reshape(SIZE, SIZE, 4)
    return {
        "program": "wgpu-py " + wgpu.__version__,
        "adapter": adapter.info["device"],
        "import_ms": (t0 - t_import) * 1000,
        "python_start_to_import_ms": (t_import - T_START) * 1000,
        "adapter_ms": (t_adapter - t0) * 1000,
        "device_ms": (t_device - t_adapter) * 1000,
        "device_startup_ms": (t_device - t0) * 1000,
        "setup_ms": (t_setup - t_device) * 1000,
        "first_frame_ms": frame_ms[0],
        "frame_ms": frame_ms[1:],
        "median_frame_ms": float(np.median(frame_ms[1:])),
        "mean_pixel": pixels.astype(np.float64).mean(axis=(0, 1)).tolist(),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--frames", type=int, default=20)
    args = ap.parse_args(argv)
    json.dump(run(args.frames), sys.stdout)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
