"""The reusable primitives of the code-template design (P-9), as names the sandbox may expose.

The functions themselves live in :mod:`torchrl_rlingua.controllers.rlbench.primitives` (trusted
package code); generated code calls them by name (``is_close(...)``), never imports them.
"""
from __future__ import annotations

import inspect
import re

#: the primitives the code-template prompt advertises (and the sandbox exposes)
PRIMITIVE_NAMES = ("is_close", "is_angle_close", "normalize_euler_angle", "get_action", "euler_to_quaternion",
                   "yaw_for_grasp")


def available_primitives() -> dict:
    """``{name: function}`` for the primitives that exist in this installation (may be empty)."""
    try:
        from ..controllers.rlbench import primitives as mod
    except ImportError:
        return {}
    return {n: getattr(mod, n) for n in PRIMITIVE_NAMES if callable(getattr(mod, n, None))}


def describe_primitives(names=None) -> str:
    """One line per primitive: signature and first docstring line (for the P-9 prompt)."""
    prims = available_primitives()
    lines = []
    for n in names or PRIMITIVE_NAMES:
        fn = prims.get(n)
        if fn is None:
            continue
        doc = (inspect.getdoc(fn) or "").strip().splitlines()
        first = re.sub(r":\w+:`([^`]*)`", r"\1", doc[0] if doc else "").replace("``", "")
        sig = str(inspect.signature(fn)).replace("'", "").replace("3.141592653589793", "np.pi")
        lines.append(f"- {n}{sig}: {first}")
    return "\n".join(lines)
