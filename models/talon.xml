<!--
  The MIT "Instrumented Talon": a palm, a thumb and two fingers, one motor.

  Included by talon_scene.xml (which sets the simulation options, adds the block and the
  keyframes). See models/README.md for the names, frames and numbers.

  Frame: the MuJoCo world frame IS the paper's hand frame: the finger plane is xy, the fingers
  point along +y, the thumb is on the -x side, fingers A and B on the +x side at z = +/-1.6 cm.
  (The scene points gravity along +x, as in the paper's table.)

  Each claw body is drawn in the paper's grasp pose: its reference orientation (body euler) is
  the claw opened by 35 deg, and its hinge turns it back, so that at the paper's joint angles
  (thumb q1 = +35 deg, fingers q2 = -35 deg) every claw frame is aligned with the palm frame and
  the pad coordinates below are simply (paper contact point - pivot - 1.5 mm * inward normal).
  All hinge axes are -z: the thumb closes for increasing q, the fingers for decreasing q; the
  equality constraints in talon_scene.xml tie the fingers to the thumb, q_finger = -q_thumb.
-->
<mujoco model="talon">
  <compiler angle="radian"/>

  <default>
    <default class="talon">
      <!-- Structural geoms are visual only: the block touches the hand only through the pads. -->
      <geom contype="0" conaffinity="0" rgba="0.55 0.57 0.6 1"/>
      <joint type="hinge" axis="0 0 -1" armature="0.005" damping="0.5" limited="true"/>
      <default class="claw">
        <geom type="capsule" size="0.0035" rgba="0.35 0.37 0.42 1"/>
      </default>
      <default class="pad">
        <!-- Thin box pads: 10 mm along the claw, 3 mm thick, 12 mm wide (z); the +y face of the
             box is the tactile face, its local y axis the inward normal. -->
        <geom type="box" size="0.005 0.0015 0.006" contype="1" conaffinity="1" condim="3"
              friction="0.78 0.005 0.0001" solref="0.005 1" solimp="0.95 0.99 0.001"
              rgba="0.85 0.45 0.15 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="palm" childclass="talon">
      <geom name="palm" type="box" pos="0 -0.012 0" size="0.075 0.01 0.03"/>
      <geom name="thumb_knuckle" type="cylinder" pos="-0.05 0 0" size="0.006 0.008"/>
      <geom name="finger_a_knuckle" type="cylinder" pos="0.05 0 0.016" size="0.006 0.005"/>
      <geom name="finger_b_knuckle" type="cylinder" pos="0.05 0 -0.016" size="0.006 0.005"/>

      <!-- Thumb: pivot at (-5, 0, 0) cm. -->
      <body name="thumb" pos="-0.05 0 0" euler="0 0 0.6108652382">
        <joint name="thumb" range="0 1.4"/>
        <inertial pos="-0.006 0.05 0" mass="0.1" diaginertia="1.5e-4 2e-5 1.5e-4"/>
        <geom name="thumb_link" class="claw" fromto="0 0 0 -0.0085 0.066 0"/>
        <geom name="thumb_claw" class="claw" fromto="-0.0085 0.066 0 -0.0085 0.096 0"/>
        <geom name="thumb_inner_pad" class="pad" pos="-0.003232 0.071144 0"
              xyaxes="0.570771 -0.821109 0 0.821109 0.570771 0"/>
        <geom name="thumb_outer_pad" class="pad" pos="-0.003495 0.089121 0"
              xyaxes="-0.080546 -0.996751 0 0.996751 -0.080546 0"/>
      </body>

      <!-- Finger A: pivot at (5, 0, 1.6) cm. -->
      <body name="finger_a" pos="0.05 0 0.016" euler="0 0 -0.6108652382">
        <joint name="finger_a" range="-1.4 0"/>
        <inertial pos="0.006 0.05 0" mass="0.1" diaginertia="1.5e-4 2e-5 1.5e-4"/>
        <geom name="finger_a_link" class="claw" fromto="0 0 0 0.0085 0.066 0"/>
        <geom name="finger_a_claw" class="claw" fromto="0.0085 0.066 0 0.0085 0.096 0"/>
        <geom name="finger_a_inner_pad" class="pad" pos="0.003232 0.071144 0"
              xyaxes="0.570771 0.821109 0 -0.821109 0.570771 0"/>
        <geom name="finger_a_outer_pad" class="pad" pos="0.003494 0.089136 0"
              xyaxes="-0.090536 0.995893 0 -0.995893 -0.090536 0"/>
      </body>

      <!-- Finger B: pivot at (5, 0, -1.6) cm; the mirror image of finger A in z. -->
      <body name="finger_b" pos="0.05 0 -0.016" euler="0 0 -0.6108652382">
        <joint name="finger_b" range="-1.4 0"/>
        <inertial pos="0.006 0.05 0" mass="0.1" diaginertia="1.5e-4 2e-5 1.5e-4"/>
        <geom name="finger_b_link" class="claw" fromto="0 0 0 0.0085 0.066 0"/>
        <geom name="finger_b_claw" class="claw" fromto="0.0085 0.066 0 0.0085 0.096 0"/>
        <geom name="finger_b_inner_pad" class="pad" pos="0.003232 0.071144 0"
              xyaxes="0.570771 0.821109 0 -0.821109 0.570771 0"/>
        <geom name="finger_b_outer_pad" class="pad" pos="0.003494 0.089136 0"
              xyaxes="-0.090536 0.995893 0 -0.995893 -0.090536 0"/>
      </body>
    </body>
  </worldbody>

  <equality>
    <!-- One motor: the fingers mirror the thumb, q_finger = 0 + (-1) * q_thumb. -->
    <joint name="couple_finger_a" joint1="finger_a" joint2="thumb" polycoef="0 -1 0 0 0"
           solref="0.002 1" solimp="0.99 0.999 0.001"/>
    <joint name="couple_finger_b" joint1="finger_b" joint2="thumb" polycoef="0 -1 0 0 0"
           solref="0.002 1" solimp="0.99 0.999 0.001"/>
  </equality>

  <actuator>
    <!-- The talon's single motor: a position servo on the thumb joint [rad]. -->
    <position name="grip" joint="thumb" kp="50" kv="1" ctrlrange="0 1.4"/>
  </actuator>
</mujoco>
