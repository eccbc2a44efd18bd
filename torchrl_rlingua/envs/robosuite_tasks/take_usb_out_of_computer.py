"""take_usb_out_of_computer: pull a USB stick out of a laptop's side port.

Scene: a fixed laptop base (24 x 32 x 2.4 cm slab on the table) and a USB stick (4.4 x 2 x 1.2 cm,
its centre 1.2 cm above the table) protruding from the laptop's side facing the robot, on a
prismatic joint with 4 N of dry friction and 6 cm of travel. Each episode the laptop is placed at
x in [0.10, 0.18] m, y in [-0.15, 0.15] m (table frame) with a yaw in [-30, 30] deg. The small,
low stick right next to the laptop body makes the grasp tighter than unplug_charger's.

Observed objects: ``usb`` (the stick body) and ``computer`` (the laptop body; the stick comes out
along ``-(cos yaw, sin yaw, 0)``).

Success: the stick has been pulled at least 3 cm out (joint >= 0.03 m). Horizon: 60 steps.
"""
from __future__ import annotations

import math

from ._plug import PlugTask


class TakeUsbOutOfComputer(PlugTask):
    task_name = "take_usb_out_of_computer"
    horizon_default = 60
    prefix = "usb"
    observed_objects = (("usb", "body", "usb"), ("computer", "body", "usb_housing"))
    housing_geoms = [((0.12, 0.16, 0.012), (0.11, 0.0, 0.012))]
    plug_half = (0.022, 0.01, 0.006)
    plug_z = 0.012
    face_x = -0.01
    travel = 0.06
    friction = 4.0
    pull_distance = 0.03
    x_range, y_range, yaw_range = (0.10, 0.18), (-0.15, 0.15), (-math.pi / 6, math.pi / 6)
    housing_rgba = (0.3, 0.3, 0.33, 1)
    plug_rgba = (0.1, 0.3, 0.8, 1)
