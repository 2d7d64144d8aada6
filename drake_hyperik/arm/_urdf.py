"""URDF of the arm, generated from its D-H description.

Joint 1 is a URDF ``revolute`` joint about the base z axis; every universal
joint is a Drake ``<drake:joint type="universal">`` (a Drake extension: plain
URDF has no universal joint, and Drake's parser refuses ``<joint
type="universal">``).  A Drake ``UniversalJoint`` turns its child frame M
relative to its parent frame F by ``R_FM = Rx(q0) Ry(q1)``.  The D-H pair
(pitch theta_2k, yaw theta_2k+1) is ``Rz(theta_2k) Rx(-90) Rz(theta_2k+1)``,
which equals ``C Rx(theta_2k) Ry(theta_2k+1) C^T Rx(-90)`` with ``C = Ry(-90)``
(C maps x to z and keeps y).  So F is the D-H frame turned by C, and the
plant's positions are exactly the paper's theta_1 ... theta_n, same order,
signs and zero (tested against the D-H model).

Lengths in the URDF are metres.  The frame at the tip of the last link is
``tip``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from drake_hyperik.arm._kinematics import ArmSpec, dh_table

CHAIN_TIP_FRAME = "tip"
_C = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])  # Ry(-90 deg)


def link_name(k: int) -> str:
    """Name of link ``k`` (1-based, as the paper counts)."""
    return f"link{k}"


def joint_names(arm: ArmSpec) -> list[str]:
    """Names of the plant's joints, base to tip (one revolute, then universal)."""
    return ["joint1"] + [f"ujoint{k + 1}" for k in range(arm.modules)]


def urdf_filename(arm: ArmSpec) -> str:
    return f"hyper{arm.num_positions}.urdf"


