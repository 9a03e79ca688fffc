"""Features for the recognition learners, against hand-computed values and closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from learners import features as F


# -- tactile --------------------------------------------------------------------------------------
def coded_tactile(n: int) -> np.ndarray:
    """Frames whose taxel (pad p, row r, column c) of frame f holds 1000 f + 100 p + 10 r + c."""
    f, p, r, c = np.meshgrid(np.arange(n), np.arange(4), np.arange(3), np.arange(8), indexing="ij")
    return (1000 * f + 100 * p + 10 * r + c).astype(float)


def test_raw_taxels_concatenate_finger1_first_palm_last():
    t = coded_tactile(2)
    raw = F.raw_taxels(t)
    assert raw.shape == (2, 96)
    expected_frame1 = [1000 + 100 * p + 10 * r + c for p in range(4) for r in range(3) for c in range(8)]
    assert raw[1].tolist() == expected_frame1
    assert raw[0, :24].tolist() == [10 * r + c for r in range(3) for c in range(8)]           # finger1
    assert raw[0, 72:].tolist() == [300 + 10 * r + c for r in range(3) for c in range(8)]     # palm
    f1, f2, f3 = F.pad_cues(t)
    assert np.array_equal(f2, raw[:, 24:48]) and np.array_equal(f3, raw[:, 48:72])
    assert np.array_equal(F.pad_pressure(t)[0], [sum(100 * p + 10 * r + c for r in range(3) for c in range(8))
                                                for p in range(4)])
    with pytest.raises(ValueError, match=r"\(4, 3, 8\)"):
        F.raw_taxels(np.zeros((2, 3, 3, 8)))


# -- gradient orientation histogram -------------------------------------------------------------
def orientation_mass(desc: np.ndarray, n_bins: int = 8) -> np.ndarray:
    return desc.reshape(-1, n_bins).sum(axis=0)


def test_vertical_edge_peaks_at_horizontal_gradient_bin():
    img = np.zeros((50, 50))
    img[:, 25:] = 1.0                        # dark to bright to the right: gradient along +x
    mass = orientation_mass(F.gradient_orientation_histogram(img))
    assert np.argmax(mass) == 0 and np.all(mass[1:] == 0) and mass[0] > 0
    mass_flipped = orientation_mass(F.gradient_orientation_histogram(img[:, ::-1]))
    assert np.argmax(mass_flipped) == 4 and np.all(np.delete(mass_flipped, 4) == 0)       # -x: 180 deg
    mass_horizontal_edge = orientation_mass(F.gradient_orientation_histogram(img.T))
    assert np.argmax(mass_horizontal_edge) == 2                                           # +y (down): 90 deg


def test_ramp_between_two_bins_splits_its_mass_linearly():
    # a linear ramp has the same gradient everywhere (central differences are exact on it)
    yy, xx = np.mgrid[0:20, 0:30].astype(float)
    theta = np.deg2rad(22.5 + 45.0 * 0.25)    # a quarter of the way from bin 1 (45 deg) to bin 2 (90 deg)
    img = 0.3 * (np.cos(theta) * xx + np.sin(theta) * yy)
    desc = F.gradient_orientation_histogram(img, cells=(1, 1), clip=None)
    w = np.zeros(8)
    w[0], w[1] = 0.25, 0.75                   # 22.5 + 11.25 deg = bin position 0.75
    w /= np.linalg.norm(w)
    assert np.allclose(desc, w, atol=1e-12)
    assert np.allclose(F.gradient_orientation_histogram(np.full((10, 10), 3.0)), 0.0)     # no gradient


def test_gradient_descriptor_dims_and_l2_norm_per_region():
    rng = np.random.default_rng(0)
    depth = rng.random((3, 50, 50)).astype(np.float32)
    whole = F.gradient_orientation_histogram(depth)
    bands = F.gradient_orientation_histogram(depth, cells=(2, 4), regions=(3, 1))
    assert whole.shape == (3, 128) and bands.shape == (3, 192)
    assert np.allclose(np.linalg.norm(whole, axis=1), 1.0)
    assert np.allclose(np.linalg.norm(bands.reshape(3, 3, 64), axis=2), 1.0)
    assert whole.max() <= 0.2 / np.linalg.norm(np.minimum(whole, 0.2), axis=1).min() + 1e-12


def test_gradient_3x1_bands_in_order():
    # I = x + g(y): g flat in the top third, rising in the middle, falling in the bottom (continuous)
    yy, xx = np.mgrid[0:51, 0:50].astype(float)
    g = np.where(yy <= 16, 0.0, np.where(yy <= 33, yy - 16, 17.0 - (yy - 33)))
    bands = F.gradient_orientation_histogram(xx + g, cells=(1, 1), regions=(3, 1)).reshape(3, 8)
    assert np.argmax(bands, axis=1).tolist() == [0, 1, 7]   # 0 deg, 45 deg, 315 deg


# -- hue histogram --------------------------------------------------------------------------------
def solid(rgb, shape=(9, 12)) -> np.ndarray:
    return np.broadcast_to(np.array(rgb, dtype=np.uint8), (*shape, 3)).copy()


def test_hue_histogram_pure_colours_in_their_bins():
    red, green, blue = solid((255, 0, 0)), solid((0, 255, 0)), solid((0, 0, 255))
    for img, b in ((red, 0), (green, 4), (blue, 8)):
        h = F.hue_histogram(img)
        expected = np.zeros(12)
        expected[b] = 1.0
        assert np.allclose(h, expected, atol=1e-12), (b, h)
    assert np.allclose(F.hue_histogram(solid((90, 90, 90))), 0.0)        # grey has no hue weight
    hue, sat = F.hue_saturation(np.array([[255, 255, 0], [0, 128, 255]], dtype=np.uint8))
    assert np.allclose(hue, [1 / 6, (4 - 128 / 255) / 6]) and np.allclose(sat, [1.0, 1.0])


def test_hue_histogram_weights_by_saturation():
    img = solid((255, 0, 0), (4, 10))
    img[:, 5:] = (127, 255, 127)              # pale green: hue 1/3, saturation 128/255
    h = F.hue_histogram(img)
    s_pale = 128 / 255
    assert np.isclose(h[0], 1.0 / (1.0 + s_pale)) and np.isclose(h[4], s_pale / (1.0 + s_pale))
    assert np.isclose(h.sum(), 1.0) and np.count_nonzero(h) == 2


def test_hue_3x1_thirds_in_order():
    img = np.zeros((30, 8, 3), dtype=np.uint8)
    img[:10] = (255, 0, 0)
    img[10:20] = (0, 255, 0)
    img[20:] = (0, 0, 255)
    bands = F.hue_histogram(img, regions=(3, 1)).reshape(3, 12)
    assert np.argmax(bands, axis=1).tolist() == [0, 4, 8]
    assert np.allclose(bands.sum(axis=1), 1.0)
    flipped = F.hue_histogram(img[::-1], regions=(3, 1)).reshape(3, 12)
    assert np.argmax(flipped, axis=1).tolist() == [8, 4, 0]
    whole = F.hue_histogram(img)
    assert np.allclose(whole[[0, 4, 8]], 1 / 3)


# -- sparse coding --------------------------------------------------------------------------------
def test_omp_with_orthonormal_dictionary_keeps_largest_projections():
    rng = np.random.default_rng(1)
    Q, _ = np.linalg.qr(rng.normal(size=(9, 9)))
    D = Q.T                                    # rows: orthonormal atoms
    X = rng.normal(size=(50, 9))
    codes = F.omp(D, X, 3)
    proj = X @ D.T
    keep = np.argsort(-np.abs(proj), axis=1)[:, :3]
    expected = np.zeros_like(proj)
    np.put_along_axis(expected, keep, np.take_along_axis(proj, keep, axis=1), axis=1)
    assert np.allclose(codes, expected, atol=1e-9)


def test_ksvd_recovers_a_planted_dictionary_and_is_seeded():
    # 8 orthonormal atoms in 9-D, every signal a random combination of 2 of them
    rng = np.random.default_rng(2)
    Q, _ = np.linalg.qr(rng.normal(size=(9, 9)))
    atoms = Q.T[:8]
    support = np.array([rng.choice(8, 2, replace=False) for _ in range(600)])
    coef = np.zeros((600, 8))
    np.put_along_axis(coef, support, rng.uniform(0.5, 2.0, (600, 2)) * rng.choice([-1, 1], (600, 2)), axis=1)
    X = coef @ atoms

    def rel_error(D):
        return np.linalg.norm(X - F.omp(D, X, 2) @ D) / np.linalg.norm(X)

    D = F.ksvd(X, 8, 2, 20, seed=3)
    assert np.abs(atoms @ D.T).max(axis=1).min() > 0.999
    assert rel_error(D) < 1e-6 < 0.1 < rel_error(F.ksvd(X, 8, 2, 1, seed=3))
    assert np.allclose(np.linalg.norm(D, axis=1), 1.0)
    assert np.array_equal(D, F.ksvd(X, 8, 2, 20, seed=3))


def test_hmp_encoder_pools_patch_codes():
    rng = np.random.default_rng(4)
    pads = rng.random((40, 3, 8))
    pads[:, :, 4:] = 0.0                      # right half of every pad untouched
    enc = F.HMPTactileEncoder(n_atoms=6, sparsity=2, n_iter=3, seed=0).fit(pads)
    feats = enc.transform(pads)
    assert feats.shape == (40, 18)
    patches = F.HMPTactileEncoder.patches(pads).reshape(-1, 9)
    codes = np.abs(F.omp(enc.dictionary, patches, 2)).reshape(40, 6, 6)
    assert np.allclose(feats[:, :6], codes.max(axis=1))
    assert np.allclose(feats[:, 6:12], codes[:, :3].max(axis=1))
    assert np.allclose(feats[:, 12:], codes[:, 3:].max(axis=1))
    # patch 5 covers columns 5-7, all zero: its codes are zero
    assert np.allclose(codes[:, 5], 0.0)
    with pytest.raises(ValueError, match="before fit"):
        F.HMPTactileEncoder().transform(pads)


def test_jet_colour_coding_maps_near_to_blue_and_far_to_red():
    assert np.allclose(F.jet_colormap(np.array([0.0, 0.5, 1.0])), [[0, 0, 0.5], [0.5, 1, 0.5], [0.5, 0, 0]])
    depth = np.tile(np.linspace(0.5, 1.0, 8), (4, 1))         # far to the right
    depth[0, 0] = 0.0                                          # no reading
    rgb = F.colour_coded_depth(depth)
    assert rgb.shape == (4, 8, 3) and np.all(rgb[0, 0] == 0.0)
    assert np.allclose(rgb[1, 0], [0, 0, 0.5]) and np.allclose(rgb[1, -1], [0.5, 0, 0])
    # a stray far reading (an edge pixel) does not squash the rest of the frame into blue
    stray = np.tile(np.linspace(0.5, 1.0, 50), (50, 1))
    stray[0, 0] = 5.0
    coded = F.colour_coded_depth(stray)
    assert np.allclose(coded[25, -1], [0.5, 0, 0]) and np.allclose(coded[25, 0], [0, 0, 0.5])
    # each frame is scaled to its own range: shifting every depth leaves the image as it was
    assert np.allclose(F.colour_coded_depth(np.where(depth > 0, depth + 0.3, 0.0)), rgb)
    # the hue histogram of the coded image tells a near-heavy frame from a far-heavy one
    near = np.where(depth > 0, np.minimum(depth, 0.6), 0.0)
    near[:, -1] = 1.0
    h_near, h_ramp = F.hue_histogram(F.colour_coded_depth(near)), F.hue_histogram(rgb)
    assert h_near[8] > h_ramp[8] and not np.allclose(h_near, h_ramp)      # more blue (bin 8)
    frame = np.tile(np.linspace(0.5, 1.0, 50), (50, 1))
    cues = F.image_cues(frame[None])
    assert set(cues) == {"depth_grad", "depth_grad_3x1", "depth_hue", "depth_hue_3x1"}
    assert np.allclose(cues["depth_hue"][0], F.hue_histogram(F.colour_coded_depth(frame)))
