<!--
  The scene for the Kinova Jaco three-finger hand that dm_control ships
  (package:dm_control/third_party/kinova/jaco_hand.xml, not copied here): options, the mount
  the hand is attached to, an object (a 5 cm cube of 200 g: the shipped "box-small"), the three
  finger motors and a grasp keyframe.

  This file does not compile alone: talon.attach.attach_hand(scene, hand, frame="hand_mount",
  prefix="jaco/") attaches the hand's body `hand` (and its meshes, materials and contact
  excludes) to the frame `hand_mount`, its names prefixed by `jaco/`; the actuators and the
  keyframe below refer to the hand's prefixed joints. See docs/hands-shipped.md.

  Frame: the mount is 40 cm above the world origin, turned 180 deg about x so that the fingers
  point down (-z); gravity is -z. The Jaco's own frame (`jaco/hand`) is the palm frame.
  Motors: position servos `finger_1..3` on the hand's one hinge per finger (the distal phalanx
  is rigid on the proximal one), kp 5 N m/rad, within the joints' range [0.15, 1.35] rad.
-->
<mujoco model="jaco_scene">
  <compiler angle="radian"/>
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="10" gravity="0 0 -9.81"/>

  <default>
    <default class="object">
      <!-- priority 1: the contacts take the object's friction, solref and solimp (the talon's). -->
      <geom contype="1" conaffinity="1" condim="3" priority="1" friction="0.8 0.005 0.0001"
            solref="0.005 1" solimp="0.95 0.99 0.001" rgba="0.3 0.55 0.8 1"/>
    </default>
  </default>

  <worldbody>
    <light pos="0 -0.6 0.9" dir="0 0.6 -0.9"/>
    <body name="mount" pos="0 0 0.4" quat="0 1 0 0">
      <frame name="hand_mount"/>
    </body>
    <body name="object" pos="0 0 0.215">
      <freejoint name="object"/>
      <geom name="object" class="object" type="box" size="0.025 0.025 0.025" mass="0.2"/>
    </body>
  </worldbody>

  <actuator>
    <position name="finger_1" joint="jaco/finger_1" kp="2" kv="0.1" ctrlrange="0.15 1.35"/>
    <position name="finger_2" joint="jaco/finger_2" kp="2" kv="0.1" ctrlrange="0.15 1.35"/>
    <position name="finger_3" joint="jaco/finger_3" kp="2" kv="0.1" ctrlrange="0.15 1.35"/>
  </actuator>

  <keyframe>
    <!-- The hand closed on the cube: set-points at the range's end (1.35 rad), fingers stalled on
         it; the state after closing for 4 s without gravity (from 0.15 rad at 1 rad/s) and
         holding it for 2 s with gravity: finger 1's knuckle and the three fingertips touch. -->
    <key name="grasp"
         qpos="0.8781355289 1.007582779 1.023440449
               0.004264815668 0.0001422318399 0.213764987 0.9996134178 -0.0007256327944 0.02634910394 0.008843823908"
         ctrl="1.35 1.35 1.35"/>
  </keyframe>
</mujoco>
