"""The unit of every ``*_steps`` figure: ``mujoco.mj_step`` of the settled soft-contact talon scene,
timed in samples beside the figures (see :mod:`talon.bench`)."""

from __future__ import annotations

import statistics
import time
from pathlib import Path
from typing import Any

from .config import REPO, TALON_SETTLE

MJSTEP_SCENE = REPO / "models" / "talon_scene.xml"
"""The scene whose ``mj_step`` is the unit of every ``*_steps`` figure: today's talon scene with
MuJoCo's soft contacts (``models/talon_scene.xml`` at commit e7741d6). When the default scene
changes, this must keep pointing at that soft-contact scene (the ``soft`` model), so that the unit
stays the same; its SHA-256 is in the report (``mj_step.scene_sha256``)."""

MJSTEP_KEYFRAME = "grasp"
"""Keyframe the unit's scene starts from (the grasp pose and its grip set-point)."""

MJSTEP_PER_SAMPLE = 200
"""``mj_step`` calls per timing sample of the unit [-]."""


class MjStepClock:
    """``mujoco.mj_step`` of the unit's scene (:data:`MJSTEP_SCENE`), settled, ready to be timed.

    The scene is loaded with MuJoCo directly (not through :class:`talon.sim.TalonSim`, whose step
    also reads sensors), put in its ``grasp`` keyframe and stepped for ``TALON_SETTLE`` so that
    the block rests in the claw; :meth:`sample` then times blocks of plain ``mj_step`` calls.
    """

    def __init__(self, scene: Path = MJSTEP_SCENE) -> None:
        import hashlib

        import mujoco

        self.scene = Path(scene)
        self.model = mujoco.MjModel.from_xml_path(str(self.scene))
        self.data = mujoco.MjData(self.model)
        key = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_KEY, MJSTEP_KEYFRAME)
        if key >= 0:
            mujoco.mj_resetDataKeyframe(self.model, self.data, key)
        for _ in range(int(round(TALON_SETTLE / self.model.opt.timestep))):
            mujoco.mj_step(self.model, self.data)
        self.sha256 = hashlib.sha256(self.scene.read_bytes()).hexdigest()
        self.samples: list[float] = []  # per-call times [µs]

    def sample(self, count: int, per_sample: int = MJSTEP_PER_SAMPLE) -> list[float]:
        """``count`` samples of ``per_sample`` calls each; per-call times [µs] (also kept)."""
        out = step_samples(self.model, self.data, count, per_sample)
        self.samples += out
        return out

    def summary(self, start: list[float], end: list[float]) -> dict[str, Any]:
        """The unit's figures: the pooled median and the medians of the two batches [µs]."""
        pooled = start + end
        return {
            "median_us": statistics.median(pooled),
            "min_us": min(pooled),
            "max_us": max(pooled),
            "median_start_us": statistics.median(start),
            "median_end_us": statistics.median(end) if end else None,
            "samples": len(pooled),
            "steps_per_sample": MJSTEP_PER_SAMPLE,
            "scene": str(self.scene.relative_to(REPO) if self.scene.is_relative_to(REPO) else self.scene),
            "scene_sha256": self.sha256,
            "timestep_s": float(self.model.opt.timestep),
            "contacts_at_end": int(self.data.ncon),
        }


def step_samples(model: Any, data: Any, count: int, per_sample: int) -> list[float]:
    """``count`` samples of ``per_sample`` plain ``mujoco.mj_step`` calls on ``data``; per-call wall
    times [µs]."""
    import mujoco

    mj_step = mujoco.mj_step
    out = []
    for _ in range(count):
        t0 = time.perf_counter_ns()
        for _ in range(per_sample):
            mj_step(model, data)
        out.append((time.perf_counter_ns() - t0) / per_sample / 1e3)
    return out
