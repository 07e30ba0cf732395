#!/usr/bin/env python3
"""Writes examples/config/quadruped.urdf: the paper's quadruped (quadruped.ini)
as a URDF whose legs carry mass, the trunk's inertia chosen so that the whole
robot has the paper's. Usage: tools/make_quadruped_urdf.py"""
import os

import numpy as np

MASS = 19.0                              # kg, the whole robot (Table I)
INERTIA = np.diag([0.09, 0.60, 0.67])    # kg m^2 about its centre of mass (Table I)
L1 = L2 = 0.22                           # m, thigh and shank
HIPS = [('FL', 0.3, 1), ('FR', 0.3, -1), ('RL', -0.3, 1), ('RR', -0.3, -1)]  # name, x, side
ABAD_Y, THIGH_DY = 0.075, 0.025          # ab/ad joint from the midline; thigh joint outboard of it


def rod(m, length, r):
    """Inertia diagonal of a rod along z about its centre."""
    ixx = m * (3 * r * r + length * length) / 12
    return [ixx, ixx, m * r * r / 2]


# One row per link of a leg, in chain order: the joint above it (name, type,
# origin in the parent link, axis, limits), then its mass, inertia diagonal
# about its centre, the centre's z in the link, and a foot sphere radius.
LEG = [
    ('hip', 'hip_joint', 'revolute', None, '1 0 0', (-0.8, 0.8), 1.0, [2e-4] * 3, 0.0, None),
    ('thigh', 'thigh_joint', 'revolute', (0, THIGH_DY, 0), '0 1 0', (-1.6, 1.6), 0.02, rod(0.02, L1, 0.02), -L1 / 2, None),
    ('shank', 'knee_joint', 'revolute', (0, 0, -L1), '0 1 0', (0, 2.6), 0.005, rod(0.005, L2, 0.015), -L2 / 2, None),
    ('foot', 'foot_fixed', 'fixed', (0, 0, -L2), None, None, 0.001, [3e-7] * 3, 0.0, 0.02),
]


def fmt(v):
    return '%.15g' % v


def xyz(v):
    return ' '.join(fmt(c) for c in v)


def leg_parts(x, side):
    """(mass, centre, inertia) of each link of the leg at hip x on `side`, body frame."""
    at = np.array([x, side * ABAD_Y, 0.0])
    out = []
    for _, _, _, origin, _, _, m, diag, com_z, _ in LEG:
        if origin is not None:
            at = at + np.array([origin[0], side * origin[1], origin[2]])
        out.append((m, at + np.array([0, 0, com_z]), np.diag(diag)))
    return out


parts = [p for _, x, side in HIPS for p in leg_parts(x, side)]
mt = MASS - sum(m for m, _, _ in parts)
zt = -sum(m * c[2] for m, c, _ in parts) / mt  # the trunk's centre: the whole robot's at the hips' height
legs_inertia = sum(i + m * (c @ c * np.eye(3) - np.outer(c, c)) for m, c, i in parts)
ct = np.array([0, 0, zt])
It = INERTIA - legs_inertia - mt * (ct @ ct * np.eye(3) - np.outer(ct, ct))
d = np.diag(It)
assert d[0] + d[1] >= d[2] and d[0] + d[2] >= d[1] and d[1] + d[2] >= d[0] and min(d) > 0, d


def link_xml(name, m, diag, com_z, sphere):
    inertia = 'ixx="%s" ixy="0" ixz="0" iyy="%s" iyz="0" izz="%s"' % (fmt(diag[0]), fmt(diag[1]), fmt(diag[2]))
    if com_z:
        body = ('    <inertial>\n      <origin xyz="0 0 %s"/>\n      <mass value="%s"/>\n      <inertia %s/>\n'
                '    </inertial>\n' % (fmt(com_z), fmt(m), inertia))
    else:
        body = '    <inertial><mass value="%s"/><inertia %s/></inertial>\n' % (fmt(m), inertia)
    if sphere:
        body += '    <collision><geometry><sphere radius="%s"/></geometry></collision>\n' % fmt(sphere)
    return '  <link name="%s">\n%s  </link>' % (name, body)


def joint_xml(name, kind, origin, parent, child, axis, limits):
    s = '  <joint name="%s" type="%s">\n    <origin xyz="%s"/>\n    <parent link="%s"/>\n    <child link="%s"/>\n' % (
        name, kind, xyz(origin), parent, child)
    if axis:
        s += '    <axis xyz="%s"/>\n' % axis
    if limits:
        s += '    <limit effort="40" lower="%s" upper="%s" velocity="20"/>\n' % (fmt(limits[0]), fmt(limits[1]))
    return s + '  </joint>'


out = ['''<?xml version="1.0"?>
<!-- The paper's quadruped as a URDF (our own file): 19 kg in all, whole-body
     inertia diag(0.09, 0.60, 0.67) kg m^2 about the centre of mass, a
     0.6 x 0.2 x 0.1 m trunk, hips (thigh joints) at (+-0.3, +-0.1) m level
     with the centre of mass, 0.22 m links, 0.02 m feet, 40 N m joints: the
     model of quadruped.ini. The hips carry the motors (1 kg each, level with
     the centre of mass); the links are light (0.02 kg thigh, 0.005 kg shank,
     0.001 kg foot: the paper's inertia, ixx + iyy only 0.02 above izz, leaves
     room for little mass below the hips); the ab/adduction axes sit 0.025 m
     inboard of the thigh joints. The trunk's mass, centre and inertia are what
     leaves the whole robot with the paper's numbers
     (tests/legged/test_urdf_import.cpp checks it against quadruped.ini). -->
<robot name="quadruped">
  <link name="trunk">
    <inertial>
      <origin xyz="0 0 %s"/>
      <mass value="%s"/>
      <inertia ixx="%s" ixy="0" ixz="0" iyy="%s" iyz="0" izz="%s"/>
    </inertial>
    <collision>
      <geometry><box size="0.6 0.2 0.1"/></geometry>
    </collision>
  </link>''' % (fmt(zt), fmt(mt), fmt(It[0, 0]), fmt(It[1, 1]), fmt(It[2, 2]))]
for n, x, side in HIPS:
    parent = 'trunk'
    for link, joint, kind, origin, axis, limits, m, diag, com_z, sphere in LEG:
        o = (x, side * ABAD_Y, 0) if origin is None else (origin[0], side * origin[1], origin[2])
        out.append(joint_xml('%s_%s' % (n, joint), kind, o, parent, '%s_%s' % (n, link), axis, limits))
        out.append(link_xml('%s_%s' % (n, link), m, diag, com_z, sphere))
        parent = '%s_%s' % (n, link)
out.append('</robot>\n')
path = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'examples', 'config', 'quadruped.urdf')
with open(path, 'w') as f:
    f.write('\n'.join(out))
