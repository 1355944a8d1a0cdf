<!--
  The MIT "Instrumented Talon" with the paper's lumped contact springs ("lumped" contact model).

  The same hand as talon.xml (palm, thumb, fingers A and B, one motor, the same pivots and pad
  points), except where the compliance lives. The paper lumps the grasp's elasticity in virtual
  springs at the contacts, K_s = diag(k_t, k_t, k_n) per contact, in series with the servo
  stiffness R_q of the one motor; everything else is rigid. Here that is built physically:

  * each tactile pad is a small body (20 g) on three slide joints along its own frame (x and z
    tangent, y the inward normal), each with a spring (stiffness k_t, k_n) and a damper: the
    pad's spring IS the paper's contact spring, so the bridge reports K_s from these joints;
  * the pad is the box of talon.xml (its +y face through the paper's contact point at the grasp
    pose); it touches one of the block's contact spheres (talon_lumped_scene.xml): one MuJoCo
    contact point per pad (a point contact, no moments), its normal the pad's;
  * the contact itself is near-rigid (solref 2 ms, impedance 0.99: K I / R = 1.2e6 N/m, 59
    times the pad spring along the normal) and, with the scene's NoSlip pass, does not creep
    tangentially: static friction as the paper assumes;
  * the fingers are tied to the thumb by joint equalities stiff enough to be rigid against the
    pad springs (impedance 0.9999), the paper's one coupled degree of freedom;
  * the grip servo (kp = 50 N m/rad) is the paper's R_q.

  Frame and claw poses as in talon.xml (see models/README.md): at the paper's joint angles every
  claw frame is aligned with the palm, and each pad body sits at (paper contact point - pivot
  - 1.5 mm * inward normal) with its local y axis along the paper's normal.
