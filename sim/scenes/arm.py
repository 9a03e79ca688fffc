"""The 4-DoF arm scene (``arm``; ``identify`` is its former name): the iCub-like arm of ``models/arm4`` on
its fixed torso, with the shoulder F/T sensor, the head camera and the realism options of paper 003, and
the streams it declares.

Streams (``ARM_STREAMS``):

- ``proprio``: joint encoders (rad) at the physics rate, differentiated as the arm's DSP does
  (backward difference over ``window`` steps, paper 003 eq. 1.1) or taken from the simulator, then
  sampled at ``rate_hz`` (zero-order hold of the DSP output); value = [q, qdot, qddot].
- ``wrench``: the shoulder F/T sensor, [force (N), torque (N m)] in the sensor frame.
- ``depth``: metric depth image (m) of the head camera.
- ``vision``: pixel (u, v) of the hand's centroid in the head camera, from a rendered segmentation.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from models import model_path
from sim.scenes.base import Scene, load_spec
from sim.streams import Corruption, StreamSpec, select_streams

__all__ = ["ARM_JOINTS", "ARM_STREAMS", "build_arm_scene", "build_identify_scene", "set_actuator_mode",
           "add_series_elastic_transmissions", "add_cable", "MINI45_FORCE_RESOLUTION_N",
           "MINI45_TORQUE_RESOLUTION_NM", "ENCODER_RESOLUTION_RAD", "arm_streams"]

#: joint names of the 4-DoF arm, in qpos order
ARM_JOINTS = ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow")

# ATI Mini45 (SI-145-5): resolution 1/16 N in force and 1/752 N m in torque (ATI datasheet); noise
# is taken at about one resolution step.
MINI45_FORCE_RESOLUTION_N = 1.0 / 16.0
MINI45_TORQUE_RESOLUTION_NM = 1.0 / 752.0
# iCub joint encoders: 12-bit absolute (AEA) encoders on the joint side, 2 pi / 4096 rad per count.
ENCODER_RESOLUTION_RAD = 2.0 * np.pi / 4096.0

# Velocity-servo gain (N m s/rad): with the armature below, the joint-space inertias are 0.02-0.08
# kg m^2, so kv dt / I stays below 0.1 (explicitly stable) and a velocity step settles in ~20 ms.
VELOCITY_KV_NMS_PER_RAD = 2.0
# Reflected rotor inertia (kg m^2) of each arm joint: the iCub shoulder/elbow use frameless brushless
# motors (rotor inertia about 1e-6 kg m^2) behind 100:1 harmonic drives, i.e. about 1e-6 * 100^2.
# The URDF omits it; it changes the joint-space inertia only, not what the F/T sensor measures.
ARM_ARMATURE_KG_M2 = 0.01


ARM_STREAMS: dict[str, StreamSpec] = {
    "proprio": StreamSpec("proprio", "proprio", rate_hz=50.0, delay_s=0.0,
                          corruption=Corruption(quantum=ENCODER_RESOLUTION_RAD),
                          options={"derivatives": "numerical", "window": 35, "joints": list(ARM_JOINTS)}),
    "wrench": StreamSpec("wrench", "wrench", rate_hz=1000.0, delay_s=0.0,
                         corruption=Corruption(noise_std=[MINI45_FORCE_RESOLUTION_N] * 3
                                               + [MINI45_TORQUE_RESOLUTION_NM] * 3),
                         options={"force_sensor": "ft_force", "torque_sensor": "ft_torque"}),
    "depth": StreamSpec("depth", "depth", rate_hz=10.0, delay_s=0.033,
                        corruption=Corruption(noise_std=0.002),
                        options={"camera": "head_cam", "width": 64, "height": 48}),
    "vision": StreamSpec("vision", "vision", rate_hz=10.0, delay_s=0.033,
                         corruption=Corruption(noise_std=0.5),
                         options={"camera": "head_cam", "width": 160, "height": 120, "geom_prefix": "hand"}),
}

def set_actuator_mode(spec: mujoco.MjSpec, mode: str, joints=ARM_JOINTS) -> None:
    """Make the joint actuators position servos, velocity servos or plain torque motors.

    ``ctrl`` is then the target angle (rad), the target velocity (rad/s) or the torque (N m).
    Position servos keep the gains of the model file.
    """
    valid = ("position", "velocity", "torque")
    if mode not in valid:
        raise ValueError(f"actuator_mode {mode!r} unknown; valid: {', '.join(valid)}")
    by_target = {a.target: a for a in spec.actuators}
    for joint in joints:
        act = by_target.get(joint)
        if act is None:
            raise ValueError(f"no actuator drives joint {joint!r}")
        jnt = spec.joint(joint)
        if mode == "position":
            act.ctrlrange = np.array(jnt.range, dtype=float)
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        elif mode == "velocity":
            act.set_to_velocity(kv=VELOCITY_KV_NMS_PER_RAD)
            # joint speed limit of the iCub shoulder/elbow motors: about 3 rad/s (datasheet 170 deg/s)
            act.ctrlrange = np.array([-3.0, 3.0])
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        else:
            act.set_to_motor()
            act.ctrlrange = np.array(act.forcerange, dtype=float)
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE


def _exact_acceleration_integrator(spec: mujoco.MjSpec) -> None:
    # Explicit Euler without implicit damping: qvel[k+1] = qvel[k] + dt * qacc[k] holds exactly, so the
    # true joint acceleration behind each F/T reading is recoverable from the velocity trace.
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_EULERDAMP


# Series-elastic transmission between each motor and its link (paper 003 names elastic tendons and
# rubber belts in the arm). Stiffness (N m/rad) of the order measured for cable-driven iCub joints
# (a few hundred N m/rad), so a 2 N m gravity load deflects the link by about 0.01 rad; the damping
# (N m s/rad) keeps the transmission mode (about 30-60 Hz with the link inertias) lightly damped.
SEA_STIFFNESS_NM_PER_RAD = 200.0
SEA_DAMPING_NMS_PER_RAD = 0.2
# Link-side inertia kept on the link joints when the rotor inertia moves to the motor side (kg m^2):
# the gearbox output stage; it keeps explicit Euler stable on the light wrist-side links.
SEA_LINK_ARMATURE_KG_M2 = 0.002
# Passive cable crossing the F/T sensor, from the shoulder (before the sensor) to the elbow (after
# it): the wiring loom of the forearm motors. Stiffness (N/m), damping (N s/m) and dry friction (N)
# chosen so it loads the sensor by one to a few newtons over the workspace, as a loom does.
CABLE_STIFFNESS_N_PER_M = 60.0
CABLE_DAMPING_NS_PER_M = 2.0
CABLE_FRICTION_N = 0.3
CABLE_SLACK_FRACTION = 0.8  # rest length as a fraction of the length at the home pose: always taut


def _quat_rotate(quat: np.ndarray, vec: np.ndarray) -> np.ndarray:
    out = np.zeros(3)
    mujoco.mju_rotVecQuat(out, np.asarray(vec, dtype=float), np.asarray(quat, dtype=float))
    return out


def add_series_elastic_transmissions(spec: mujoco.MjSpec, joints=ARM_JOINTS, *,
                                     stiffness_nm_per_rad: float = SEA_STIFFNESS_NM_PER_RAD,
                                     damping_nms_per_rad: float = SEA_DAMPING_NMS_PER_RAD,
                                     rotor_armature_kg_m2: float = ARM_ARMATURE_KG_M2) -> list[str]:
    """Put a motor rotor behind each joint, coupled to the link through a spring-damper.

    For joint ``j`` a rotor body with hinge ``j_motor`` (same axis, in the joint's parent body, so
    the motor's stator reaction lands where the motor sits) carries the reflected rotor inertia;
    the joint's actuator moves to the rotor, and a fixed tendon ``j_sea`` with length
    ``q_link - q_motor`` applies ``-k (q_link - q_motor) - c (qd_link - qd_motor)`` to both. The
    encoder then reads the motor side. Returns the motor joint names.
    """
    model = spec.compile()
    motors = []
    by_target = {a.target: a for a in spec.actuators}
    for joint in joints:
        jid = model.joint(joint).id
        body_id = model.jnt_bodyid[jid]
        quat = model.body_quat[body_id]
        pos = model.body_pos[body_id] + _quat_rotate(quat, model.jnt_pos[jid])
        axis = _quat_rotate(quat, model.jnt_axis[jid])
        parent = spec.body(model.body(int(model.body_parentid[body_id])).name)
        rotor = parent.add_body(name=f"{joint}_rotor", pos=pos)
        # a near-massless rotor body (1 g, on the axis): its inertia is the joint armature
        rotor.mass = 1e-3
        rotor.inertia = np.full(3, 1e-8)
        rotor.explicitinertial = True
        link_joint = spec.joint(joint)
        motor = rotor.add_joint(name=f"{joint}_motor", type=mujoco.mjtJoint.mjJNT_HINGE, axis=axis,
                                range=np.array(link_joint.range), armature=rotor_armature_kg_m2,
                                damping=link_joint.damping)
        motor.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        link_joint.armature = SEA_LINK_ARMATURE_KG_M2
        link_joint.damping = np.zeros(3)  # the viscous friction sits in the motor and gearbox
        tendon = spec.add_tendon(name=f"{joint}_sea", stiffness=stiffness_nm_per_rad, damping=damping_nms_per_rad)
        tendon.springlength = np.array([0.0, 0.0])
        tendon.wrap_joint(joint, 1.0)
        tendon.wrap_joint(f"{joint}_motor", -1.0)
        by_target[joint].target = f"{joint}_motor"
        motors.append(f"{joint}_motor")
    return motors


def add_cable(spec: mujoco.MjSpec, *, stiffness_n_per_m: float = CABLE_STIFFNESS_N_PER_M,
              damping_ns_per_m: float = CABLE_DAMPING_NS_PER_M, friction_n: float = CABLE_FRICTION_N,
              home_qpos: np.ndarray | None = None) -> None:
    """A passive spatial tendon from the shoulder (before the F/T sensor) to the forearm (after it).

    Its elastic, damping and friction forces depend on the arm's pose and velocity and pass through
    the sensor, which the rigid-body model of the arm does not know about.
    """
    spec.body("shoulder_2").add_site(name="cable_shoulder", pos=[0.0, -0.03, 0.03], size=[0.004, 0, 0])
    spec.body("forearm").add_site(name="cable_elbow", pos=[-0.025, 0.0, 0.03], size=[0.004, 0, 0])
    model = spec.compile()
    data = mujoco.MjData(model)
    if home_qpos is not None:
        data.qpos[:len(home_qpos)] = home_qpos
    mujoco.mj_kinematics(model, data)
    length = np.linalg.norm(data.site("cable_shoulder").xpos - data.site("cable_elbow").xpos)
    cable = spec.add_tendon(name="cable", stiffness=stiffness_n_per_m, damping=damping_ns_per_m,
                            frictionloss=friction_n, rgba=[0.1, 0.1, 0.1, 1.0], width=0.002)
    cable.springlength = np.array([0.0, CABLE_SLACK_FRACTION * length])
    cable.wrap_site("cable_shoulder")
    cable.wrap_site("cable_elbow")


def _take_home_key(spec: mujoco.MjSpec) -> tuple[dict[str, float], np.ndarray]:
    """Remove the ``home`` keyframe, keeping its joint values by name (edits change the qpos layout)."""
    model = spec.compile()
    key = spec.key("home")
    qpos = np.asarray(key.qpos, dtype=float)
    values = {model.joint(i).name: float(qpos[model.jnt_qposadr[i]]) for i in range(model.njnt)
              if int(model.jnt_type[i]) in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))}
    ctrl = np.asarray(key.ctrl, dtype=float).copy()
    spec.delete(key)
    return values, ctrl


def _restore_home_key(spec: mujoco.MjSpec, values: dict[str, float], ctrl: np.ndarray,
                      motor_joints=()) -> mujoco.MjModel:
    """Re-create the ``home`` keyframe on the edited spec; motors start where their links are."""
    model = spec.compile()
    qpos = model.qpos0.copy()
    for name, value in values.items():
        qpos[model.jnt_qposadr[model.joint(name).id]] = value
    for motor in motor_joints:
        qpos[model.jnt_qposadr[model.joint(motor).id]] = values[motor.removesuffix("_motor")]
    spec.add_key(name="home", qpos=qpos, ctrl=ctrl[:model.nu] if len(ctrl) >= model.nu else np.zeros(model.nu))
    return spec.compile()


def build_arm_scene(rng: np.random.Generator, *, actuator_mode: str = "position",
                         payload_kg: float | list = 0.0, payload_radius_m: float = 0.03,
                         inertia_perturbation: float = 0.0, light_jitter: float = 0.1,
                         armature_kg_m2: float = ARM_ARMATURE_KG_M2, series_elastic: bool = False,
                         cable: bool = False) -> Scene:
    """The 4-DoF arm on its fixed torso with the head camera (``models/arm4/scene.xml``).

    ``payload_kg``: a sphere of this mass held in the hand (a [low, high] pair draws it uniformly).
    ``inertia_perturbation``: relative standard deviation of multiplicative noise on each link's mass
    and inertia (the simulated arm then differs from the nominal CAD values the analytic model uses).
    ``light_jitter``: relative random change of light intensity and direction.
    ``armature_kg_m2``: reflected rotor inertia on each arm joint (keeps explicit Euler stable).
    ``series_elastic``: motors drive the links through spring-dampers; encoders read the motor side
    (``info["encoder_joints"]`` names the joints they read).
    ``cable``: a passive cable crossing the F/T sensor (pose- and velocity-dependent load).
    """
    spec = load_spec(model_path("arm4", "scene.xml"))
    _exact_acceleration_integrator(spec)
    home = _take_home_key(spec)
    for joint in ARM_JOINTS:
        spec.joint(joint).armature = armature_kg_m2
    set_actuator_mode(spec, actuator_mode)
    info: dict[str, Any] = {"joints": list(ARM_JOINTS), "actuator_mode": actuator_mode,
                            "series_elastic": series_elastic, "cable": cable,
                            "encoder_joints": list(ARM_JOINTS)}
    if series_elastic:
        info["encoder_joints"] = add_series_elastic_transmissions(spec, rotor_armature_kg_m2=armature_kg_m2)
        if actuator_mode == "velocity":
            set_actuator_mode(spec, "velocity", joints=info["encoder_joints"])
    if cable:
        add_cable(spec, home_qpos=np.array([home[0][j] for j in ARM_JOINTS]))
    if isinstance(payload_kg, (list, tuple)):
        payload_kg = float(rng.uniform(payload_kg[0], payload_kg[1]))
    info["payload_kg"] = float(payload_kg)
    if inertia_perturbation > 0:
        scales = {}
        for body in spec.bodies:
            if body.name in ("world", "") or body.mass <= 0:
                continue
            s = float(np.exp(rng.normal(0.0, inertia_perturbation)))
            body.mass = body.mass * s
            body.inertia = np.asarray(body.inertia) * s
            body.fullinertia = np.asarray(body.fullinertia) * s
            scales[body.name] = s
        info["inertia_scale"] = scales
    if payload_kg > 0:
        hand = spec.site("hand")
        forearm = spec.body("forearm")
        payload = forearm.add_body(name="payload", pos=np.asarray(hand.pos, dtype=float))
        # a solid sphere: I = 2/5 m r^2 about its centre
        inertia = 0.4 * payload_kg * payload_radius_m**2
        payload.mass = payload_kg
        payload.inertia = np.array([inertia, inertia, inertia])
        payload.ipos = np.zeros(3)
        payload.explicitinertial = True
        payload.add_geom(name="payload_geom", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[payload_radius_m, 0, 0],
                         rgba=[0.9, 0.5, 0.1, 1.0], contype=0, conaffinity=0, mass=0)
    if light_jitter > 0:
        for light in spec.lights:
            light.diffuse = np.clip(np.asarray(light.diffuse) * (1 + light_jitter * rng.uniform(-1, 1)), 0, 1)
            direction = np.asarray(light.dir, dtype=float) + light_jitter * rng.normal(size=3)
            light.dir = direction / np.linalg.norm(direction)
    model = _restore_home_key(spec, *home, motor_joints=info["encoder_joints"] if series_elastic else ())
    streams = {k: v for k, v in ARM_STREAMS.items()}
    return Scene("identify", spec, model, info, streams=streams)


def arm_streams(overrides: list[str] | tuple = (), disabled: tuple = ()) -> dict[str, StreamSpec]:
    """The arm's default streams with ``STREAM.FIELD=VALUE`` overrides and some streams turned off."""
    return select_streams(ARM_STREAMS, overrides, disabled)


#: the former name of :func:`build_arm_scene` (the scene was registered as ``identify``), kept for one release
build_identify_scene = build_arm_scene
