<!--
  The paper's experiment with the paper's lumped contact springs (contact model "lumped", the
  default): the Instrumented Talon of talon_lumped.xml holding the 1 kg block.
  World frame = the paper's hand frame; gravity along +x (see models/README.md).

  noslip_iterations: after the main solver, MuJoCo's NoSlip pass recomputes the friction forces
  without the soft-constraint regulariser, so that a contact inside its friction cone does not
  creep (MuJoCo's regularised friction alone has no stick state: a held load slides at a
  steady velocity proportional to it, google-deepmind/mujoco#3328). noslip_tolerance: the pass
  stops once its improvement falls below it; at MuJoCo's default (1e-6) it stops early and the
  grasp still creeps (34 % off the paper's force distribution after 5 s, see the README); at
  1e-12 it runs its 20 iterations and the forces hold. The pads' tangential compliance is then
  the pad springs'.
-->
<mujoco model="talon_lumped_scene">
  <compiler angle="radian"/>
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="10"
          noslip_iterations="20" noslip_tolerance="1e-12" gravity="9.81 0 0"/>

  <include file="talon_lumped.xml"/>

  <default>
    <default class="block">
      <!-- The same friction, solref and solimp as the pads (MuJoCo mixes the two geoms'). -->
      <geom type="sphere" size="0.0015" mass="0" contype="1" conaffinity="1" condim="3"
            friction="0.78 0.005 0.0001" solref="0.002 1" solimp="0.99 0.99 0.001"
            rgba="0.2 0.35 0.6 1"/>
    </default>
  </default>

  <worldbody>
    <!-- 10.4 x 1.7 x 12 cm, 1 kg. The box itself does not collide; the block touches the pads
         through six massless spheres of radius 1.5 mm, one per pad, at its long edges where the
         paper's contacts are: each sphere's surface passes through the paper's contact point,
         its centre 1.5 mm inside along the paper's normal. A sphere on a flat pad is one
         contact point whose normal is the pad's (the hand's tactile surface), whatever the
         sphere's position on it. -->
    <body name="block" pos="0 0.0805 0">
      <freejoint name="block"/>
      <geom name="block" type="box" size="0.052 0.0085 0.06" mass="1" contype="0" conaffinity="0"
            rgba="0.3 0.55 0.8 1"/>
      <geom name="block_contact_1" class="block" pos="-0.050768 -0.007644 0"/>
      <geom name="block_contact_2" class="block" pos="-0.050505 0.008379 0"/>
      <geom name="block_contact_3" class="block" pos="0.050768 -0.007644 0.016"/>
      <geom name="block_contact_4" class="block" pos="0.050506 0.008364 0.016"/>
      <geom name="block_contact_5" class="block" pos="0.050768 -0.007644 -0.016"/>
      <geom name="block_contact_6" class="block" pos="0.050506 0.008364 -0.016"/>
    </body>
  </worldbody>

  <keyframe>
    <!-- The paper's grasp: q1 = 35 deg, q2 = -35 deg, pad springs relaxed, block edges on the
         pads, no load yet; grip set-point 2.5 deg beyond contact (the squeeze). qpos: thumb,
         its two pads' slides (t1 n t2 each), finger A and its pads, finger B and its pads, block. -->
    <key name="grasp"
         qpos="0.6108652382 0 0 0 0 0 0
               -0.6108652382 0 0 0 0 0 0
               -0.6108652382 0 0 0 0 0 0
               0 0.0805 0 1 0 0 0"
         ctrl="0.6545"/>
  </keyframe>
</mujoco>
