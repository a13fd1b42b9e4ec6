<!-- Turn Faucet: a lever handle on a vertical pivot that turns only one way (hidden: counterclockwise or
     clockwise seen from above); envs/turn_faucet.py sets the pivot's joint range per instance (in place), so
     both modes look identical. The lever ends in a slot (two plates) that holds the finger: pushing the finger
     towards -y turns a counterclockwise lever, towards +y a clockwise one; the wrong push stalls against the
     joint limit (the hand's actuators have a force limit).
     Collision bits: faucet body and table 1, handle 2 (so the handle never touches the column), finger 1|2. -->
<mujoco model="turn_faucet">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" cone="elliptic" integrator="implicitfast"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <quality shadowsize="1024"/>
  </visual>
  <default>
    <geom solref="0.004 1" solimp="0.95 0.99 0.001" friction="0.3 0.005 0.0001"/>
    <default class="handle">
      <geom contype="2" conaffinity="2" rgba="0.75 0.75 0.8 1" density="2000"/>
    </default>
    <default class="hand">
      <joint type="slide" damping="5" armature="0.01"/>
      <position kp="2000" kv="50" forcerange="-60 60" ctrlrange="-0.6 0.6"/>
    </default>
  </default>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.55 0.5 0.45" rgb2="0.5 0.45 0.4" width="256" height="256"/>
    <material name="table" texture="grid" texrepeat="8 8"/>
  </asset>
  <worldbody>
    <light pos="0 -0.5 1.5" dir="0 0.4 -1" diffuse="0.8 0.8 0.8"/>
    <geom name="table" type="plane" size="0.8 0.8 0.05" material="table"/>
    <camera name="cloud" pos="-0.36 -0.24 0.38" xyaxes="0.625 -0.781 0 0.401 0.321 0.858" fovy="45"/>
    <camera name="view" pos="-0.4 -0.32 0.36" xyaxes="0.654 -0.756 0.000 0.333 0.288 0.898" fovy="45"/>

    <!-- Everything the hand interacts with hangs from `scene`, which the env shifts per instance (faucet, handle and hand
         move together; the cameras stay put). -->
    <body name="scene">
      <!-- The faucet body: a column with a spout pointing away from the hand. -->
      <body name="faucet" pos="0 0 0">
        <geom name="column" type="cylinder" fromto="0 0 0 0 0 0.14" size="0.025" rgba="0.6 0.6 0.65 1"/>
        <geom name="spout" type="capsule" fromto="0 0 0.11 0.12 0 0.11" size="0.012" rgba="0.6 0.6 0.65 1"/>
        <geom name="nozzle" type="cylinder" fromto="0.12 0 0.11 0.12 0 0.085" size="0.012" rgba="0.6 0.6 0.65 1"/>
      </body>
      <!-- The handle: a cap on the pivot and a lever towards -x ending in a slot of two plates. -->
      <body name="handle" pos="0 0 0.15">
        <joint name="pivot" type="hinge" axis="0 0 1" range="0 1.2" damping="0.05" frictionloss="0.02"
               solreflimit="0.004 1"/>
        <geom name="cap" class="handle" type="cylinder" size="0.022 0.01"/>
        <geom name="lever" class="handle" type="box" size="0.06 0.008 0.006" pos="-0.06 0 0"/>
        <geom name="slot_left" class="handle" type="box" size="0.02 0.002 0.0125" pos="-0.1 0.015 0.0185"/>
        <geom name="slot_right" class="handle" type="box" size="0.02 0.002 0.0125" pos="-0.1 -0.015 0.0185"/>
      </body>
      <!-- The hand: a finger on three slide joints with force-limited position servos (start = body pos). -->
      <body name="hand" pos="-0.1 0 0.169" gravcomp="1">
        <joint name="hand_x" class="hand" axis="1 0 0"/>
        <joint name="hand_y" class="hand" axis="0 1 0"/>
        <joint name="hand_z" class="hand" axis="0 0 1"/>
        <site name="fingertip" type="sphere" size="0.0115" group="2" rgba="0 0 0 0"/>
        <geom name="finger" type="sphere" size="0.01" mass="0.3" contype="3" conaffinity="3" group="2" rgba="0.25 0.25 0.3 1"/>
        <geom name="hand_arm" type="cylinder" fromto="0 0 0.01 -0.05 0 0.3" size="0.007" contype="0"
              conaffinity="0" group="2" mass="0.01" rgba="0.25 0.25 0.3 1"/>
      </body>
    </body>
  </worldbody>
  <sensor>
    <!-- Normal contact force on the finger: the env stops the whole motion when it exceeds a threshold. -->
    <touch name="fingertip" site="fingertip"/>
  </sensor>
  <actuator>
    <position name="hand_x" class="hand" joint="hand_x"/>
    <position name="hand_y" class="hand" joint="hand_y"/>
    <position name="hand_z" class="hand" joint="hand_z"/>
  </actuator>
</mujoco>