-->
<mujoco model="talon_lumped">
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
        <!-- The pad: a thin box 10 x 3 x 12 mm whose local +y face is the tactile surface (as in
             talon.xml); it touches one of the block's contact spheres: one point per pad. The
             contact is near-rigid and, with the scene's NoSlip pass, does not creep; the pad's
             compliance is in the slide springs below. -->
        <geom type="box" size="0.005 0.0015 0.006" contype="1" conaffinity="1" condim="3"
              friction="0.78 0.005 0.0001" solref="0.002 1" solimp="0.99 0.99 0.001"
              rgba="0.85 0.45 0.15 1"/>
        <!-- The paper's contact spring: k = 2e4 N/m along each axis of the pad frame (k_t = k_n,
             the paper's homogeneous K = k I), damping 40 N s/m. The armature (30 g along each
             slide, no weight) with the pad's 20 g makes the spring's period 2 pi sqrt(m / k) =
             10 ms, ten time steps: with 20 g alone (6 ms) the pads rattle against the contact.
             A free pad is then damped at 0.63 of critical; on the block the six pads' dampers
             damp its motion on the springs (1 kg on 1.2e5 N/m) at about 0.35 of critical. -->
        <joint type="slide" limited="false" stiffness="20000" damping="40" armature="0.03"/>
        <default class="pad_t1">
          <joint axis="1 0 0"/>
        </default>
        <default class="pad_n">
          <joint axis="0 1 0"/>
        </default>
        <default class="pad_t2">
          <joint axis="0 0 1"/>
        </default>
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
        <body name="thumb_inner_pad" childclass="pad" pos="-0.003232 0.071144 0"
              xyaxes="0.570771 -0.821109 0 0.821109 0.570771 0">
          <inertial pos="0 0 0" mass="0.02" diaginertia="2e-8 2e-8 2e-8"/>
          <joint name="thumb_inner_pad_t1" class="pad_t1"/>
          <joint name="thumb_inner_pad_n" class="pad_n"/>
          <joint name="thumb_inner_pad_t2" class="pad_t2"/>
          <geom name="thumb_inner_pad"/>
        </body>
        <body name="thumb_outer_pad" childclass="pad" pos="-0.003495 0.089121 0"
              xyaxes="-0.080546 -0.996751 0 0.996751 -0.080546 0">
          <inertial pos="0 0 0" mass="0.02" diaginertia="2e-8 2e-8 2e-8"/>
          <joint name="thumb_outer_pad_t1" class="pad_t1"/>
          <joint name="thumb_outer_pad_n" class="pad_n"/>
          <joint name="thumb_outer_pad_t2" class="pad_t2"/>
          <geom name="thumb_outer_pad"/>
        </body>
      </body>

      <!-- Finger A: pivot at (5, 0, 1.6) cm. -->
      <body name="finger_a" pos="0.05 0 0.016" euler="0 0 -0.6108652382">
        <joint name="finger_a" range="-1.4 0"/>
        <inertial pos="0.006 0.05 0" mass="0.1" diaginertia="1.5e-4 2e-5 1.5e-4"/>
        <geom name="finger_a_link" class="claw" fromto="0 0 0 0.0085 0.066 0"/>
        <geom name="finger_a_claw" class="claw" fromto="0.0085 0.066 0 0.0085 0.096 0"/>
        <body name="finger_a_inner_pad" childclass="pad" pos="0.003232 0.071144 0"
              xyaxes="0.570771 0.821109 0 -0.821109 0.570771 0">
          <inertial pos="0 0 0" mass="0.02" diaginertia="2e-8 2e-8 2e-8"/>
          <joint name="finger_a_inner_pad_t1" class="pad_t1"/>
          <joint name="finger_a_inner_pad_n" class="pad_n"/>
          <joint name="finger_a_inner_pad_t2" class="pad_t2"/>
          <geom name="finger_a_inner_pad"/>
        </body>
        <body name="finger_a_outer_pad" childclass="pad" pos="0.003494 0.089136 0"
              xyaxes="-0.090536 0.995893 0 -0.995893 -0.090536 0">
          <inertial pos="0 0 0" mass="0.02" diaginertia="2e-8 2e-8 2e-8"/>
          <joint name="finger_a_outer_pad_t1" class="pad_t1"/>
          <joint name="finger_a_outer_pad_n" class="pad_n"/>
          <joint name="finger_a_outer_pad_t2" class="pad_t2"/>
          <geom name="finger_a_outer_pad"/>
        </body>
      </body>

      <!-- Finger B: pivot at (5, 0, -1.6) cm; the mirror image of finger A in z. -->
      <body name="finger_b" pos="0.05 0 -0.016" euler="0 0 -0.6108652382">
        <joint name="finger_b" range="-1.4 0"/>
        <inertial pos="0.006 0.05 0" mass="0.1" diaginertia="1.5e-4 2e-5 1.5e-4"/>
        <geom name="finger_b_link" class="claw" fromto="0 0 0 0.0085 0.066 0"/>
        <geom name="finger_b_claw" class="claw" fromto="0.0085 0.066 0 0.0085 0.096 0"/>
        <body name="finger_b_inner_pad" childclass="pad" pos="0.003232 0.071144 0"
              xyaxes="0.570771 0.821109 0 -0.821109 0.570771 0">
          <inertial pos="0 0 0" mass="0.02" diaginertia="2e-8 2e-8 2e-8"/>
          <joint name="finger_b_inner_pad_t1" class="pad_t1"/>
          <joint name="finger_b_inner_pad_n" class="pad_n"/>
          <joint name="finger_b_inner_pad_t2" class="pad_t2"/>
          <geom name="finger_b_inner_pad"/>
        </body>
        <body name="finger_b_outer_pad" childclass="pad" pos="0.003494 0.089136 0"
              xyaxes="-0.090536 0.995893 0 -0.995893 -0.090536 0">
          <inertial pos="0 0 0" mass="0.02" diaginertia="2e-8 2e-8 2e-8"/>
          <joint name="finger_b_outer_pad_t1" class="pad_t1"/>
          <joint name="finger_b_outer_pad_n" class="pad_n"/>
          <joint name="finger_b_outer_pad_t2" class="pad_t2"/>
          <geom name="finger_b_outer_pad"/>
        </body>
      </body>
    </body>
  </worldbody>

  <equality>
    <!-- One motor: the fingers mirror the thumb, q_finger = 0 + (-1) * q_thumb; impedance
         0.9999 makes the coupling rigid next to the pad springs (see models/README.md). -->
    <joint name="couple_finger_a" joint1="finger_a" joint2="thumb" polycoef="0 -1 0 0 0"
           solref="0.002 1" solimp="0.9999 0.9999 0.001"/>
    <joint name="couple_finger_b" joint1="finger_b" joint2="thumb" polycoef="0 -1 0 0 0"
           solref="0.002 1" solimp="0.9999 0.9999 0.001"/>
  </equality>

  <actuator>
    <!-- The talon's single motor: a position servo on the thumb joint [rad]; kp is R_q. -->
    <position name="grip" joint="thumb" kp="50" kv="1" ctrlrange="0 1.4"/>
  </actuator>
</mujoco>
