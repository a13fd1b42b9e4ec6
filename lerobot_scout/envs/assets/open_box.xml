<!-- Open Box: a closed box whose lid has one of two hidden mechanisms that look identical: a hinge along the
     lid's rear edge (lift the front to open) or a rail along +y (push sideways to open). The lid body carries
     both joints; envs/open_box.py activates the equality constraint that locks the other one per instance.
     The lid has a "Γ" tab at its front: a plate sticking out over the front face with a flange hanging down at
     its +y end. The hand's finger starts under the plate, just left of the flange, so pushing up lifts the lid
     and pushing towards +y pushes the lid sideways; the wrong push stalls against the locked joint (the hand's
     actuators have a force limit).
     Collision bits: the lid never collides with the box (the joints define the mechanism); the finger collides
     with everything. -->
<mujoco model="open_box">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" cone="elliptic" integrator="implicitfast"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <quality shadowsize="1024"/>
  </visual>
  <default>
    <geom solref="0.004 1" solimp="0.95 0.99 0.001" friction="0.3 0.005 0.0001"/>
    <default class="lid">
      <geom contype="2" conaffinity="2" rgba="0.55 0.35 0.2 1" density="600"/>
    </default>
    <default class="box">
      <geom contype="1" conaffinity="1" rgba="0.45 0.5 0.6 1"/>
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
    <light pos="0.1 -0.6 1.5" dir="-0.1 0.4 -1" diffuse="0.8 0.8 0.8"/>
    <geom name="table" type="plane" size="0.8 0.8 0.05" material="table" contype="1" conaffinity="3"/>
    <camera name="cloud" pos="-0.55 -0.45 0.5" xyaxes="0.633 -0.774 0 0.414 0.339 0.845" fovy="45"/>
    <camera name="view" pos="-0.6 -0.5 0.45" xyaxes="0.668 -0.745 0 0.319 0.286 0.903" fovy="45"/>

    <!-- Everything the hand interacts with hangs from `scene`, which the env shifts per instance (box, lid and hand
         move together; the cameras stay put). -->
    <body name="scene">
      <!-- The box: open-topped, 24 x 20 x 10 cm outside, 1 cm walls (front face at x = -0.12). -->
      <body name="box" pos="0 0 0.05">
        <geom name="box_bottom" class="box" type="box" size="0.12 0.1 0.005" pos="0 0 -0.045"/>
        <geom name="box_front" class="box" type="box" size="0.005 0.1 0.05" pos="-0.115 0 0"/>
        <geom name="box_back" class="box" type="box" size="0.005 0.1 0.05" pos="0.115 0 0"/>
        <geom name="box_left" class="box" type="box" size="0.11 0.005 0.05" pos="0 -0.095 0"/>
        <geom name="box_right" class="box" type="box" size="0.11 0.005 0.05" pos="0 0.095 0"/>
      </body>
      <!-- The lid's frame sits on the hinge axis (rear bottom edge of the lid). -->
      <body name="lid" pos="0.12 0 0.1">
        <joint name="lid_hinge" type="hinge" axis="0 1 0" range="0 2.0" damping="0.02"/>
        <joint name="lid_slide" type="slide" axis="0 1 0" range="0 0.18" damping="0.5"/>
        <geom name="lid" class="lid" type="box" size="0.12 0.1 0.006" pos="-0.12 0 0.006"/>
        <geom name="tab" class="lid" type="box" size="0.02 0.04 0.006" pos="-0.26 0 0.006"/>
        <geom name="flange" class="lid" type="box" size="0.02 0.005 0.0125" pos="-0.26 0.035 -0.0125"/>
      </body>
      <!-- The hand: a finger on three slide joints with force-limited position servos (start = body pos). -->
      <body name="hand" pos="-0.14 0.014 0.084" gravcomp="1">
        <joint name="hand_x" class="hand" axis="1 0 0"/>
        <joint name="hand_y" class="hand" axis="0 1 0"/>
        <joint name="hand_z" class="hand" axis="0 0 1"/>
        <site name="fingertip" type="sphere" size="0.0135" group="2" rgba="0 0 0 0"/>
        <geom name="finger" type="sphere" size="0.012" mass="0.3" contype="3" conaffinity="3" group="2"
              rgba="0.25 0.25 0.3 1"/>
        <geom name="hand_arm" type="cylinder" fromto="0 0 0.012 -0.05 0 0.3" size="0.008" contype="0"
              conaffinity="0" group="2" mass="0.01" rgba="0.25 0.25 0.3 1"/>
      </body>
    </body>
  </worldbody>
  <equality>
    <joint name="lock_hinge" joint1="lid_hinge" solref="0.004 1"/>
    <joint name="lock_slide" joint1="lid_slide" solref="0.004 1"/>
  </equality>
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
