"""Named views of observations and actions, for controllers written in physical units.

An LLM-written controller (the paper's style) is a plain function of *named* inputs::

    def controller(gripper_position, object_position, target_position) -> np.ndarray

:class:`ObservationLayout` says which slice of which TensorDict entry each name is, and
:class:`ActionLayout` maps the controller's physical output (metres, radians, finger-width
change) to the env's normalized action in ``[-1, 1]``, clipping to the paper's limits.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Mapping, Sequence, Union

import numpy as np
import torch
from tensordict import TensorDictBase

NestedKey = Union[str, tuple]


@dataclass(frozen=True)
class Field:
    """One named input: ``td[key][..., start:stop]``."""

    name: str
    key: NestedKey
    start: int
    stop: int

    @property
    def size(self) -> int:
        return self.stop - self.start


def _check_width(field: Field, width: int) -> None:
    if width < field.stop:
        raise ValueError(f"layout field {field.name!r} reads {field.key!r}[..., {field.start}:{field.stop}] "
                         f"but that entry has only {width} elements")


class ObservationLayout:
    """Maps input names to slices of TensorDict entries.

    Args:
        fields: ``{name: (key, start, stop)}``; ``td[key][..., start:stop]`` is the named input.

    Example:
        >>> layout = ObservationLayout({"gripper_position": ("observation", 0, 3),
        ...                             "target_position": ("desired_goal", 0, 3)})
        >>> layout.extract(td)["gripper_position"].shape   # td.batch_size == [B]
        torch.Size([B, 3])
    """

    def __init__(self, fields: Mapping[str, tuple]):
        self.fields = {}
        for name, spec in fields.items():
            if len(spec) != 3:
                raise ValueError(f"layout field {name!r} must be (key, start, stop), got {spec!r}")
            key, start, stop = spec
            if not (0 <= start < stop):
                raise ValueError(f"layout field {name!r}: need 0 <= start < stop, got {start}:{stop}")
            self.fields[name] = Field(name, key, int(start), int(stop))

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.fields)

    @property
    def keys(self) -> list[NestedKey]:
        """The TensorDict entries the layout reads (de-duplicated, in order)."""
        keys: list[NestedKey] = []
        for field in self.fields.values():
            if field.key not in keys:
                keys.append(field.key)
        return keys

    def select(self, names: Iterable[str]) -> "ObservationLayout":
        missing = [n for n in names if n not in self.fields]
        if missing:
            raise KeyError(f"unknown input name(s) {missing}; this layout has {list(self.fields)}")
        return ObservationLayout({n: (self.fields[n].key, self.fields[n].start, self.fields[n].stop) for n in names})

    def extract(self, td: TensorDictBase) -> dict[str, torch.Tensor]:
        """Return ``{name: td[key][..., start:stop]}``, each of shape ``[*td.batch_size, size]``."""
        out = {}
        for field in self.fields.values():
            value = td.get(field.key)
            _check_width(field, value.shape[-1])
            out[field.name] = value[..., field.start:field.stop]
        return out

    def extract_float64(self, td: TensorDictBase) -> dict[str, np.ndarray]:
        """``{name: float64 array [N, size]}`` with ``N = td.batch_size.numel()``: :meth:`extract` as
        numpy, each entry converted once however many fields read it (a controller's per-step path)."""
        n = td.batch_size.numel()
        arrays = {}
        out = {}
        for field in self.fields.values():
            array = arrays.get(field.key)
            if array is None:
                value = td.get(field.key).detach()
                if value.device.type != "cpu" or value.dtype == torch.bfloat16:  # numpy has no bfloat16
                    value = value.to("cpu", torch.float64)
                # numpy's reshape and cast cost a third of torch's per-call dispatch at these sizes
                array = arrays[field.key] = value.numpy().reshape(n, value.shape[-1]).astype(np.float64)
            _check_width(field, array.shape[-1])
            out[field.name] = array[:, field.start:field.stop]
        return out

    def extract_numpy(self, obs: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The same for a gymnasium dict observation (un-nested string keys only)."""
        return {
            f.name: np.asarray(obs[f.key if isinstance(f.key, str) else f.key[-1]], dtype=np.float64)[..., f.start:f.stop]
            for f in self.fields.values()
        }

    def __repr__(self) -> str:
        body = ", ".join(f"{f.name}={f.key}[{f.start}:{f.stop}]" for f in self.fields.values())
        return f"ObservationLayout({body})"


@dataclass(frozen=True)
class ActionField:
    """A run of ``size`` action entries; ``physical = normalized * scale``."""

    name: str
    size: int
    scale: float


class ActionLayout:
    """Converts a controller's physical action to the env's normalized action.

    Args:
        fields: ``[(name, size, scale), ...]`` in action order. ``scale`` is the physical value of a
            normalized ``1.0`` (panda-gym: 0.05 m per step for the end-effector displacement, 0.2 m
            for the finger-width change).
        limit: normalized actions are clipped to ``[-limit, limit]`` (1.0: the paper's ±0.05 m).

    ``to_normalized`` takes ``[..., dim]`` arrays or tensors and returns the same shape.
    """

    def __init__(self, fields: Sequence[tuple], limit: float = 1.0):
        self.fields = [ActionField(str(n), int(s), float(c)) for n, s, c in fields]
        if any(f.scale <= 0 or f.size <= 0 for f in self.fields):
            raise ValueError(f"action fields need positive sizes and scales, got {fields!r}")
        self.limit = float(limit)
        self.dim = sum(f.size for f in self.fields)
        self._scale = np.concatenate([np.full(f.size, f.scale) for f in self.fields])

    def to_normalized(self, physical):
        """``[..., dim]`` physical units → ``[..., dim]`` normalized, clipped to ``±limit``."""
        if physical.shape[-1] != self.dim:
            raise ValueError(f"expected an action of size {self.dim} ({self}), got shape {tuple(physical.shape)}")
        if isinstance(physical, torch.Tensor):
            scale = torch.as_tensor(self._scale, dtype=physical.dtype, device=physical.device)
            return (physical / scale).clamp(-self.limit, self.limit)
        normalized = np.asarray(physical) / self._scale
        np.minimum(normalized, self.limit, out=normalized)
        return np.maximum(normalized, -self.limit, out=normalized)

    def to_physical(self, normalized):
        """Inverse of :meth:`to_normalized` (before clipping)."""
        if isinstance(normalized, torch.Tensor):
            return normalized * torch.as_tensor(self._scale, dtype=normalized.dtype, device=normalized.device)
        return np.asarray(normalized) * self._scale

    def __repr__(self) -> str:
        return "ActionLayout(" + ", ".join(f"{f.name}[{f.size}]×{f.scale}" for f in self.fields) + ")"
