"""unplug_charger: pull a charger out of a wall socket.

Scene: a fixed wall-socket panel (2 x 16 x 12 cm, standing on the table, socket face towards the
robot) and a charger (6 x 3.6 x 3 cm block protruding from the face, 6 cm above the table) on a
prismatic joint with 6 N of dry friction and 10 cm of travel, so it comes out only when grasped and
pulled. Each episode the panel is placed at x in [0.02, 0.14] m, y in [-0.18, 0.18] m (table frame)
with a yaw in [-30, 30] deg.

Observed objects: ``charger`` (the charger body) and ``socket`` (the panel body; the charger comes out
along ``-(cos yaw, sin yaw, 0)``).

Success: the charger has been pulled at least 5 cm out of the socket (joint >= 0.05 m). Horizon:
60 steps.
"""
from __future__ import annotations

from ._plug import PlugTask


class UnplugCharger(PlugTask):
    task_name = "unplug_charger"
    horizon_default = 60
    prefix = "charger"
    observed_objects = (("charger", "body", "charger"), ("socket", "body", "charger_housing"))
    housing_geoms = [((0.01, 0.08, 0.06), (0.0, 0.0, 0.06))]
    plug_half = (0.03, 0.018, 0.015)
    plug_z = 0.06
    face_x = -0.01
    travel = 0.10
    friction = 6.0
    pull_distance = 0.05
