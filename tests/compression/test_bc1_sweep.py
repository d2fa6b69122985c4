"""BC1's failure sweep (py_harness.families.compression.sweep): the synthetic blocks are what
each sweep says they are, every encoder's error stays within its measured bound at every point,
and the failure region is where the blocks leave one line of colours."""

from __future__ import annotations

import numpy as np
import pytest

from py_harness.families.compression import sweep

# RGB RMSE in 8-bit levels of the specification's decode, measured on this machine (x86-64,
# quicktex 0.2, etcpak 0.9.x, intel_tex_2 through bc1-ispc), one value per point of
# sweep.SWEEPS. The images come from a fixed seed and every encoder is deterministic, so the
# bound is the measured value × MARGIN: room for another compiler's float rounding in a peer,
# while an encoder that loses 3 % at any one point fails.
MEASURED = {
    "colours": {
        "footprint fast": (0.522, 2.083, 25.643, 33.724, 41.864, 45.868, 52.494),
        "footprint hq": (0.522, 2.021, 25.444, 33.432, 41.575, 45.538, 52.234),
        "rgbcx 0": (0.727, 2.187, 26.928, 35.606, 43.543, 47.568, 54.113),
        "rgbcx 18": (0.727, 1.886, 25.552, 33.556, 41.575, 45.569, 52.192),
        "intel_tex_2 (ISPC)": (2.109, 2.083, 26.109, 34.177, 42.384, 46.363, 53.289),
        "etcpak": (2.902, 35.128, 45.899, 52.517, 58.293, 60.120, 63.263),
    },
    "noise": {
        "footprint fast": (1.550, 1.715, 2.180, 3.402, 6.000, 11.416, 22.340, 41.746),
        "footprint hq": (1.356, 1.538, 2.022, 3.286, 5.918, 11.307, 22.192, 41.531),
        "rgbcx 0": (1.505, 1.717, 2.164, 3.470, 6.295, 12.052, 23.243, 43.131),
        "rgbcx 18": (1.397, 1.571, 2.048, 3.310, 5.920, 11.310, 22.201, 41.506),
        "intel_tex_2 (ISPC)": (1.852, 1.865, 2.241, 3.488, 6.110, 11.580, 22.701, 42.307),
        "etcpak": (3.073, 3.080, 3.371, 4.619, 7.666, 14.384, 27.916, 51.955),
    },
    "third_colour": {
        "footprint fast": (2.717, 2.870, 3.329, 4.691, 7.846, 10.139, 11.051, 11.364),
        "footprint hq": (1.638, 1.880, 2.532, 4.231, 7.704, 9.975, 10.919, 11.303),
        "rgbcx 0": (2.775, 3.005, 3.557, 5.063, 8.560, 11.001, 11.757, 12.218),
        "rgbcx 18": (1.442, 1.759, 2.463, 4.254, 7.752, 9.972, 10.919, 11.270),
        "intel_tex_2 (ISPC)": (2.705, 2.852, 3.329, 4.688, 7.986, 10.275, 11.208, 11.396),
        "etcpak": (8.879, 8.883, 9.091, 9.884, 11.981, 14.280, 16.798, 22.160),
    },
}
MARGIN = 1.03


def blocks_of(img: np.ndarray) -> np.ndarray:
    b = img.shape[0] // 4
    return img[..., :3].reshape(b, 4, b, 4, 3).swapaxes(1, 2).reshape(-1, 16, 3).astype(np.float64)


@pytest.mark.parametrize("k", sweep.SWEEPS["colours"][0])
def test_each_block_of_the_colours_sweep_has_k_distinct_colours(k):
    for blk in blocks_of(sweep.colours_image(k)):
        assert len(np.unique(blk, axis=0)) == k


def test_the_noise_sweep_is_the_gradient_plus_noise_of_its_sigma():
    clean = sweep.noise_image(0).astype(np.float64)
    for s in (4, 16):
        d = sweep.noise_image(s)[..., :3] - clean[..., :3]
        assert abs(d.std() - s) < 0.05 * s


@pytest.mark.parametrize("d", (0, 16, 96))
def test_the_third_colour_lies_its_distance_from_the_edges_line(d):
    """Column 1's colour is d levels (± the rounding) from the line through columns 0 and 2."""
    blk = blocks_of(sweep.third_colour_image(d))
    a, c, b = blk[:, 0], blk[:, 1], blk[:, 2]
    u = (b - a) / np.linalg.norm(b - a, axis=1, keepdims=True)
    off = (c - a) - ((c - a) * u).sum(1, keepdims=True) * u
    assert np.allclose(np.linalg.norm(off, axis=1), d, atol=1.5)
    assert (blk[:, 3] == b).all() and (blk[:, 4] == a).all()


@pytest.fixture(scope="module")
def result():
    return sweep.run()


def test_the_sweep_has_every_encoder_at_every_point(result):
    for name, (xs, _, _) in sweep.SWEEPS.items():
        assert result[name]["x"] == list(xs)
        assert set(result[name]["curves"]) == set(sweep.ENCODERS) == set(MEASURED[name])
        for enc, want in MEASURED[name].items():
            assert len(result[name]["curves"][enc]) == len(want) == len(xs)


@pytest.mark.parametrize("name", sweep.SWEEPS)
@pytest.mark.parametrize("encoder", sweep.ENCODERS)
def test_each_encoders_error_stays_within_its_measured_bound_at_each_point(result, name, encoder):
    xs = result[name]["x"]
    got = result[name]["curves"][encoder]
    over = {x: (round(g, 3), round(MARGIN * m, 3)) for x, g, m in zip(xs, got, MEASURED[name][encoder]) if g > MARGIN * m}
    assert not over, over


def test_the_failure_region_is_where_the_blocks_leave_one_line(result):
    """Every encoder fails from three random colours a block and from noise σ 16, and passes on
    one colour a block and at σ 4; every encoder but etcpak (whose end points are the bounding
    box's corners, which two random colours rarely are) passes on two colours a block and on
    the edge with its third colour on or near the line."""
    def fails(name, x, enc):
        r = result[name]
        return r["fails"][enc][r["x"].index(x)]

    for enc in sweep.ENCODERS:
        assert not fails("colours", 1, enc) and fails("colours", 3, enc), enc
        assert not fails("noise", 4, enc) and fails("noise", 16, enc), enc
        assert fails("third_colour", 96, enc), enc
        if enc != "etcpak":
            assert not fails("colours", 2, enc) and not fails("third_colour", 4, enc), enc
        else:
            assert fails("colours", 2, enc) and fails("third_colour", 0, enc), enc
