<!--
  A four-finger hand (index, middle, ring and an opposing thumb; 16 hinges, 4 motors) holding a
  can (radius 3 cm, 12 cm long, 300 g: the shipped object "cylinder") in a power grasp: the
  three phalanges of every finger and the palm touch it (13 contacts).

  Frame: the palm is 30 cm above the world origin, its tactile face down (-z); gravity is -z.
  The can lies under the palm, its axis along y. The fingers' bases are on the palm's +x side
  at y = -4, 0, +4 cm, the thumb's on the -x side at y = +2 cm; every finger closes (curls
  around the can) for increasing q.
  Each finger: hinge `<f>_abduction` (axis x: sideways) and `<f>_mcp` (axis y) on the proximal
  phalanx, `<f>_pip` on the middle, `<f>_dip` on the distal phalanx (axis y); phalanges are
  capsules of radius 7 mm, 42.7 mm long, and are the contact geoms (with the palm's pad
  `palm_pad`, a capsule of radius 3 mm along x whose lowest line is the palm's face: it crosses
  the can's axis, so it touches the can at one point, as the phalanges do; a flat pad along the
  can would touch it along a line, two contact points carrying moments the point-contact model
  has no term for): describe them by bodies, `bodies = ["palm", "index_proximal", ...]`.
  Coupling: `<f>_pip_coupled` and `<f>_dip_coupled` tie pip = dip = mcp; `<f>_abduction_fixed`
  ties abduction = 0 x mcp (the abduction is held at 0: a zero column of the coupling). One
  position servo per finger on its mcp (`index`, `middle`, `ring`, `thumb`; kp 2 N m/rad,
  kv 0.05 N m s/rad): 16 joints, 4 coupled coordinates.

  Keyframe `grasp`: every flexion hinge at 60 deg, where the phalanges are the sides of a regular
  hexagon circumscribing the can's section grown by the capsules' radius (each phalanx tangent to
  the can at its middle, exactly); set-points 0.1 rad beyond. Settled (1 s): 13 contacts,
  0.26-3.8 N each. Contacts: condim 3, solref 0.005 1, solimp 0.95 0.99 0.001 (as the talon's).
  The numbers: vertex distance from the can's axis = phalanx length = 2 (R + r) tan 30 deg
  = 42.72 mm (R = 3 cm, r = 7 mm), the can's axis 37 mm under the palm's frame, the finger bases
  at the hexagon's vertices at 60 deg (fingers) and -60 deg (thumb) from the palm normal; see
  docs/hands-shipped.md.
-->
<mujoco model="four_finger_scene">
  <compiler angle="radian"/>
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="10" gravity="0 0 -9.81"/>

  <default>
    <default class="hand">
      <geom contype="0" conaffinity="0" rgba="0.55 0.57 0.6 1"/>
      <joint type="hinge" axis="0 1 0" armature="0.001" damping="0.02" limited="true" range="-0.3 1.6"/>
      <equality solref="0.002 1" solimp="0.99 0.999 0.001"/>
      <default class="phalanx">
        <geom type="capsule" size="0.007" contype="1" conaffinity="1" condim="3"
              friction="0.7 0.005 0.0001" solref="0.005 1" solimp="0.95 0.99 0.001"
              rgba="0.85 0.45 0.15 1"/>
      </default>
      <default class="coupling">
        <equality solref="0.002 1" solimp="0.99 0.999 0.001"/>
      </default>
    </default>
    <default class="object">
      <geom contype="1" conaffinity="1" condim="3" friction="0.7 0.005 0.0001" solref="0.005 1"
            solimp="0.95 0.99 0.001" rgba="0.3 0.55 0.8 1"/>
    </default>
  </default>

  <worldbody>
    <light pos="0 -0.6 0.9" dir="0 0.6 -0.9"/>
    <body name="palm" pos="0 0 0.3" childclass="hand">
      <geom name="palm_plate" type="box" pos="0 0 0.004" size="0.055 0.06 0.01"/>
      <geom name="palm_pad" class="phalanx" size="0.003" fromto="-0.02 0 -0.004 0.02 0 -0.004"/>
      <body name="index_proximal" pos="0.037 -0.04 -0.01563804004" quat="0.8660254038 0 -0.5 0">
        <joint name="index_abduction" axis="1 0 0" range="-0.3 0.3"/>
        <joint name="index_mcp"/>
        <inertial pos="0 0 -0.02136195996" mass="0.04" diaginertia="8e-6 8e-6 1e-6"/>
        <geom name="index_proximal" class="phalanx" fromto="0 0 0 0 0 -0.04272391992"/>
        <body name="index_middle" pos="0 0 -0.04272391992">
          <joint name="index_pip"/>
          <inertial pos="0 0 -0.02136195996" mass="0.03" diaginertia="6e-6 6e-6 8e-7"/>
          <geom name="index_middle" class="phalanx" fromto="0 0 0 0 0 -0.04272391992"/>
          <body name="index_distal" pos="0 0 -0.04272391992">
            <joint name="index_dip"/>
            <inertial pos="0 0 -0.02136195996" mass="0.02" diaginertia="4e-6 4e-6 5e-7"/>
            <geom name="index_distal" class="phalanx" fromto="0 0 0 0 0 -0.04272391992"/>
          </body>
        </body>
      </body>
      <body name="middle_proximal" pos="0.037 0 -0.01563804004" quat="0.8660254038 0 -0.5 0">
        <joint name="middle_abduction" axis="1 0 0" range="-0.3 0.3"/>
        <joint name="middle_mcp"/>
        <inertial pos="0 0 -0.02136195996" mass="0.04" diaginertia="8e-6 8e-6 1e-6"/>
        <geom name="middle_proximal" class="phalanx" fromto="0 0 0 0 0 -0.04272391992"/>
        <body name="middle_middle" pos="0 0 -0.04272391992">
          <joint name="middle_pip"/>
          <inertial pos="0 0 -0.02136195996" mass="0.03" diaginertia="6e-6 6e-6 8e-7"/>
          <geom name="middle_middle" class="phalanx" fromto="0 0 0 0 0 -0.04272391992"/>
          <body name="middle_distal" pos="0 0 -0.04272391992">
            <joint name="middle_dip"/>
            <inertial pos="0 0 -0.02136195996" mass="0.02" diaginertia="4e-6 4e-6 5e-7"/>
            <geom name="middle_distal" class="phalanx" fromto="0 0 0 0 0 -0.04272391992"/>
          </body>
        </body>
      </body>
      <body name="ring_proximal" pos="0.037 0.04 -0.01563804004" quat="0.8660254038 0 -0.5 0">
        <joint name="ring_abduction" axis="1 0 0" range="-0.3 0.3"/>
        <joint name="ring_mcp"/>
        <inertial pos="0 0 -0.02136195996" mass="0.04" diaginertia="8e-6 8e-6 1e-6"/>
        <geom name="ring_proximal" class="phalanx" fromto="0 0 0 0 0 -0.04272391992"/>
        <body name="ring_middle" pos="0 0 -0.04272391992">
          <joint name="ring_pip"/>
          <inertial pos="0 0 -0.02136195996" mass="0.03" diaginertia="6e-6 6e-6 8e-7"/>
          <geom name="ring_middle" class="phalanx" fromto="0 0 0 0 0 -0.04272391992"/>
          <body name="ring_distal" pos="0 0 -0.04272391992">
            <joint name="ring_dip"/>
            <inertial pos="0 0 -0.02136195996" mass="0.02" diaginertia="4e-6 4e-6 5e-7"/>
            <geom name="ring_distal" class="phalanx" fromto="0 0 0 0 0 -0.04272391992"/>
          </body>
        </body>
      </body>
      <body name="thumb_proximal" pos="-0.037 0.02 -0.01563804004" quat="0 0.5 0 0.8660254038">
        <joint name="thumb_abduction" axis="1 0 0" range="-0.3 0.3"/>
        <joint name="thumb_mcp"/>
        <inertial pos="0 0 -0.02136195996" mass="0.04" diaginertia="8e-6 8e-6 1e-6"/>
        <geom name="thumb_proximal" class="phalanx" fromto="0 0 0 0 0 -0.04272391992"/>
        <body name="thumb_middle" pos="0 0 -0.04272391992">
          <joint name="thumb_pip"/>
          <inertial pos="0 0 -0.02136195996" mass="0.03" diaginertia="6e-6 6e-6 8e-7"/>
          <geom name="thumb_middle" class="phalanx" fromto="0 0 0 0 0 -0.04272391992"/>
          <body name="thumb_distal" pos="0 0 -0.04272391992">
            <joint name="thumb_dip"/>
            <inertial pos="0 0 -0.02136195996" mass="0.02" diaginertia="4e-6 4e-6 5e-7"/>
            <geom name="thumb_distal" class="phalanx" fromto="0 0 0 0 0 -0.04272391992"/>
          </body>
        </body>
      </body>
    </body>

    <body name="object" pos="0 0 0.263" quat="0.7071067812 0.7071067812 0 0">
      <freejoint name="object"/>
      <geom name="object" class="object" type="cylinder" size="0.03 0.06" mass="0.3"/>
    </body>
  </worldbody>

  <equality>
    <joint name="index_abduction_fixed" joint1="index_abduction" joint2="index_mcp" polycoef="0 0 0 0 0" class="coupling"/>
    <joint name="index_pip_coupled" joint1="index_pip" joint2="index_mcp" polycoef="0 1 0 0 0" class="coupling"/>
    <joint name="index_dip_coupled" joint1="index_dip" joint2="index_mcp" polycoef="0 1 0 0 0" class="coupling"/>
    <joint name="middle_abduction_fixed" joint1="middle_abduction" joint2="middle_mcp" polycoef="0 0 0 0 0" class="coupling"/>
    <joint name="middle_pip_coupled" joint1="middle_pip" joint2="middle_mcp" polycoef="0 1 0 0 0" class="coupling"/>
    <joint name="middle_dip_coupled" joint1="middle_dip" joint2="middle_mcp" polycoef="0 1 0 0 0" class="coupling"/>
    <joint name="ring_abduction_fixed" joint1="ring_abduction" joint2="ring_mcp" polycoef="0 0 0 0 0" class="coupling"/>
    <joint name="ring_pip_coupled" joint1="ring_pip" joint2="ring_mcp" polycoef="0 1 0 0 0" class="coupling"/>
    <joint name="ring_dip_coupled" joint1="ring_dip" joint2="ring_mcp" polycoef="0 1 0 0 0" class="coupling"/>
    <joint name="thumb_abduction_fixed" joint1="thumb_abduction" joint2="thumb_mcp" polycoef="0 0 0 0 0" class="coupling"/>
    <joint name="thumb_pip_coupled" joint1="thumb_pip" joint2="thumb_mcp" polycoef="0 1 0 0 0" class="coupling"/>
    <joint name="thumb_dip_coupled" joint1="thumb_dip" joint2="thumb_mcp" polycoef="0 1 0 0 0" class="coupling"/>
  </equality>

  <actuator>
    <position name="index" joint="index_mcp" kp="2" kv="0.05" ctrlrange="-0.3 1.6"/>
    <position name="middle" joint="middle_mcp" kp="2" kv="0.05" ctrlrange="-0.3 1.6"/>
    <position name="ring" joint="ring_mcp" kp="2" kv="0.05" ctrlrange="-0.3 1.6"/>
    <position name="thumb" joint="thumb_mcp" kp="2" kv="0.05" ctrlrange="-0.3 1.6"/>
  </actuator>

  <keyframe>
    <key name="grasp" qpos="0 1.047197551 1.047197551 1.047197551 0 1.047197551 1.047197551 1.047197551 0 1.047197551 1.047197551 1.047197551 0 1.047197551 1.047197551 1.047197551 0 0 0.263 0.7071067812 0.7071067812 0 0"
         ctrl="1.147197551 1.147197551 1.147197551 1.147197551"/>
  </keyframe>
</mujoco>
