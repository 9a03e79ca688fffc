"""Tactile pads: dense images, force conservation, compact blobs, silence without contact."""

import mujoco
import numpy as np
import pytest

import sim  # noqa: F401  (headless rendering backend before mujoco renders anything)
from models import model_path
from sim.sensors.tactile import PADS, TactileReader, read_taxels, spread_kernel


def _press(kind: str, pad: str, force_n: float, offset_m=(0.0, 0.0)):
    """Hand fixed in space, gravity off; a free probe pushed onto ``pad`` along its normal by ``force_n``.

    Returns (reader, data, probe contact point in the pad's 2-D frame).
    """
    spec = mujoco.MjSpec.from_file(str(model_path("bhand")))
    spec.option.gravity = [0.0, 0.0, 0.0]
    m0 = spec.compile()
    d0 = mujoco.MjData(m0)
    mujoco.mj_forward(m0, d0)
    sid = m0.site(f"{pad}_pad").id
    rot = d0.site_xmat[sid].reshape(3, 3)
    normal = rot[:, 2] if pad == "palm" else rot[:, 0]
    u = rot[:, 1]
    v = np.cross(normal, u)
    centre = d0.site_xpos[sid] + (0.0 if pad == "palm" else 0.029) * rot[:, 2] + u * offset_m[0]
    centre = centre + (rot[:, 0] if pad == "palm" else rot[:, 2]) * offset_m[1]
    probe = spec.worldbody.add_body(name="probe")
    probe.add_freejoint()
    cap_top = 0.0015  # taxel caps stand 1.5 mm above the pad face (bhand.xml)
    if kind == "plate":
        half = [0.004, 0.036, 0.039] if pad == "palm" else [0.004, 0.03, 0.025]
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, np.column_stack([normal, u, v]).flatten())
        probe.quat = quat
        probe.pos = centre + normal * (cap_top + half[0] + 2e-4)
        probe.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=half, mass=0.3, contype=1, conaffinity=3)
    else:
        probe.pos = centre + normal * (cap_top + 0.005 + 2e-4)
        probe.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.005, 0, 0], mass=0.3, contype=1, conaffinity=3)
    m = spec.compile()
    # stiff finger servos so the pad does not turn away under the load
    m.actuator_gainprm[:, 0] *= 50
    m.actuator_biasprm[:, 1] *= 50
    m.actuator_forcerange[:] *= 50
    m.dof_damping[-6:] = 0.5
    d = mujoco.MjData(m)
    d.xfrc_applied[m.body("probe").id, :3] = -normal * force_n
    for _ in range(1500):
        mujoco.mj_step(m, d)
    reader = TactileReader(m)
    return reader, d, reader.to_pad_frame(d, PADS.index(pad), centre), m


def test_kernel_preserves_force_and_is_local():
    k = spread_kernel(0.7)
    np.testing.assert_allclose(k.sum(axis=0), 1.0, atol=1e-12)
    # a load on the centre taxel (1, 3) reaches only its 3 x 3 neighbourhood
    src = np.zeros(24)
    src[1 * 8 + 3] = 1.0
    img = (k @ src).reshape(3, 8)
    assert np.count_nonzero(img) == 9 and img[1, 3] == img.max()
    np.testing.assert_array_equal(spread_kernel(0.0), np.eye(24))


@pytest.mark.parametrize("pad", ["f3", "palm"])
def test_flat_plate_lights_the_pad_and_conserves_force(pad):
    force_n = 5.0
    reader, d, _, _ = _press("plate", pad, force_n)
    p = PADS.index(pad)
    img = reader.read(d)[p]
    raw = reader.read_raw(d)[p]
    # the plate covers the pad (on the palm: the 6 of 8 columns between the knuckles)
    assert np.count_nonzero(raw > 0.01) >= (18 if pad == "palm" else 24)
    assert img.sum() == pytest.approx(force_n, rel=0.10)
    # a uniform press: no taxel carries more than three times the mean load
    assert raw.max() < 3.0 * force_n / 24
    others = [q for q in range(4) if q != p]
    assert np.all(reader.read(d)[others] == 0.0)


@pytest.mark.parametrize("pad,offset", [("f3", (0.0, 0.0)), ("f3", (0.006, -0.012)), ("palm", (-0.008, 0.017))])
def test_small_sphere_lights_a_compact_blob_at_the_contact(pad, offset):
    force_n = 3.0
    reader, d, contact_uv, _ = _press("sphere", pad, force_n, offset)
    p = PADS.index(pad)
    img = reader.read(d)[p]
    lit = img > 0.02 * img.max()
    assert 2 <= lit.sum() <= 12                      # a blob, not the whole pad
    assert img.sum() == pytest.approx(force_n, rel=0.10)
    centres = reader.centres_m[p]                    # (3, 8, 2)
    centroid = (img[..., None] * centres).sum(axis=(0, 1)) / img.sum()
    pitch = np.array([abs(centres[1, 0, 0] - centres[0, 0, 0]), abs(centres[0, 1, 1] - centres[0, 0, 1])])
    assert np.all(np.abs(centroid - contact_uv) <= pitch)


