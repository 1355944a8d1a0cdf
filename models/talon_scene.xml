<!--
  The paper's experiment: the Instrumented Talon holding a 1 kg parallelepiped block.
  World frame = the paper's hand frame; gravity along +x (see models/README.md).
-->
<mujoco model="talon_scene">
  <compiler angle="radian"/>
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="10"
          gravity="9.81 0 0"/>

  <include file="talon.xml"/>

  <default>
    <default class="block">
      <geom type="box" contype="1" conaffinity="1" condim="3" friction="0.78 0.005 0.0001"
            solref="0.005 1" solimp="0.95 0.99 0.001" rgba="0.3 0.55 0.8 1"/>
    </default>
  </default>

  <worldbody>
    <!-- 10.4 x 1.7 x 12 cm, 1 kg; its four long (z) edges rest on the six pads. -->
    <body name="block" pos="0 0.0805 0">
      <freejoint name="block"/>
      <geom name="block" class="block" size="0.052 0.0085 0.06" mass="1"/>
    </body>
  </worldbody>

  <keyframe>
    <!-- The paper's grasp: q1 = 35 deg, q2 = -35 deg, block edges on the pads, no load yet;
         grip set-point 2.5 deg beyond contact (the squeeze). -->
    <key name="grasp"
         qpos="0.6108652382 -0.6108652382 -0.6108652382 0 0.0805 0 1 0 0 0"
         ctrl="0.6545"/>
  </keyframe>
</mujoco>
