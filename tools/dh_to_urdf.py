#!/usr/bin/python3
"""Write config/mtm.urdf, mtml.urdf, psm.urdf and psm2.urdf from the dVRK DH tables (reference.md §3).

The DH tables are the source of truth; URDF is how palpate's robot-model library (urdfdom →
KDL) reads them. Standard DH (MTM):  X_{i-1,i} = Rz(q_i + θ0_i) · Tz(d_i) · Tx(a_i) · Rx(α_i).
Modified DH (PSM):                  X_{i-1,i} = Rx(α_i) · Tx(a_i) · Rz(θ0_i + q_i) · Tz(d_i)
(prismatic joints: Tz(d0_i + q_i)). A URDF joint is `origin` then motion about its axis, so
a standard-DH row's fixed part Tz·Tx·Rx moves into the next joint's origin, and a modified-
DH row's Rx·Tx·Rz(θ0)·Tz(d0) is its own joint's origin.

Inertial parameters are plausible, not identified: link masses follow Wang et al. 2019 where
the table gives them, and centres of mass are placed so that the residual gravity torques of
the counterweighted MTM are of the size reference.md §3 reports (`--report` prints them).

usage: tools/dh_to_urdf.py [--report]
"""
import math
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PI = math.pi

# name, alpha, a, d, theta0, lower, upper, effort limit (N·m)
MTM_DH = [
    ("outer_yaw", PI / 2, 0.0, 0.0, -PI / 2, -1.13446, 0.698132, 1.86),
    ("shoulder_pitch", 0.0, 0.2794, 0.0, -PI / 2, -0.31416, 1.13446, 3.22),
    ("elbow_pitch", -PI / 2, 0.3645, 0.0, PI / 2, -0.872665, 0.610865, 1.96),
    ("wrist_platform", PI / 2, 0.0, 0.1506, 0.0, -1.6580, 3.5779, 0.309),
    ("wrist_pitch", -PI / 2, 0.0, 0.0, 0.0, -1.6580, 3.2288, 0.0968),
    ("wrist_yaw", PI / 2, 0.0, 0.0, -PI / 2, -0.785398, 0.785398, 0.0968),
    ("wrist_roll", 0.0, 0.0, 0.0, PI / 2, -8.37758, 7.85398, 0.0229),
]
# per link (frame i of standard DH): mass kg, centre of mass in frame i (m), principal inertia (kg·m²)
MTM_INERTIA = [
    (7.921, (0.0, -0.02, 0.0), (0.08, 0.08, 0.08)),
    (10.984, (-0.2794 - 0.042, 0.0, 0.0), (0.02, 0.12, 0.12)),
    (0.996, (-0.3645 - 0.118, 0.0, 0.0), (0.002, 0.03, 0.03)),
    (0.208, (0.0, -0.03, 0.0), (0.0004, 0.0004, 0.0004)),
    (0.066, (0.0, 0.0, 0.012), (0.00005, 0.00005, 0.00005)),
    (0.050, (0.0, 0.008, 0.0), (0.00003, 0.00003, 0.00003)),
    (0.020, (0.0, 0.0, 0.01), (0.00001, 0.00001, 0.00001)),
]

