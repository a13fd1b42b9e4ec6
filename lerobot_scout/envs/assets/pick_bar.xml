<!-- Pick Bar: a two-finger gripper on a compliant wrist lifts a bar whose centre of mass is hidden.
     The bar's size, mass distribution and pose are set per instance by envs/pick_bar.py (in place).
     Collision bits: table 1, gripper 2, bar 1|2, so the gripper never collides with the table. -->
<mujoco model="pick_bar">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" cone="elliptic" impratio="10" integrator="implicitfast"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <quality shadowsize="1024"/>
  </visual>
  <default>
    <geom solref="0.004 1" solimp="0.95 0.99 0.001"/>
    <default class="gripper">
      <geom contype="2" conaffinity="2" group="5" rgba="0.25 0.25 0.3 1"/>
    </default>
  </default>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.55 0.5 0.45" rgb2="0.5 0.45 0.4" width="256" height="256"/>
    <material name="table" texture="grid" texrepeat="8 8"/>
  </asset>
  <worldbody>
    <light pos="0.3 -0.5 1.5" dir="-0.2 0.4 -1" diffuse="0.8 0.8 0.8"/>
    <geom name="table" type="plane" size="1 1 0.05" material="table" contype="1" conaffinity="1" friction="0.8"/>
    <!-- The depth camera stands back far enough that a whole bar of up to 1.0 m (HAVE) stays in view. -->
    <camera name="cloud" pos="0 -1.0 1.0" xyaxes="1 0 0 0 0.707 0.707" fovy="55"/>
    <camera name="view" pos="0.8 -1.05 0.7" xyaxes="0.800 0.600 -0.000 -0.255 0.340 0.905" fovy="55"/>

    <!-- The bar: one visible box; its CoM (ipos), mass and inertia are set per instance. -->
    <body name="bar" pos="0 0 0.02" simple="false">
      <freejoint name="bar"/>
      <geom name="bar" type="box" size="0.3 0.015 0.015" contype="3" conaffinity="3" friction="1 0.1 0.001"
            condim="4" rgba="0.75 0.45 0.2 1"/>
      <inertial pos="0 0 0" mass="0.4" diaginertia="1e-4 0.01 0.01"/>
    </body>

    <!-- The gripper: a mocap target drags the hand through a weld; the fingers hang from a wrist hinge whose
         torsional spring is the grasp compliance (the bar tilts about the grasp point by gravity). -->
    <body name="target" mocap="true" pos="0 0 0.4"/>
    <body name="hand" pos="0 0 0.4" gravcomp="1">
      <freejoint name="hand"/>
      <geom name="palm" class="gripper" type="box" size="0.02 0.06 0.01" pos="0 0 0.06" mass="0.3"/>
      <body name="wrist" gravcomp="1">
        <joint name="wrist" type="hinge" axis="0 1 0" stiffness="12" damping="1.5" armature="0.001"/>
        <geom name="wrist" class="gripper" type="box" size="0.015 0.05 0.008" pos="0 0 0.045" mass="0.05"/>
        <body name="finger_left" pos="0 0.05 0" gravcomp="1">
          <joint name="finger_left" type="slide" axis="0 -1 0" range="0 0.06" damping="5" armature="0.01"/>
          <geom name="finger_left" class="gripper" type="box" size="0.012 0.005 0.025" pos="0 0.005 0.02"
                mass="0.03"/>
          <geom name="pad_left" class="gripper" type="box" size="0.012 0.004 0.01" pos="0 0 0" mass="0.01"
                friction="1.5 0.1 0.001" condim="4" rgba="0.1 0.1 0.1 1"/>
        </body>
        <body name="finger_right" pos="0 -0.05 0" gravcomp="1">
          <joint name="finger_right" type="slide" axis="0 1 0" range="0 0.06" damping="5" armature="0.01"/>
          <geom name="finger_right" class="gripper" type="box" size="0.012 0.005 0.025" pos="0 -0.005 0.02"
                mass="0.03"/>
          <geom name="pad_right" class="gripper" type="box" size="0.012 0.004 0.01" pos="0 0 0" mass="0.01"
                friction="1.5 0.1 0.001" condim="4" rgba="0.1 0.1 0.1 1"/>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <weld name="drag" body1="target" body2="hand" solref="0.01 1"/>
    <joint name="symmetric" joint1="finger_left" joint2="finger_right"/>
  </equality>
  <contact>
    <exclude body1="hand" body2="wrist"/>
    <exclude body1="wrist" body2="finger_left"/>
    <exclude body1="wrist" body2="finger_right"/>
  </contact>
  <actuator>
    <position name="grip" joint="finger_left" kp="1000" ctrlrange="0 0.08" forcerange="-40 40"/>
  </actuator>
</mujoco>