def test_no_contact_gives_all_zero_taxels():
    m = mujoco.MjModel.from_xml_path(str(model_path("bhand")))
    d = mujoco.MjData(m)
    d.ctrl[:] = [1.0, 1.2, 1.2, 1.2, 0.4, 0.4, 0.4]
    for _ in range(500):
        mujoco.mj_step(m, d)
    out = read_taxels(m, d)
    assert out.shape == (4, 3, 8)
    assert np.all(out == 0.0)


def test_reader_finds_prefixed_hand_and_rejects_models_without_pads():
    spec = mujoco.MjSpec()
    hand = mujoco.MjSpec.from_file(str(model_path("bhand")))
    spec.option.integrator, spec.option.cone, spec.option.impratio = (
        hand.option.integrator, hand.option.cone, hand.option.impratio)
    spec.worldbody.add_frame().attach_body(hand.body("palm"), "hand/", "")
    m = spec.compile()
    assert TactileReader(m).prefix == "hand/"
    bare = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='1'/></worldbody></mujoco>")
    with pytest.raises(ValueError, match="taxel"):
        TactileReader(bare)


# offsets (across, along) from the pad's middle, m: cap centres, the seams between caps (finger rows
# every 8 mm, columns every 6.5 mm: the middle of the pad is a column seam), the border and a corner
@pytest.mark.parametrize("pad,offset", [
    ("f2", (0.0, 0.0)),            # on a column seam
    ("f2", (0.004, 0.00325)),      # on a row seam, in a column
    ("f2", (0.004, 0.0)),          # where four caps meet
    ("f2", (0.0115, 0.0)),         # at the side border of the face
    ("f1", (-0.0115, 0.0235)),     # at the corner by the fingertip
    ("f3", (0.0, -0.0235)),        # by the distal joint, below the first row of the old layout
    ("palm", (0.0117, 0.0)),       # palm: on a row seam, between two columns
])
def test_known_force_anywhere_on_a_pad_sums_to_that_force(pad, offset):
    force_n = 4.0
    reader, d, _, m = _press("sphere", pad, force_n, offset)
    p = PADS.index(pad)
    total = reader.read(d)[p].sum()
    assert total == pytest.approx(force_n, rel=0.05)
    # every contact went through exactly one taxel: the independent mj_contactForce sum on the link agrees
    np.testing.assert_allclose(reader.link_normal_force(m, d)[p], total, rtol=1e-9)


def test_an_edge_lying_on_a_seam_is_counted_once():
    """A thin flat bar (an object's edge) pressed along the seam between two rows of caps touches both
    rows; each contact belongs to one cap, so the pad reads the force once (touch sites counted it twice)."""
    spec = mujoco.MjSpec.from_file(str(model_path("bhand")))
    spec.option.gravity = [0.0, 0.0, 0.0]
    m0 = spec.compile()
    d0 = mujoco.MjData(m0)
    mujoco.mj_forward(m0, d0)
    sid = m0.site("f3_pad").id
    rot = d0.site_xmat[sid].reshape(3, 3)
    normal, along = rot[:, 0], rot[:, 2]
    seam = d0.site_xpos[sid] + 0.029 * along + 0.004 * rot[:, 1]
    rod = spec.worldbody.add_body(name="rod", pos=seam + normal * (0.0015 + 0.001 + 1e-4))
    rod.add_freejoint()
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.column_stack([normal, rot[:, 1], along]).flatten())
    rod.quat = quat
    # bar along the pad (its local z = pad "along"): 2 mm thick, 4 mm wide across the seam, 40 mm long
    rod.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.001, 0.002, 0.02], mass=0.05, contype=1, conaffinity=3)
    m = spec.compile()
    m.actuator_gainprm[:, 0] *= 50
    m.actuator_biasprm[:, 1] *= 50
    m.actuator_forcerange[:] *= 50
    d = mujoco.MjData(m)
    force_n = 3.0
    d.xfrc_applied[m.body("rod").id, :3] = -normal * force_n
    for _ in range(1500):
        mujoco.mj_step(m, d)
    reader = TactileReader(m)
    raw = reader.read_raw(d)[PADS.index("f3")]
    assert (raw[1] > 0.05).sum() >= 3 and (raw[2] > 0.05).sum() >= 3     # both rows touched
    assert raw.sum() == pytest.approx(force_n, rel=0.05)
    np.testing.assert_allclose(reader.link_normal_force(m, d)[PADS.index("f3")], raw.sum(), rtol=1e-9)
