<!--
  Ambiguous Door template (lerobot_scout.envs.ambiguous_door).

  World frame: the doorway lies in the plane x = 0 (the closed door's front face), the cameras look from +x,
  z is up, the door's lower edge is 0.1 m above the floor. The geometry below is the largest door of the
  instance distribution; `AmbiguousDoorEnv` rewrites it in place for every instance (width, height,
  thickness, hinge side, handle, joint axis sign and range, hinge damping, mass and inertia, door stop), so
  one compiled model and one set of renderers serve all doors.

  Collisions (contype / conaffinity bits): the door (panel, handle) collides with the frame, the door stop and
  the suction tip; the tip collides with the door and the frame, never with the stop; the floor with nothing.
  While the suction holds, the env gives the tip contype = conaffinity = 4: it still collides with the frame
  (conaffinity 5) but no longer with the door it is attached to (the cup is the contact).
  The door stop is a strip of the frame on the side the door does not open to: it is what holds a closed door
  against a push or pull the wrong way (the joint range lets the door go past closed). It is drawn by no camera
  (group 4): a visible stop would give push/pull away.
-->
<mujoco model="ambiguous_door">
  <compiler angle="radian"/>
  <option timestep="0.002" integrator="implicitfast"/>
  <visual>
    <global offwidth="640" offheight="480"/>
  </visual>
  <default>
    <default class="frame">
      <geom type="box" contype="1" conaffinity="5" rgba="0.45 0.45 0.5 1" group="0"/>
    </default>
    <default class="door">
      <!-- Mass and inertia are set per instance by the env, so the geoms themselves carry none. -->
      <geom type="box" contype="1" conaffinity="3" mass="0" rgba="0.62 0.45 0.3 1" group="0"/>
    </default>
    <default class="handle">
      <geom type="box" contype="1" conaffinity="3" mass="0" rgba="0.75 0.75 0.72 1" group="0"/>
    </default>
  </default>
  <worldbody>
    <!-- No shadows: a shadow pass would triple the cost of every point-cloud render. -->
    <light pos="1.5 0.8 2.5" dir="-0.5 -0.3 -1" directional="true" castshadow="false"/>
    <!-- The third size is the rendering grid spacing: a fine grid would dominate the point-cloud render time. -->
    <geom name="floor" type="plane" size="2 2 0.5" contype="0" conaffinity="0" rgba="0.82 0.82 0.78 1"/>

    <geom name="jamb_left" class="frame" pos="-0.02 -0.354 0.6" size="0.03 0.025 0.554"/>
    <geom name="jamb_right" class="frame" pos="-0.02 0.354 0.6" size="0.03 0.025 0.554"/>
    <geom name="head" class="frame" pos="-0.02 0 1.129" size="0.03 0.379 0.025"/>
    <geom name="sill" class="frame" pos="-0.02 0 0.071" size="0.03 0.379 0.025"/>
    <geom name="door_stop" type="box" pos="-0.045 0.29 0.6" size="0.005 0.01 0.5" contype="2" conaffinity="0"
          group="4" rgba="0.45 0.45 0.5 1"/>

    <body name="door" pos="-0.02 -0.3 0.1">
      <inertial pos="0 0.3 0.5" mass="12" diaginertia="1.36 1.0016 0.3616"/>
      <joint name="hinge" type="hinge" axis="0 0 1" range="-0.3 1.9" limited="true"
             damping="10" frictionloss="0.5" armature="0.01"/>
      <geom name="panel" class="door" pos="0 0.3 0.5" size="0.02 0.3 0.5"/>
      <geom name="handle_post_low" class="handle" pos="0.032 0.54 0.45" size="0.012 0.006 0.006"/>
      <geom name="handle_post_high" class="handle" pos="0.032 0.54 0.55" size="0.012 0.006 0.006"/>
      <geom name="handle_bar" class="handle" pos="0.05 0.54 0.5" size="0.008 0.008 0.075"/>
    </body>

    <!-- Floating suction gripper: three slide joints from its parking pose, position servos with a force limit.
         Group 2 so that it never occludes the door in the point-cloud camera (the view camera draws it). -->
    <body name="gripper" pos="1.0 0 1.8" gravcomp="1">
      <joint name="gripper_x" type="slide" axis="1 0 0" damping="5"/>
      <joint name="gripper_y" type="slide" axis="0 1 0" damping="5"/>
      <joint name="gripper_z" type="slide" axis="0 0 1" damping="5"/>
      <geom name="suction_tip" type="sphere" size="0.015" mass="0.3" contype="1" conaffinity="1"
            friction="1 0.01 0.001" rgba="0.2 0.3 0.9 1" group="2"/>
    </body>

    <camera name="cloud" pos="2.0 0 1.3" xyaxes="0 1 0 -0.3464 0 0.9381" fovy="50"/>
    <camera name="view" pos="1.4 0.95 1.25" xyaxes="-0.5615 0.8275 0 -0.3164 -0.2147 0.9240" fovy="50"/>
  </worldbody>
  <equality>
    <!-- Suction: a ball-joint (connect) constraint, inactive until the tip touches the door; the env writes
         the door-frame anchor at the moment of contact. -->
    <connect name="suction" body1="gripper" body2="door" anchor="0 0 0" active="false"/>
  </equality>
  <actuator>
    <position name="gripper_x" joint="gripper_x" kp="2000" kv="80" forcerange="-40 40" forcelimited="true"
              ctrlrange="-3 3" ctrllimited="true"/>
    <position name="gripper_y" joint="gripper_y" kp="2000" kv="80" forcerange="-40 40" forcelimited="true"
              ctrlrange="-3 3" ctrllimited="true"/>
    <position name="gripper_z" joint="gripper_z" kp="2000" kv="80" forcerange="-40 40" forcelimited="true"
              ctrlrange="-3 3" ctrllimited="true"/>
  </actuator>
</mujoco>
