"""Small MuJoCo scenes with a known answer, behind the members of the simulator contract that the
quasi-static protocol uses (a test double: no talon, no robustness engine)."""

from __future__ import annotations

import mujoco
import numpy as np

from talon.contacts import PadContactReader
from talon.errors import GraspLostError

LEFT_DISTANCE = 0.01
"""The block has left the hand when its centre is this far from its pose at construction [m]."""

PADS_XML = """
<mujoco>
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="10" noslip_iterations="20"
          gravity="0 0 0"/>
  <default><geom solref="0.005 1" solimp="0.95 0.99 0.001" condim="3"/></default>
  <worldbody>
    <body name="pad_a" pos="-0.022 0 0">
      <joint name="a" type="slide" axis="1 0 0" stiffness="{k}" springref="{preload}" damping="{c}"/>
      <geom name="pad_a" type="box" size="0.002 0.012 0.012" mass="0.05" friction="{mu} 0.005 0.0001"/>
    </body>
    <body name="pad_b" pos="0.022 0 {pad_b_z}">
      <joint name="b" type="slide" axis="-1 0 0" stiffness="{k}" springref="{preload}" damping="{c}"/>
      <geom name="pad_b" type="box" size="0.002 0.012 {pad_b_half}" mass="0.05" friction="{mu} 0.005 0.0001"/>
    </body>
    {post}
    <body name="block">
      <freejoint/>
      <geom name="block" type="box" size="0.02 0.02 0.02" mass="{mass}" friction="{block_mu} 0.005 0.0001"/>
    </body>
  </worldbody>
</mujoco>
"""

POST_XML = """<geom name="post" type="box" pos="{x} 0 -0.014" size="0.002 0.006 0.004"
      friction="{mu} 0.005 0.0001"/>"""

WALL_XML = """
<mujoco>
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="10" noslip_iterations="20"
          gravity="0 0 -{g}"/>
  <default><geom friction="{mu} 0.005 0.0001" solref="0.005 1" solimp="0.95 0.99 0.001" condim="3"/></default>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <geom name="wall" type="box" pos="{x} 0 0.02" size="0.005 0.1 0.02"/>
    <body name="block" pos="0 0 0.01">
      <freejoint/>
      <geom name="block" type="box" size="0.05 0.05 0.01" mass="{mass}"/>
    </body>
  </worldbody>
</mujoco>
"""


class SceneSim:
    """A block (body ``block``) touched by the named pad geoms, settled for ``settle`` steps: the
    members of the simulator contract that the protocol and its settling use."""

    def __init__(self, xml: str, pads: list[str], settle: int = 500) -> None:
        m = self.model = mujoco.MjModel.from_xml_string(xml)
        d = self.data = mujoco.MjData(m)
        for _ in range(settle):
            mujoco.mj_step(m, d)
        G = mujoco.mjtObj.mjOBJ_GEOM
        self.pad_geoms = [mujoco.mj_name2id(m, G, p) for p in pads]
        block_geom = mujoco.mj_name2id(m, G, "block")
        self.reader = PadContactReader(m, self.pad_geoms, [block_geom])
        self.body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "block")
        self.dt = float(m.opt.timestep)
        self.origin = self.data.xipos[self.body].copy()
        self.spec = mujoco.mjtState.mjSTATE_INTEGRATION
        self._geoms = self.pad_geoms + [block_geom]

    # time and stepping
    def step(self, n: int = 1) -> None:
        for _ in range(n):
            mujoco.mj_step(self.model, self.data)

    def get_state(self) -> np.ndarray:
        state = np.empty(mujoco.mj_stateSize(self.model, self.spec))
        mujoco.mj_getState(self.model, self.data, state, self.spec)
        return state

    def set_state(self, state: np.ndarray) -> None:
        mujoco.mj_setState(self.model, self.data, state, self.spec)
        mujoco.mj_forward(self.model, self.data)

    # load and object
    def set_disturbance(self, w) -> None:
        self.data.xfrc_applied[self.body] = w

    def block_com(self) -> np.ndarray:
        return self.data.xipos[self.body].copy()

    block_position = block_com

    def object_pose_in_palm(self):
        """The block's pose in the world (the world is the "palm")."""
        return self.data.xipos[self.body].copy(), self.data.xquat[self.body].copy()

    def check_grasp(self) -> None:
        drift = float(np.linalg.norm(self.data.xipos[self.body] - self.origin))
        if drift > LEFT_DISTANCE:
            raise GraspLostError("block displacement", f"{drift:.4f} m", f"below {LEFT_DISTANCE} m")

    # contacts and geoms
    def sensed_contact_arrays(self):
        return self.reader.read_arrays(self.data)

    def geometry(self) -> list[dict]:
        return [{"geom_id": g, "pad": i if i < len(self.pad_geoms) else None} for i, g in enumerate(self._geoms)]

    def geom_poses(self):
        ids = self._geoms
        quats = np.empty((len(ids), 4))
        for r, g in enumerate(ids):
            mujoco.mju_mat2Quat(quats[r], self.data.geom_xmat[g])
        return self.data.geom_xpos[ids].copy(), quats

    def sliding_speeds(self, c) -> np.ndarray:
        """The block's tangential speed at each contact point (the pads move along their normals only)."""
        v = np.empty(6)
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_BODY, self.body, v, 0)
        point = v[3:] + np.cross(v[:3], c.position - self.data.xipos[self.body])
        tangential = point - (point * c.normal).sum(axis=1)[:, None] * c.normal
        return np.linalg.norm(tangential, axis=1)


def pads_sim(mu: float = 0.5, k: float = 1000.0, preload: float = 0.005, mass: float = 0.1,
             post_gap: float | None = None, post_mu: float = 0.01) -> SceneSim:  # fmt: skip
    """A block squeezed between two opposed spring pads (slide joints along x, stiffness ``k``
    [N/m] pushed ``preload`` [m] beyond contact), no gravity. With ``post_gap`` [m], pad B covers
    the upper part of the +x face only and a fixed post of friction ``post_mu`` faces the lower
    part that far away (the block's friction is ``post_mu`` too: MuJoCo takes the pair's larger)."""
    c = 2.0 * 0.2 * np.sqrt(k * 0.05)  # a damped pad: damping ratio 0.2
    if post_gap is None:
        post, pad_b_z, pad_b_half, block_mu = "", 0.0, 0.012, mu
    else:
        post = POST_XML.format(x=0.02 + post_gap + 0.002, mu=post_mu)
        pad_b_z, pad_b_half, block_mu = 0.008, 0.008, post_mu
    xml = PADS_XML.format(k=k, preload=preload, c=c, mu=mu, mass=mass, post=post, pad_b_z=pad_b_z,
                          pad_b_half=pad_b_half, block_mu=block_mu)  # fmt: skip
    return SceneSim(xml, ["pad_a", "pad_b"] + ([] if post_gap is None else ["post"]))


def wall_sim(mu: float = 0.5, mass: float = 1.0, gap: float = 0.004, g: float = 9.81) -> SceneSim:
    """A block on a floor (pad 0) with a wall (pad 1) ``gap`` [m] beyond its +x face."""
    return SceneSim(WALL_XML.format(g=g, mu=mu, mass=mass, x=0.05 + gap + 0.005), ["floor", "wall"])
