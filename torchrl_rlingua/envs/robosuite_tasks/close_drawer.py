"""close_drawer: push an open drawer back into its cabinet.

Scene: see :mod:`._cabinet`; the drawer starts 16-19 cm out. Cabinet pose randomized per episode:
x in [0.08, 0.18] m, |y| in [0.15, 0.22] m on a random side, yaw in [-30, 30] deg. (The cabinet is
off to one side because with the open drawer right under the gripper's start pose a random policy
bumped it shut in ~25% of episodes.)

Observed object: ``handle`` = the handle body (the drawer closes along ``+(cos yaw, sin yaw, 0)``).

Success: the drawer is at most 1 cm out (prismatic joint <= 0.01 m). Horizon: 40 steps.
"""
from __future__ import annotations

from ._cabinet import DrawerCabinetTask

CLOSED_DISTANCE = 0.01


class CloseDrawer(DrawerCabinetTask):
    task_name = "close_drawer"
    horizon_default = 40
    initial_opening = (0.16, 0.19)
    cabinet_y_range = (0.15, 0.22)
    cabinet_y_mirrored = True

    def _check_success(self) -> bool:
        return self.drawer_opening() <= CLOSED_DISTANCE
