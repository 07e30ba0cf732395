#!/usr/bin/env python3
"""Writes examples/config/quadruped.urdf: the paper's quadruped (quadruped.ini)
as a URDF whose legs carry mass, the trunk's inertia chosen so that the whole
robot has the paper's. Usage: tools/make_quadruped_urdf.py"""
import os
import numpy as np
legs=[('FL',0.3,1),('FR',0.3,-1),('RL',-0.3,1),('RR',-0.3,-1)]
l1=l2=0.22
def rod(m,L,r=0.02):
    ixx=m*(3*r*r+L*L)/12; izz=m*r*r/2
    return np.diag([ixx,ixx,izz])
parts=[]
hipm, thm, shm, ftm = 1.0, 0.02, 0.005, 0.001
for n,x,s in legs:
    parts.append((hipm,np.array([x,s*0.075,0.0]),np.diag([2e-4,2e-4,2e-4])))
    parts.append((thm,np.array([x,s*0.1,-0.11]),rod(thm,l1)))
    parts.append((shm,np.array([x,s*0.1,-0.22-0.11]),rod(shm,l2,0.015)))
    parts.append((ftm,np.array([x,s*0.1,-0.44]),np.eye(3)*3e-7))
M=19.0
mt=M-sum(p[0] for p in parts)
zt=-sum(p[0]*p[1][2] for p in parts)/mt
target=np.diag([0.09,0.60,0.67])
I=np.zeros((3,3))
for m,c,i in parts:
    I+=i+m*(c@c*np.eye(3)-np.outer(c,c))
ct=np.array([0,0,zt])
It=target-I-mt*(ct@ct*np.eye(3)-np.outer(ct,ct))
d=np.diag(It); assert d[0]+d[1]>=d[2] and d[0]+d[2]>=d[1] and d[1]+d[2]>=d[0] and min(d)>0
fmt=lambda v:'%.15g'%v
out=[]
out.append('''<?xml version="1.0"?>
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
  </link>'''%(fmt(zt),fmt(mt),fmt(It[0,0]),fmt(It[1,1]),fmt(It[2,2])))
for n,x,s in legs:
    out.append('''  <joint name="{n}_hip_joint" type="revolute">
    <origin xyz="{x} {y0} 0"/>
    <parent link="trunk"/>
    <child link="{n}_hip"/>
    <axis xyz="1 0 0"/>
    <limit effort="40" lower="-0.8" upper="0.8" velocity="20"/>
  </joint>
  <link name="{n}_hip">
    <inertial><mass value="{hm}"/><inertia ixx="2e-4" ixy="0" ixz="0" iyy="2e-4" iyz="0" izz="2e-4"/></inertial>
  </link>
  <joint name="{n}_thigh_joint" type="revolute">
    <origin xyz="0 {dy} 0"/>
    <parent link="{n}_hip"/>
    <child link="{n}_thigh"/>
    <axis xyz="0 1 0"/>
    <limit effort="40" lower="-1.6" upper="1.6" velocity="20"/>
  </joint>
  <link name="{n}_thigh">
    <inertial>
      <origin xyz="0 0 -0.11"/>
      <mass value="{thm}"/>
      <inertia ixx="{tx}" ixy="0" ixz="0" iyy="{tx}" iyz="0" izz="{tz}"/>
    </inertial>
  </link>
  <joint name="{n}_knee_joint" type="revolute">
    <origin xyz="0 0 -0.22"/>
    <parent link="{n}_thigh"/>
    <child link="{n}_shank"/>
    <axis xyz="0 1 0"/>
    <limit effort="40" lower="0" upper="2.6" velocity="20"/>
  </joint>
  <link name="{n}_shank">
    <inertial>
      <origin xyz="0 0 -0.11"/>
      <mass value="{shm}"/>
      <inertia ixx="{sx}" ixy="0" ixz="0" iyy="{sx}" iyz="0" izz="{sz}"/>
    </inertial>
  </link>
  <joint name="{n}_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.22"/>
    <parent link="{n}_shank"/>
    <child link="{n}_foot"/>
  </joint>
  <link name="{n}_foot">
    <inertial><mass value="{fm}"/><inertia ixx="3e-7" ixy="0" ixz="0" iyy="3e-7" iyz="0" izz="3e-7"/></inertial>
    <collision><geometry><sphere radius="0.02"/></geometry></collision>
  </link>'''.format(n=n,x=fmt(x),y0=fmt(s*0.075),dy=fmt(s*0.025),tx=fmt(rod(thm,l1)[0,0]),tz=fmt(rod(thm,l1)[2,2]),sx=fmt(rod(shm,l2,0.015)[0,0]),sz=fmt(rod(shm,l2,0.015)[2,2]),hm=fmt(hipm),thm=fmt(thm),shm=fmt(shm),fm=fmt(ftm)))
out.append('</robot>\n')
open(os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'examples', 'config', 'quadruped.urdf'), 'w').write('\n'.join(out))