# name, type, alpha, a, d0, theta0, lower, upper, effort limit
PSM_DH = [
    ("yaw", "revolute", PI / 2, 0.0, 0.0, PI / 2, -1.588, 1.588, 10.0),
    ("pitch", "revolute", -PI / 2, 0.0, 0.0, -PI / 2, -0.925, 0.925, 10.0),
    ("insertion", "prismatic", PI / 2, 0.0, -0.4318, 0.0, 0.0, 0.24, 20.0),
    ("outer_roll", "revolute", 0.0, 0.0, 0.4162, 0.0, -4.538, 4.538, 1.0),
    ("outer_wrist_pitch", "revolute", -PI / 2, 0.0, 0.0, -PI / 2, -1.396, 1.396, 1.0),
    ("outer_wrist_yaw", "revolute", -PI / 2, 0.0091, 0.0, -PI / 2, -1.396, 1.396, 1.0),
]
PSM_INERTIA = [
    (1.5, (0.0, 0.0, 0.0), (0.02, 0.02, 0.02)),
    (1.0, (0.0, 0.0, 0.0), (0.01, 0.01, 0.01)),
    (0.4, (0.0, 0.0, 0.1), (0.003, 0.003, 0.0002)),
    (0.05, (0.0, 0.0, -0.1), (0.0005, 0.0005, 0.00002)),
    (0.01, (0.0, 0.0, 0.0), (0.000002, 0.000002, 0.000002)),
    (0.01, (0.0, 0.0, 0.0), (0.000002, 0.000002, 0.000002)),
]
PSM_TOOL = np.array([[0, -1, 0, 0], [0, 0, 1, 0], [-1, 0, 0, 0], [0, 0, 0, 1]], dtype=float)


def rot_x(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]])


def rot_z(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])


def trans(x, y, z):
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def rpy(R):
    """URDF rpy: R = Rz(yaw)·Ry(pitch)·Rx(roll)."""
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if abs(math.cos(pitch)) < 1e-9:
        roll = 0.0
        yaw = math.atan2(-R[0, 1], R[1, 1])
    else:
        roll = math.atan2(R[2, 1], R[2, 2])
        yaw = math.atan2(R[1, 0], R[0, 0])
    return roll, pitch, yaw


def fmt(v):
    return " ".join("%.12g" % (0.0 if abs(x) < 1e-15 else x) for x in v)


def origin(T):
    return '<origin xyz="%s" rpy="%s"/>' % (fmt(T[:3, 3]), fmt(rpy(T[:3, :3])))


def link(name, inertial):
    if inertial is None:
        return '  <link name="%s"/>' % name
    m, c, I = inertial
    return ('  <link name="%s">\n    <inertial>\n      <origin xyz="%s" rpy="0 0 0"/>\n'
            '      <mass value="%.12g"/>\n      <inertia ixx="%.12g" ixy="0" ixz="0" iyy="%.12g" iyz="0" izz="%.12g"/>\n'
            '    </inertial>\n  </link>' % (name, fmt(c), m, I[0], I[1], I[2]))


def joint(name, jtype, parent, child, T, lower=None, upper=None, effort=None):
    s = '  <joint name="%s" type="%s">\n    <parent link="%s"/>\n    <child link="%s"/>\n    %s\n' % (
        name, jtype, parent, child, origin(T))
    if jtype != "fixed":
        s += '    <axis xyz="0 0 1"/>\n    <limit lower="%.12g" upper="%.12g" effort="%.12g" velocity="10"/>\n' % (
            lower, upper, effort)
    return s + "  </joint>"


def mirrored_limits(i, lo, hi):
    """MTML's range of joint i (0-based): joints 1 and 4 mirror MTMR's (reference.md §3)."""
    return (-hi, -lo) if i in (0, 3) else (lo, hi)