def _rx(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def _tr(x=0.0, z=0.0):
    T = np.eye(4)
    T[0, 3] = x
    T[2, 3] = z
    return T


def _hom(R, p=(0.0, 0.0, 0.0)):
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def _rpy(R: np.ndarray) -> tuple[float, float, float]:
    """URDF roll-pitch-yaw (R = Rz(y) Ry(p) Rx(r)) of a rotation matrix."""
    pitch = math.asin(max(-1.0, min(1.0, -R[2, 0])))
    if abs(R[2, 0]) < 1 - 1e-12:
        roll = math.atan2(R[2, 1], R[2, 2])
        yaw = math.atan2(R[1, 0], R[0, 0])
    else:  # gimbal lock: put everything in yaw
        roll = 0.0
        yaw = math.atan2(-R[0, 1], R[1, 1])
    return roll, pitch, yaw


def _fmt(x: float) -> str:
    s = f"{x:.17g}"
    return "0" if s in ("-0", "0") or abs(x) < 1e-15 else s


def _origin(T: np.ndarray) -> str:
    xyz = " ".join(_fmt(v) for v in T[:3, 3])
    rpy = " ".join(_fmt(v) for v in _rpy(T[:3, :3]))
    return f'<origin xyz="{xyz}" rpy="{rpy}"/>'


def _dh(a, alpha, d):
    return _tr(z=d) @ _tr(x=a) @ _rx(alpha)


def _link_xml(
    name: str, tip: np.ndarray, radius: float, length: float, joint_ball: bool = False, capsule: bool = False
) -> str:
    """A link whose body frame is at one end and whose cylinder reaches ``tip``.

    A joint has volume: two cylinders meeting at a bent joint would leave the
    outside of the bend uncovered, and an obstacle could pass through it.  So a
    link between two universal joints collides as a ``capsule`` (its cylinder
    and a ball of its radius at each joint centre), and, on an arm with one
    universal joint only, the last link gets a ``joint_ball`` at its origin.
    The base and the tip keep flat ends (the paper's link points end there too).
    One shape per link (a capsule costs Drake's distance queries no more than a
    cylinder), so the joints' volume adds no geometry to check.
    """
    u = tip / np.linalg.norm(tip)
    # Rotation taking z to u (cylinders are along z).
    z = np.array([0.0, 0.0, 1.0])
    v = np.cross(z, u)
    s, c = np.linalg.norm(v), float(z @ u)
    if s < 1e-12:
        R = np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    else:
        vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
        R = np.eye(3) + vx + vx @ vx * ((1 - c) / s**2)
    T = _hom(R, tip / 2)
    mass = 0.01
    ixx = mass * (3 * radius**2 + length**2) / 12
    izz = mass * radius**2 / 2
    geom = f'<geometry><cylinder radius="{_fmt(radius)}" length="{_fmt(length)}"/></geometry>'
    shape = f'<geometry><capsule radius="{_fmt(radius)}" length="{_fmt(length)}"/></geometry>' if capsule else geom
    ball = (
        (
            f'    <collision name="{name}_joint">\n      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
            f'      <geometry><sphere radius="{_fmt(radius)}"/></geometry>\n    </collision>\n'
        )
        if joint_ball
        else ""
    )
    return f"""  <link name="{name}">
    <inertial>
      {_origin(T)}
      <mass value="{mass}"/>
      <inertia ixx="{_fmt(ixx)}" iyy="{_fmt(ixx)}" izz="{_fmt(izz)}" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      {_origin(T)}
      {geom}
      <material name="link"><color rgba="0.85 0.45 0.1 1"/></material>
    </visual>
    <collision>
      {_origin(T)}
      {shape}
    </collision>
{ball}  </link>
"""


def arm_urdf(arm: ArmSpec) -> str:
    """The URDF text of ``arm`` (metres).

    Bodies: ``base`` (welded to the world), ``link1`` ... ``link{m+1}``; joints
    ``joint1`` (revolute, z) and ``ujoint1`` ... ``ujoint{m}`` (universal);
    a fixed frame ``tip`` at the tip of the last link, oriented as the last
    D-H frame.
    """
    a, alpha, d = dh_table(arm)
    n = arm.num_positions
    C = _hom(_C)
    Ct = _hom(_C.T)
    r = arm.link_radius_m
    parts = [
        '<?xml version="1.0"?>\n',
        f"<!-- Generated by drake_hyperik from its D-H description: {arm.modules} universal "
        f"joints, {n} DOF, link lengths (m) {list(arm.link_lengths_m)}. Do not edit. -->\n",
        f'<robot name="hyper{n}" xmlns:drake="http://drake.mit.edu">\n',
        '  <link name="base"/>\n',
        '  <joint name="base_weld" type="fixed">\n'
        '    <parent link="world"/>\n    <child link="base"/>\n'
        '    <origin xyz="0 0 0" rpy="0 0 0"/>\n  </joint>\n',
    ]
    # Link 1: body frame after Rz(theta_1); its tip is the D-H frame 1.
    after = _dh(a[0], alpha[0], d[0])  # link1 frame -> D-H frame 1
    parts.append(_link_xml(link_name(1), after[:3, 3], r, arm.link_lengths_m[0]))
    parts.append(
        '  <joint name="joint1" type="continuous">\n'
        '    <parent link="base"/>\n'
        f'    <child link="{link_name(1)}"/>\n'
        '    <origin xyz="0 0 0" rpy="0 0 0"/>\n'
        '    <axis xyz="0 0 1"/>\n'
        "  </joint>\n"
    )
    parent = link_name(1)
    for k in range(arm.modules):
        i_pitch, i_yaw = 1 + 2 * k, 2 + 2 * k
        X_PF = after @ C  # parent body frame -> joint frame F
        # Child body frame is M; M -> next D-H frame (2k+3 in 1-based D-H numbering).
        after = Ct @ _dh(a[i_pitch], alpha[i_pitch], d[i_pitch]) @ _dh(a[i_yaw], alpha[i_yaw], d[i_yaw])
        child = link_name(k + 2)
        interior = k < arm.modules - 1  # between two universal joints
        parts.append(
            _link_xml(child, after[:3, 3], r, arm.link_lengths_m[k + 1], capsule=interior, joint_ball=arm.modules == 1)
        )
        parts.append(
            f'  <drake:joint name="ujoint{k + 1}" type="universal">\n'
            f'    <parent link="{parent}"/>\n'
            f'    <child link="{child}"/>\n'
            f"    {_origin(X_PF)}\n"
            "  </drake:joint>\n"
        )
        parent = child
    parts.append(
        f'  <frame name="{CHAIN_TIP_FRAME}" link="{parent}" '
        f'xyz="{" ".join(_fmt(v) for v in after[:3, 3])}" '
        f'rpy="{" ".join(_fmt(v) for v in _rpy(after[:3, :3]))}"/>\n'
    )
    parts.append("</robot>\n")
    return "".join(parts)


def write_urdf(arm: ArmSpec, directory: str | Path) -> Path:
    """Write ``arm``'s URDF as ``hyper{n}.urdf`` in ``directory``; returns the path."""
    path = Path(directory) / urdf_filename(arm)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(arm_urdf(arm))
    return path
