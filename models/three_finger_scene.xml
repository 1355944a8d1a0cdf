<!--
  A three-finger hand holding a ball of radius 3.5 cm, 1100 kg/m^3 (198 g; the shipped object
  "sphere") in a fingertip tripod grasp.

  Frame: the palm (a disc) is 25 cm above the world origin, the fingers hang along -z; gravity
  is -z. Fingers f1, f2, f3 at azimuths 90, 210, 330 deg, their bases 52.9 mm from the axis.
  Each finger: a proximal phalanx (5 cm) on hinge `f<i>_proximal`, a distal phalanx (4 cm) on
  hinge `f<i>_distal`, both about the finger's local y axis (tangent to the palm's circle),
  closing (tips toward the axis) for increasing q; the equality `couple_f<i>` ties
  distal = proximal. Three motors, position servos `f1`, `f2`, `f3` on the proximal hinges
  (kp 5 N m/rad, kv 0.1 N m s/rad): three independent coupled coordinates, so the controllable
  internal forces span more than a line. One pad per distal phalanx, `f<i>_pad`, a box
  3 x 16 x 24 mm whose inner face is the tactile surface; the phalanges do not collide.

  Keyframe `grasp`: every hinge at 5 deg (0.0873 rad), where each pad's face centre touches the
  ball 10 deg below its equator (the pad face normal through the ball's centre: the positions
  are solved in closed form, see docs/hands-shipped.md); set-points 0.08 rad beyond: 3.6 N per
  pad at rest. Contacts: condim 3, solref 0.005 1, solimp 0.95 0.99 0.001 (as the talon's).
-->
<mujoco model="three_finger_scene">
  <compiler angle="radian"/>
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="10" gravity="0 0 -9.81"/>
  <default>
    <default class="hand">
      <geom type="capsule" size="0.007" contype="0" conaffinity="0" rgba="0.55 0.57 0.6 1"/>
      <joint type="hinge" axis="0 1 0" armature="0.002" damping="0.05" limited="true" range="-0.2 1.6"/>
      <default class="pad">
        <geom type="box" size="0.0015 0.008 0.012" contype="1" conaffinity="1" condim="3"
              friction="0.9 0.005 0.0001" solref="0.005 1" solimp="0.95 0.99 0.001"
              rgba="0.85 0.45 0.15 1"/>
      </default>
    </default>
    <default class="object">
      <geom contype="1" conaffinity="1" condim="3" friction="0.9 0.005 0.0001" solref="0.005 1"
            solimp="0.95 0.99 0.001" rgba="0.3 0.55 0.8 1"/>
    </default>
  </default>
  <worldbody>
    <light pos="0 -0.5 0.8" dir="0 0.5 -0.8"/>
    <body name="palm" pos="0 0 0.25" childclass="hand">
      <geom name="palm" type="cylinder" size="0.06 0.01"/>
      <body name="f1_proximal" pos="0.000000 0.052899 -0.01" quat="0.707106781 0 0 0.707106781">
        <joint name="f1_proximal"/>
        <inertial pos="0 0 -0.025" mass="0.05" diaginertia="1.2e-5 1.2e-5 2e-6"/>
        <geom name="f1_proximal_link" fromto="0 0 0 0 0 -0.05"/>
        <body name="f1_distal" pos="0 0 -0.05">
          <joint name="f1_distal"/>
          <inertial pos="0 0 -0.02" mass="0.03" diaginertia="5e-6 5e-6 1e-6"/>
          <geom name="f1_distal_link" fromto="0 0 0 0 0 -0.04"/>
          <geom name="f1_pad" class="pad" pos="-0.0075 0 -0.03"/>
        </body>
      </body>
      <body name="f2_proximal" pos="-0.045812 -0.026449 -0.01" quat="-0.258819045 0 0 0.965925826">
        <joint name="f2_proximal"/>
        <inertial pos="0 0 -0.025" mass="0.05" diaginertia="1.2e-5 1.2e-5 2e-6"/>
        <geom name="f2_proximal_link" fromto="0 0 0 0 0 -0.05"/>
        <body name="f2_distal" pos="0 0 -0.05">
          <joint name="f2_distal"/>
          <inertial pos="0 0 -0.02" mass="0.03" diaginertia="5e-6 5e-6 1e-6"/>
          <geom name="f2_distal_link" fromto="0 0 0 0 0 -0.04"/>
          <geom name="f2_pad" class="pad" pos="-0.0075 0 -0.03"/>
        </body>
      </body>
      <body name="f3_proximal" pos="0.045812 -0.026449 -0.01" quat="-0.965925826 0 0 0.258819045">
        <joint name="f3_proximal"/>
        <inertial pos="0 0 -0.025" mass="0.05" diaginertia="1.2e-5 1.2e-5 2e-6"/>
        <geom name="f3_proximal_link" fromto="0 0 0 0 0 -0.05"/>
        <body name="f3_distal" pos="0 0 -0.05">
          <joint name="f3_distal"/>
          <inertial pos="0 0 -0.02" mass="0.03" diaginertia="5e-6 5e-6 1e-6"/>
          <geom name="f3_distal_link" fromto="0 0 0 0 0 -0.04"/>
          <geom name="f3_pad" class="pad" pos="-0.0075 0 -0.03"/>
        </body>
      </body>
    </body>
    <body name="object" pos="0 0 0.1682865523">
      <freejoint name="object"/>
      <geom name="object" class="object" type="sphere" size="0.035" density="1100"/>
    </body>
  </worldbody>
  <equality>
    <joint name="couple_f1" joint1="f1_distal" joint2="f1_proximal" polycoef="0 1 0 0 0"
           solref="0.002 1" solimp="0.99 0.999 0.001"/>
    <joint name="couple_f2" joint1="f2_distal" joint2="f2_proximal" polycoef="0 1 0 0 0"
           solref="0.002 1" solimp="0.99 0.999 0.001"/>
    <joint name="couple_f3" joint1="f3_distal" joint2="f3_proximal" polycoef="0 1 0 0 0"
           solref="0.002 1" solimp="0.99 0.999 0.001"/>
  </equality>
  <actuator>
    <position name="f1" joint="f1_proximal" kp="5" kv="0.1" ctrlrange="-0.2 1.6"/>
    <position name="f2" joint="f2_proximal" kp="5" kv="0.1" ctrlrange="-0.2 1.6"/>
    <position name="f3" joint="f3_proximal" kp="5" kv="0.1" ctrlrange="-0.2 1.6"/>
  </actuator>
  <keyframe>
    <key name="grasp" qpos="0.0872664626 0.0872664626 0.0872664626 0.0872664626 0.0872664626 0.0872664626 0 0 0.1682865523 1 0 0 0" ctrl="0.1672664626 0.1672664626 0.1672664626"/>
  </keyframe>
</mujoco>
