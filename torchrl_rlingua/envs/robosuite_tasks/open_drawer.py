"""open_drawer: pull a closed drawer out of a cabinet by its bar handle.

Scene: see :mod:`._cabinet` (one-drawer cabinet, bar handle on standoffs, cabinet pose randomized per
episode: x in [0.08, 0.18] m, y in [-0.15, 0.15] m, yaw in [-30, 30] deg). The drawer starts closed.

Observed object: ``handle`` = the handle body (its yaw is the cabinet's; the drawer opens along
``-(cos yaw, sin yaw, 0)``).

Success: the drawer is at least 15 cm out of the carcass (prismatic joint >= 0.15 m of its 0.19 m
travel). Horizon: 100 steps.
"""
from __future__ import annotations

from ._cabinet import DrawerCabinetTask

OPEN_DISTANCE = 0.15


class OpenDrawer(DrawerCabinetTask):
    task_name = "open_drawer"
    horizon_default = 100
    initial_opening = (0.0, 0.0)

    def _check_success(self) -> bool:
        return self.drawer_opening() >= OPEN_DISTANCE
