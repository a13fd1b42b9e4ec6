<!-- Slide Brick: a suction hand slides a brick along +x over a table and lets it go; the brick then slides
     freely until the (hidden) brick-table friction stops it. envs/slide_brick.py sets the friction and the
     brick's start position per instance (in place).
     Friction: the table geom has priority 1, so a brick-table contact uses the table's friction (the hidden
     value, written into `table` per instance) and not the max of the two geoms. The hand never collides; it
     holds the brick through the `suction` weld while carrying it. -->
<mujoco model="slide_brick">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" cone="elliptic" integrator="implicitfast"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <quality shadowsize="1024"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.55 0.5 0.45" rgb2="0.5 0.45 0.4" width="256" height="256"/>
    <material name="table" texture="grid" texrepeat="10 10"/>
  </asset>
  <worldbody>
    <light pos="0.3 -0.5 1.5" dir="-0.1 0.4 -1" diffuse="0.8 0.8 0.8"/>
    <geom name="table" type="plane" size="1 0.5 0.05" pos="0.3 0 0" material="table" priority="1"
          friction="0.5 0.005 0.0001"/>
    <!-- Target zone: a green stripe across the table (visual only); success = brick centre at rest inside it. -->
    <geom name="target_zone" type="box" size="0.02 0.25 0.0005" pos="0.45 0 0.0005" contype="0" conaffinity="0"
          rgba="0.2 0.75 0.3 1"/>
    <camera name="cloud" pos="0.42 -0.55 0.65" xyaxes="1.000 -0.000 0.000 0.000 0.763 0.646" fovy="55"/>
    <camera name="view" pos="0.75 -0.55 0.35" xyaxes="0.774 0.633 0 -0.280 0.342 0.897" fovy="50"/>

    <body name="brick" pos="0 0 0.025">
      <freejoint name="brick"/>
      <geom name="brick" type="box" size="0.06 0.04 0.025" mass="0.3" friction="0.05 0.005 0.0001"
            rgba="0.7 0.25 0.15 1"/>
    </body>
    <!-- The hand: a kinematic (mocap) suction tool touching the brick's back face. -->
    <body name="hand" mocap="true" pos="-0.07 0 0.025">
      <geom name="hand" type="box" size="0.01 0.045 0.025" contype="0" conaffinity="0" group="2"
            rgba="0.25 0.25 0.3 1"/>
      <geom name="hand_arm" type="cylinder" fromto="-0.01 0 0.01 -0.06 0 0.25" size="0.008" contype="0"
            conaffinity="0" group="2" rgba="0.25 0.25 0.3 1"/>
    </body>
  </worldbody>
  <equality>
    <weld name="suction" body1="hand" body2="brick" solref="0.01 1"/>
  </equality>
</mujoco>