def mtm_urdf(arm="MTMR"):
    """The MTM; arm MTML has the same DH table with joints 1 and 4's ranges mirrored, and the
    same plausible inertial parameters (its gravity parameters are identified from its own
    plant like MTMR's, config/mtml_gravity.yaml)."""
    note = "" if arm == "MTMR" else ", joints 1 and 4's ranges mirrored for the left arm"
    out = ['<?xml version="1.0"?>', '<!-- Generated by tools/dh_to_urdf.py from the dVRK MTM standard-DH table '
           '(reference.md section 3%s). Do not edit. -->' % note, '<robot name="%s">' % arm, link(arm + "_base", None)]
    fixed = np.eye(4)  # the previous row's Tz·Tx·Rx
    parent = arm + "_base"
    for i, (name, alpha, a, d, th0, lo, hi, eff) in enumerate(MTM_DH):
        if arm == "MTML":
            lo, hi = mirrored_limits(i, lo, hi)
        child = "%s_link%d" % (arm, i + 1)
        out.append(link(child, None))  # placeholder, inertial attached to the DH frame below
        out.append(joint(name, "revolute", parent, child, fixed @ rot_z(th0), lo, hi, eff))
        # The DH frame i is this joint's frame followed by Tz(d)·Tx(a)·Rx(α): a fixed joint.
        dh = "%s_frame%d" % (arm, i + 1)
        out.append(link(dh, MTM_INERTIA[i]))
        out.append(joint(name + "_dh", "fixed", child, dh, trans(0, 0, d) @ trans(a, 0, 0) @ rot_x(alpha)))
        fixed = np.eye(4)
        parent = dh
    out.append(link(arm + "_tool", None))
    out.append(joint("tool", "fixed", parent, arm + "_tool", np.eye(4)))
    out.append("</robot>")
    return "\n".join(out) + "\n"


def psm_urdf(arm="PSM1"):
    """The PSM; every PSM has the same table (only its link names carry the arm)."""
    out = ['<?xml version="1.0"?>', '<!-- Generated by tools/dh_to_urdf.py from the dVRK PSM modified-DH table '
           '(reference.md section 3, large needle driver). Do not edit. -->', '<robot name="%s">' % arm,
           link(arm + "_base", None)]
    parent = arm + "_base"
    for i, (name, jtype, alpha, a, d0, th0, lo, hi, eff) in enumerate(PSM_DH):
        child = "%s_link%d" % (arm, i + 1)
        out.append(link(child, PSM_INERTIA[i]))
        T = rot_x(alpha) @ trans(a, 0, 0) @ rot_z(th0) @ trans(0, 0, d0)
        out.append(joint(name, jtype, parent, child, T, lo, hi, eff))
        parent = child
    out.append(link(arm + "_tool_tip", None))
    out.append(joint("tool_tip", "fixed", parent, arm + "_tool_tip", PSM_TOOL))
    out.append("</robot>")
    return "\n".join(out) + "\n"


def mtm_gravity(q):
    """Gravity torque of the MTM model, from potential energy: τ_j = Σ_i ∂(m_i g·p_ci)/∂q_j."""
    g = np.array([0, 0, -9.81])
    frames = [np.eye(4)]
    for i, (_, alpha, a, d, th0, *_rest) in enumerate(MTM_DH):
        frames.append(frames[-1] @ rot_z(q[i] + th0) @ trans(0, 0, d) @ trans(a, 0, 0) @ rot_x(alpha))
    tau = np.zeros(7)
    for j in range(7):
        z = frames[j][:3, 2]
        o = frames[j][:3, 3]
        for i in range(j, 7):
            m, c, _ = MTM_INERTIA[i]
            pc = frames[i + 1][:3, :3] @ np.array(c) + frames[i + 1][:3, 3]
            tau[j] += -m * g @ np.cross(z, pc - o)
    return tau


def report():
    rng = np.random.default_rng(1)
    lo = np.array([r[5] for r in MTM_DH])
    hi = np.array([r[6] for r in MTM_DH])
    taus = np.array([mtm_gravity(lo + rng.random(7) * (hi - lo)) for _ in range(2000)])
    print("MTM residual gravity torque over 2000 random configurations (N·m):")
    for j, (name, *_r) in enumerate(MTM_DH):
        print("  %-16s max |τ| %.3f   median |τ| %.3f" % (name, np.abs(taus[:, j]).max(), np.median(np.abs(taus[:, j]))))


def main():
    if "--report" in sys.argv:
        report()
        return
    for name, text in (("mtm.urdf", mtm_urdf()), ("mtml.urdf", mtm_urdf("MTML")), ("psm.urdf", psm_urdf()),
                       ("psm2.urdf", psm_urdf("PSM2"))):
        with open(os.path.join(ROOT, "config", name), "w") as f:
            f.write(text)


if __name__ == "__main__":
    main()
