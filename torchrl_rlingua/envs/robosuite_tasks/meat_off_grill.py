"""meat_off_grill: take a piece of meat off a grill and put it down on the serving mat beside it.

Scene: a fixed grill (20 x 16 cm grate of 5 bars, 7 cm above the table, on four legs), a free piece
of "meat" (8 x 6 x 2.4 cm, 0.1 kg) lying on the grate, and a flat, non-colliding serving mat
(14 x 12 cm) on the table 20-24 cm from the grill. Each episode the grill is placed in x in
[-0.12, 0.10] m, y in [-0.15, 0.15] m (table frame) with a yaw in [-30, 30] deg, the meat on the grate
within 3 cm of its centre with a yaw in [-30, 30] deg relative to the grill, and the mat to the
grill's left or right (random side) within x in [-0.24, 0.16].

Observed objects: ``meat`` (body), ``grill`` (the grill body, origin on the table under the grate
centre) and ``mat`` (the serving-mat body).

Success: the meat rests on the mat, released: its centre is within the mat (|x| < 6 cm, |y| < 5 cm in
the mat frame), less than 3 cm above the table, and no gripper geom touches it. Horizon: 100 steps.
"""
from __future__ import annotations

import math

import numpy as np

from . import _mjcf as X
from ._math import yaw_quat_wxyz
from .base import TABLE_TOP_Z, RLBenchLikeTask

MEAT_HALF = (0.04, 0.03, 0.012)
GRATE_Z = 0.07
BAR_R = 0.004


class MeatOffGrill(RLBenchLikeTask):
    task_name = "meat_off_grill"
    horizon_default = 100
    observed_objects = (("meat", "body", "meat"), ("grill", "body", "grill"), ("mat", "body", "grill_mat"))

    def _fixture_xml(self):
        col, metal = X.CARCASS, (0.15, 0.15, 0.15, 1)
        parts = []
        for i, (sx, sy) in enumerate([(1, 1), (1, -1), (-1, 1), (-1, -1)]):
            parts.append(X.box(f"grill_leg{i}", (0.008, 0.008, 0.5 * GRATE_Z), (sx * 0.1, sy * 0.08, 0.5 * GRATE_Z), rgba=metal, col=col))
        for i, sy in enumerate((1, -1)):
            parts.append(X.box(f"grill_rail{i}", (0.108, 0.006, 0.006), (0, sy * 0.08, GRATE_Z), rgba=metal, col=col))
        for i, x in enumerate((-0.08, -0.04, 0.0, 0.04, 0.08)):
            parts.append(X.capsule(f"grill_bar{i}", BAR_R, 0.074, (x, 0, GRATE_Z), euler=(math.pi / 2, 0, 0), rgba=metal, col=col))
        grill = X.body("grill", parts, pos=(0.0, 0.1, TABLE_TOP_Z))
        meat = X.body("meat", [X.freejoint("meat_joint"),
                               X.box("meat_g", MEAT_HALF, rgba=(0.55, 0.2, 0.15, 1), mass=0.1, friction=(1.0, 0.01, 0.001))],
                      pos=(0, 0.1, TABLE_TOP_Z + GRATE_Z + BAR_R + MEAT_HALF[2]))
        mat = X.body("grill_mat", [X.box("grill_mat_g", (0.07, 0.06, 0.0005), (0, 0, 0.0005), rgba=(0.9, 0.9, 0.8, 1), col=X.VISUAL)],
                     pos=(0.0, -0.1, TABLE_TOP_Z))
        return [grill, meat, mat]

    def _task_references(self):
        self._meat_id = self.body_id("meat")
        self._mat_id = self.body_id("grill_mat")
        self._meat_geoms = self.geom_ids("meat_g")
        self._gripper_geoms = self.gripper_geoms()

    def _sample_task(self):
        for _ in range(200):
            g = np.array([self.rng.uniform(-0.12, 0.10), self.rng.uniform(-0.15, 0.15)])
            gyaw = self.rng.uniform(-math.pi / 6, math.pi / 6)
            side = self.rng.choice((-1.0, 1.0))
            ang = gyaw + side * math.pi / 2 + self.rng.uniform(-0.4, 0.4)
            mat = g + self.rng.uniform(0.20, 0.24) * np.array([math.cos(ang), math.sin(ang)])
            if -0.24 <= mat[0] <= 0.16 and -0.3 <= mat[1] <= 0.3:
                break
        self.set_fixture_pose("grill", (g[0], g[1], TABLE_TOP_Z), yaw_quat_wxyz(gyaw))
        self.set_fixture_pose("grill_mat", (mat[0], mat[1], TABLE_TOP_Z), yaw_quat_wxyz(gyaw))
        off = self.rng.uniform(-0.03, 0.03, 2)
        c, s = math.cos(gyaw), math.sin(gyaw)
        meat_xy = g + np.array([c * off[0] - s * off[1], s * off[0] + c * off[1]])
        self.set_free_pose("meat_joint", (meat_xy[0], meat_xy[1], TABLE_TOP_Z + GRATE_Z + BAR_R + MEAT_HALF[2] + 0.001),
                           yaw_quat_wxyz(gyaw + self.rng.uniform(-math.pi / 6, math.pi / 6)))

    def _check_success(self) -> bool:
        d = self.mj_data
        rel = d.xmat[self._mat_id].reshape(3, 3).T @ (d.xpos[self._meat_id] - d.xpos[self._mat_id])
        if not (abs(rel[0]) < 0.06 and abs(rel[1]) < 0.05 and rel[2] < 0.03):
            return False
        return not self.contact_between(self._meat_geoms, self._gripper_geoms)
