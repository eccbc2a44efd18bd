"""close_jar: put the lid on a jar.

Scene: a fixed jar (hollow cylinder of 16 wall segments, inner radius 3.5 cm, 8 cm tall) and a free
lid lying upright on the table: a disc (radius 5 cm, 1 cm thick) with a plug underneath (radius 3 cm,
1.5 cm tall) that fits into the jar's mouth, and a knob on top (radius 1.2 cm, 2.4 cm tall); 0.1 kg.
Each episode both are placed uniformly in x in [-0.16, 0.10] m, y in [-0.20, 0.20] m (table frame), at
least 20 cm apart, the lid with a random yaw. (RLBench's version screws the lid on; here it is
placed, which needs the same pick, carry and precise lowering.)

Observed objects: ``lid`` (the lid body, at the disc centre) and ``jar`` (the jar body, origin on
the table under its centre).

Success: the lid sits on the jar, released: the lid's centre is within 1.2 cm (horizontally) of the
jar's axis, its disc rests on the rim (centre 8-9.5 cm above the table), it is upright (tilt < 10 deg)
and no gripper geom touches it. Horizon: 100 steps.
"""
from __future__ import annotations

import math

import numpy as np

from . import _mjcf as X
from ._math import yaw_quat_wxyz
from .base import TABLE_TOP_Z, RLBenchLikeTask, sample_positions

JAR_HEIGHT = 0.08
DISC_HALF = 0.005
PLUG_HALF = 0.0075


class CloseJar(RLBenchLikeTask):
    task_name = "close_jar"
    horizon_default = 100
    observed_objects = (("lid", "body", "jar_lid"), ("jar", "body", "jar"))

    def _fixture_xml(self):
        glass = (0.7, 0.85, 0.9, 1)
        jar = X.ring("jar_wall", 0.035, 0.006, 0.5 * JAR_HEIGHT, 0.5 * JAR_HEIGHT, n=16, rgba=glass)
        jar.append(X.cylinder("jar_floor", 0.041, 0.003, (0, 0, 0.003), rgba=glass, col=X.CARCASS))
        red = (0.8, 0.15, 0.1, 1)
        lid = X.body("jar_lid", [
            X.freejoint("jar_lid_joint"),
            X.cylinder("jar_lid_disc", 0.05, DISC_HALF, rgba=red, mass=0.06),
            X.cylinder("jar_lid_plug", 0.03, PLUG_HALF, (0, 0, -DISC_HALF - PLUG_HALF), rgba=red, mass=0.02),
            X.cylinder("jar_lid_knob", 0.012, 0.012, (0, 0, DISC_HALF + 0.012), rgba=(0.2, 0.2, 0.2, 1), mass=0.02),
        ], pos=(0.1, 0.1, TABLE_TOP_Z + 2 * PLUG_HALF + DISC_HALF))
        return [X.body("jar", jar, pos=(0.0, 0.0, TABLE_TOP_Z)), lid]

    def _task_references(self):
        self._lid_id = self.body_id("jar_lid")
        self._jar_id = self.body_id("jar")
        self._lid_geoms = self.geom_ids("jar_lid_")
        self._gripper_geoms = self.gripper_geoms()

    def _sample_task(self):
        area = ((-0.16, 0.10), (-0.20, 0.20))
        p_lid, p_jar = sample_positions(self.rng, [area, area], 0.20)
        self.set_fixture_pose("jar", (p_jar[0], p_jar[1], TABLE_TOP_Z), yaw_quat_wxyz(0.0))
        self.set_free_pose("jar_lid_joint", (p_lid[0], p_lid[1], TABLE_TOP_Z + 2 * PLUG_HALF + DISC_HALF + 0.001),
                           yaw_quat_wxyz(self.rng.uniform(-math.pi, math.pi)))

    def _check_success(self) -> bool:
        d = self.mj_data
        lid, jar = d.xpos[self._lid_id], d.xpos[self._jar_id]
        if np.linalg.norm(lid[:2] - jar[:2]) > 0.012:
            return False
        if not (JAR_HEIGHT < lid[2] - TABLE_TOP_Z < JAR_HEIGHT + 0.015):
            return False
        if d.xmat[self._lid_id][8] < math.cos(math.radians(10)):
            return False
        return not self.contact_between(self._lid_geoms, self._gripper_geoms)
