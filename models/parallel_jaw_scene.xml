<!--
  A parallel-jaw gripper holding a 5 cm cube of 200 g (the shipped object "box-small").

  Frame: the palm frame is the world frame shifted up by 20 cm; the fingers hang from the palm
  along -z and close along x; gravity is -z (tangential to the pads: friction holds the cube).
  Two fingers on slide joints: `left` (axis +x) and `right` (axis -x), both closing for
  increasing q; the equality `couple_right` ties right = left (one coupled degree of freedom,
  like the talon's fingers); the one motor `grip` is a position servo on `left` (kp 1000 N/m,
  kv 20 N s/m). Each finger carries two pads, hemispherical bumps (spheres of radius 3 mm) one
  above the other, 17 mm apart, whose innermost points touch the cube: `left_pad_upper`,
  `left_pad_lower`, `right_pad_upper`, `right_pad_lower` (the described contacts). Two pads per
  jaw, not one: the snapshot has one point contact per pad, and two contacts cannot immobilise
  the object (rank G = 5: it turns freely about the line through them); four can (rank G = 6).
  Bumps, not flat pads: a bump touches any convex object at one point, the paper's hard-finger
  point contact; a flat pad on a cube's face is a patch of several points that carries moments
  the point-contact model has no term for. At q = 0 the pads' faces are 2 cm
  from the cube's faces; they touch at q = 0.02 m.

  Keyframe `grasp`: q = 0.02 m (the pads on the cube's faces), set-point 0.03 m: the servo's
  kp x 0.01 m = 10 N is shared by the two coupled jaws, 5 N each (2.5 N per pad), against a weight of 1.96 N
  (friction 0.8: 8 N of friction).
  Contacts: condim 3, solref 0.005 1, solimp 0.95 0.99 0.001 on both sides (as the talon's).
-->
<mujoco model="parallel_jaw_scene">
  <compiler angle="radian"/>
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="10" gravity="0 0 -9.81"/>

  <default>
    <default class="hand">
      <geom contype="0" conaffinity="0" rgba="0.55 0.57 0.6 1"/>
      <joint type="slide" armature="0.05" damping="5" limited="true" range="0 0.04"/>
      <default class="pad">
        <geom type="sphere" size="0.003" contype="1" conaffinity="1" condim="3"
              friction="0.8 0.005 0.0001" solref="0.005 1" solimp="0.95 0.99 0.001"
              rgba="0.85 0.45 0.15 1"/>
      </default>
    </default>
    <default class="object">
      <geom contype="1" conaffinity="1" condim="3" friction="0.8 0.005 0.0001" solref="0.005 1"
            solimp="0.95 0.99 0.001" rgba="0.3 0.55 0.8 1"/>
    </default>
  </default>

  <worldbody>
    <light pos="0 -0.5 0.8" dir="0 0.5 -0.8"/>
    <body name="palm" pos="0 0 0.2" childclass="hand">
      <geom name="palm" type="box" size="0.07 0.02 0.01"/>
      <body name="left_finger" pos="-0.0465 0 -0.01">
        <joint name="left" axis="1 0 0"/>
        <inertial pos="0 0 -0.04" mass="0.1" diaginertia="1e-4 1e-4 1e-5"/>
        <geom name="left_link" type="box" pos="-0.004 0 -0.04" size="0.0025 0.015 0.04"/>
        <geom name="left_pad_upper" class="pad" pos="-0.0015 0 -0.0515"/>
        <geom name="left_pad_lower" class="pad" pos="-0.0015 0 -0.0685"/>
      </body>
      <body name="right_finger" pos="0.0465 0 -0.01">
        <joint name="right" axis="-1 0 0"/>
        <inertial pos="0 0 -0.04" mass="0.1" diaginertia="1e-4 1e-4 1e-5"/>
        <geom name="right_link" type="box" pos="0.004 0 -0.04" size="0.0025 0.015 0.04"/>
        <geom name="right_pad_upper" class="pad" pos="0.0015 0 -0.0515"/>
        <geom name="right_pad_lower" class="pad" pos="0.0015 0 -0.0685"/>
      </body>
    </body>

    <!-- The default object: the cube's centre on the pads' centres, 7 cm below the palm. -->
    <body name="object" pos="0 0 0.13">
      <freejoint name="object"/>
      <geom name="object" class="object" type="box" size="0.025 0.025 0.025" mass="0.2"/>
    </body>
  </worldbody>

  <equality>
    <joint name="couple_right" joint1="right" joint2="left" polycoef="0 1 0 0 0"
           solref="0.002 1" solimp="0.99 0.999 0.001"/>
  </equality>

  <actuator>
    <position name="grip" joint="left" kp="1000" kv="20" ctrlrange="0 0.04"/>
  </actuator>

  <keyframe>
    <key name="grasp" qpos="0.02 0.02 0 0 0.13 1 0 0 0" ctrl="0.03"/>
  </keyframe>
</mujoco>
