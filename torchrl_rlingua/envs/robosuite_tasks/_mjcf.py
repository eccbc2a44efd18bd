"""Tiny MJCF string builders for the task fixtures.

Collision bit masks (MuJoCo: geoms a, b collide iff ``a.contype & b.conaffinity`` or
``b.contype & a.conaffinity``). The robot, table and free objects use ``contype=1, conaffinity=1``.
Articulated parts use separate ``contype`` bits and ``conaffinity=1`` so that they still collide with
the robot, the table and free objects but *not with each other* (a drawer never jams in its
carcass, a button cap never rubs its base).
"""
from __future__ import annotations

from typing import Iterable, Optional, Sequence

FREE = (1, 1)          # free objects, like robosuite's own
CARCASS = (2, 1)       # fixed furniture
MOVING = (4, 1)        # articulated parts (drawer, button cap, plug)
VISUAL = (0, 0)        # markers, no collision


def _fmt(v: Iterable[float]) -> str:
    return " ".join(f"{float(x):.6g}" for x in v)


def geom(
    name: str,
    type_: str,
    size: Sequence[float],
    pos: Sequence[float] = (0, 0, 0),
    rgba: Sequence[float] = (0.6, 0.6, 0.6, 1),
    col: tuple = FREE,
    quat: Optional[Sequence[float]] = None,
    euler: Optional[Sequence[float]] = None,
    mass: Optional[float] = None,
    density: Optional[float] = None,
    friction: Optional[Sequence[float]] = None,
    extra: str = "",
) -> str:
    attrs = [f'name="{name}"', f'type="{type_}"', f'size="{_fmt(size)}"', f'pos="{_fmt(pos)}"', f'rgba="{_fmt(rgba)}"',
             f'contype="{col[0]}"', f'conaffinity="{col[1]}"', 'group="0"' if col != VISUAL else 'group="1"']
    if quat is not None:
        attrs.append(f'quat="{_fmt(quat)}"')
    if euler is not None:
        attrs.append(f'euler="{_fmt(euler)}"')
    if mass is not None:
        attrs.append(f'mass="{mass:.6g}"')
    if density is not None:
        attrs.append(f'density="{density:.6g}"')
    if friction is not None:
        attrs.append(f'friction="{_fmt(friction)}"')
    if col != VISUAL:
        attrs.append('condim="4"' if col == FREE else 'condim="3"')
    return "<geom " + " ".join(attrs) + (" " + extra if extra else "") + "/>"


def box(name, half, pos=(0, 0, 0), **kw) -> str:
    return geom(name, "box", half, pos, **kw)


def cylinder(name, radius, half_height, pos=(0, 0, 0), **kw) -> str:
    return geom(name, "cylinder", (radius, half_height), pos, **kw)


def capsule(name, radius, half_length, pos=(0, 0, 0), **kw) -> str:
    return geom(name, "capsule", (radius, half_length), pos, **kw)


def site(name, pos=(0, 0, 0), size=(0.005,), rgba=(1, 0, 0, 0.5), type_="sphere") -> str:
    return f'<site name="{name}" type="{type_}" pos="{_fmt(pos)}" size="{_fmt(size)}" rgba="{_fmt(rgba)}" group="1"/>'


def body(name: str, children: Iterable[str], pos=(0, 0, 0), quat=(1, 0, 0, 0), extra: str = "") -> str:
    return (f'<body name="{name}" pos="{_fmt(pos)}" quat="{_fmt(quat)}"' + (" " + extra if extra else "") + ">"
            + "".join(children) + "</body>")


def freejoint(name: str) -> str:
    return f'<freejoint name="{name}"/>'


def slide(name: str, axis, range_, damping=1.0, stiffness=0.0, springref=0.0, frictionloss=0.0, armature=0.0) -> str:
    return (f'<joint name="{name}" type="slide" axis="{_fmt(axis)}" limited="true" range="{_fmt(range_)}" '
            f'damping="{damping:.6g}" stiffness="{stiffness:.6g}" springref="{springref:.6g}" '
            f'frictionloss="{frictionloss:.6g}" armature="{armature:.6g}"/>')


def ring(prefix: str, radius: float, thickness: float, half_height: float, z: float, n: int = 12,
         rgba=(0.6, 0.6, 0.6, 1), col=CARCASS, mass: Optional[float] = None) -> list[str]:
    """A hollow cylinder wall approximated by ``n`` boxes (inner radius ``radius``)."""
    import math

    out = []
    r_mid = radius + 0.5 * thickness
    half_w = r_mid * math.tan(math.pi / n) + 0.5 * thickness * math.tan(math.pi / n) + 1e-4
    for i in range(n):
        a = 2 * math.pi * i / n
        out.append(box(f"{prefix}{i}", (0.5 * thickness, half_w, half_height),
                       (r_mid * math.cos(a), r_mid * math.sin(a), z),
                       quat=(math.cos(a / 2), 0, 0, math.sin(a / 2)), rgba=rgba, col=col, mass=mass))
    return out
