<!-- Push Bar: a finger pushes a bar lying on the table whose centre of mass is hidden.
     The bar's size, mass distribution and pose are set per instance by envs/push_bar.py (in place).
     Collision bits: table 1, finger 2, bar 2: the finger touches only the bar. -->
<mujoco model="push_bar">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" cone="elliptic" integrator="implicitfast"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <quality shadowsize="1024"/>
  </visual>
  <default>
    <geom solref="0.01 1"/>
  </default>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.55 0.5 0.45" rgb2="0.5 0.45 0.4" width="256" height="256"/>
    <material name="table" texture="grid" texrepeat="8 8"/>
  </asset>
  <worldbody>
    <light pos="0.3 -0.5 1.5" dir="-0.2 0.4 -1" diffuse="0.8 0.8 0.8"/>
    <geom name="table" type="plane" size="1 1 0.05" material="table" contype="1" conaffinity="1" friction="0.5"/>
    <camera name="cloud" pos="0 -0.75 0.75" xyaxes="1 0 0 0 0.71 0.71" fovy="45"/>
    <camera name="view" pos="0.6 -0.8 0.55" xyaxes="0.800 0.600 -0.000 -0.255 0.340 0.905" fovy="55"/>

    <!-- The bar: one visible box lying on the table, moving in the plane (slides x, y and a vertical hinge that
         envs/push_bar.py places at the hidden CoM per instance). Table friction is viscous and proportional to
         the local load, i.e. a drag force at the CoM plus a drag torque about it: the joint dampings, set per
         instance from the bar's mass and inertia. The finger alone touches the bar. -->
    <body name="bar" pos="0 0 0.015" simple="false">
      <joint name="bar_x" type="slide" axis="1 0 0"/>
      <joint name="bar_y" type="slide" axis="0 1 0"/>
      <joint name="bar_yaw" type="hinge" axis="0 0 1"/>
      <geom name="bar" type="box" size="0.3 0.015 0.015" contype="2" conaffinity="2" friction="0.5"
            rgba="0.75 0.45 0.2 1"/>
      <inertial pos="0 0 0" mass="0.4" diaginertia="1e-4 0.01 0.01"/>
    </body>

    <!-- The hand: a mocap target drags a vertical finger through a weld; the finger's lower tip is the
         hand's origin, so the commanded contact point is where the fingertip meets the bar. -->
    <body name="target" mocap="true" pos="0 0 0.4"/>
    <body name="hand" pos="0 0 0.4" gravcomp="1">
      <freejoint name="hand"/>
      <geom name="finger" type="capsule" fromto="0 0 0 0 0 0.08" size="0.01" contype="2" conaffinity="2"
            group="5" friction="0.2" mass="0.2" rgba="0.25 0.25 0.3 1"/>
    </body>
  </worldbody>
  <equality>
    <weld name="drag" body1="target" body2="hand" solref="0.01 1"/>
  </equality>
</mujoco>
