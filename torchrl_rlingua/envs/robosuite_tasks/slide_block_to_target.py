"""slide_block_to_target: push a block along the table onto a target patch.

Scene: a free block (5 cm cube, 0.3 kg; its friction 0.4 overrides the table's and the fingers' 1.0
through a higher contact priority, so it slides instead of wedging) and a flat, non-colliding green target patch
(8 x 8 cm). Each episode the block is placed uniformly in x in [-0.15, 0.08] m, y in [-0.18, 0.18] m
(table frame), yaw in [-45, 45] deg, and the target 15-22 cm away from it in a random direction (kept
inside x in [-0.22, 0.16], y in [-0.28, 0.28]).

Observed objects: ``block`` (body) and ``target`` (the patch body).

Success: the block's centre is within 3 cm (horizontal distance) of the target's centre and the block
rests on the table (centre less than 4 cm above it, i.e. it was slid or put down, not held above).
Horizon: 100 steps.
"""
from __future__ import annotations

import math

import numpy as np

from . import _mjcf as X
from ._math import yaw_quat_wxyz
from .base import TABLE_TOP_Z, RLBenchLikeTask

BLOCK_HALF = 0.025
SUCCESS_RADIUS = 0.03


class SlideBlockToTarget(RLBenchLikeTask):
    task_name = "slide_block_to_target"
    horizon_default = 100
    observed_objects = (("block", "body", "block"), ("target", "body", "slide_target"))

    def _fixture_xml(self):
        block = X.body("block", [X.freejoint("block_joint"),
                                 X.box("block_g", (BLOCK_HALF,) * 3, rgba=(0.8, 0.2, 0.2, 1), mass=0.3,
                                       friction=(0.4, 0.005, 0.0001), extra='priority="1"')],
                       pos=(0, 0, TABLE_TOP_Z + BLOCK_HALF))
        target = X.body("slide_target", [X.box("slide_target_g", (0.04, 0.04, 0.0005), (0, 0, 0.0005),
                                               rgba=(0.1, 0.8, 0.2, 1), col=X.VISUAL)],
                        pos=(0.1, 0.1, TABLE_TOP_Z))
        return [block, target]

    def _task_references(self):
        self._block_id = self.body_id("block")
        self._target_id = self.body_id("slide_target")

    def _sample_task(self):
        for _ in range(200):
            b = np.array([self.rng.uniform(-0.15, 0.08), self.rng.uniform(-0.18, 0.18)])
            ang = self.rng.uniform(-math.pi, math.pi)
            t = b + self.rng.uniform(0.15, 0.22) * np.array([math.cos(ang), math.sin(ang)])
            if -0.22 <= t[0] <= 0.16 and -0.28 <= t[1] <= 0.28:
                break
        self.set_free_pose("block_joint", (b[0], b[1], TABLE_TOP_Z + BLOCK_HALF + 0.001),
                           yaw_quat_wxyz(self.rng.uniform(-math.pi / 4, math.pi / 4)))
        self.set_fixture_pose("slide_target", (t[0], t[1], TABLE_TOP_Z), yaw_quat_wxyz(0.0))

    def _check_success(self) -> bool:
        d = self.mj_data
        b, t = d.xpos[self._block_id], d.xpos[self._target_id]
        return bool(np.linalg.norm(b[:2] - t[:2]) <= SUCCESS_RADIUS and b[2] < TABLE_TOP_Z + 0.04)
