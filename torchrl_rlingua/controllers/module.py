"""`ControllerModule`: a rule-based Python controller as a TensorDict module."""
from __future__ import annotations

import copy
import inspect
import logging
from typing import Any, Callable

import numpy as np
import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from ..layouts import ActionLayout, ObservationLayout

logger = logging.getLogger("torchrl_rlingua")


class ControllerFailure(RuntimeError):
    """Raised after ``max_consecutive_failures`` controller calls in a row failed."""


def _controller_name(controller: Any) -> str:
    return getattr(controller, "__qualname__", None) or type(controller).__name__


def _wanted_inputs(fn: Callable, available: tuple[str, ...]) -> tuple[str, ...]:
    """The named inputs ``fn`` takes (all of them when it takes ``**kwargs``)."""
    params = inspect.signature(fn).parameters.values()
    if any(p.kind is p.VAR_KEYWORD for p in params):
        return available
    names = tuple(p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY))
    missing = [n for n in names if n not in available]
    required_missing = [
        p.name for p in params if p.name in missing and p.default is inspect.Parameter.empty
    ]
    if required_missing:
        raise ValueError(
            f"controller {_controller_name(fn)!r} takes input(s) {required_missing} that the observation "
            f"layout does not provide; available names: {list(available)}"
        )
    return tuple(n for n in names if n in available)


class ControllerModule(TensorDictModuleBase):
    """Runs a rule-based controller on a batch of observations and writes a normalized action.

    Two kinds of controller are accepted:

    * **A function of named inputs** (the paper's LLM-written controllers)::

          def controller(gripper_position, object_position, target_position) -> np.ndarray

      called once per env in the batch with 1-D float64 numpy arrays chosen by name from
      ``observation_layout``; it returns the action in physical units, which ``action_layout``
      converts to the env's normalized action and clips (±0.05 m per axis per step on panda-gym).
      An object with a ``reset()`` method is *stateful*: it is copied once per env and each copy's
      ``reset()`` runs when ``is_init`` marks a new episode.
    * **A TensorDict module or callable** (``td_in_out=True``, or any ``TensorDictModuleBase``):
      called on a copy of the input and expected to write ``out_key`` with the env's normalized action.

    Failures never stop training: a call that raises, returns NaN/inf or the wrong shape yields a
    zero action with ``ok_key`` False for the envs concerned, so the mixer falls back to the
    learnt policy. The first traceback is logged once; after ``max_consecutive_failures`` failing
    calls in a row a :class:`ControllerFailure` names the controller and the last exception.

    Entries (``B`` = batch shape):
        in: the layout's keys (e.g. ``observation f32[*B, D]``, ``desired_goal f32[*B, G]``),
            optionally ``is_init bool[*B, 1]``.
        out: ``out_key f32[*B, A]`` normalized action; ``ok_key bool[*B, 1]``.
    """

    def __init__(
        self,
        controller: Callable,
        observation_layout: ObservationLayout | None = None,
        action_layout: ActionLayout | None = None,
        *,
        td_in_out: bool | None = None,
        in_keys: list | None = None,
        out_key: str = "action",
        ok_key: str = "controller_ok",
        is_init_key: str = "is_init",
        max_consecutive_failures: int = 100,
        name: str | None = None,
    ):
        super().__init__()
        if td_in_out is None:
            td_in_out = isinstance(controller, TensorDictModuleBase)
        self.td_in_out = td_in_out
        self.controller = controller
        self.name = name or _controller_name(controller)
        self.out_key, self.ok_key, self.is_init_key = out_key, ok_key, is_init_key
        self.max_consecutive_failures = int(max_consecutive_failures)
        self.failures = 0
        self.consecutive_failures = 0
        self.last_exception: BaseException | None = None
        self._logged = False
        if td_in_out:
            keys = in_keys if in_keys is not None else list(getattr(controller, "in_keys", []))
            if not keys:
                raise ValueError("a TensorDict controller needs in_keys (pass in_keys=[...])")
            self.observation_layout, self.action_layout = None, action_layout
            self.in_keys = list(keys)
            self.stateful = False
        else:
            if observation_layout is None or action_layout is None:
                raise ValueError(
                    f"controller {self.name!r} is a function of named inputs: pass observation_layout and action_layout"
                )
            self.input_names = _wanted_inputs(controller, observation_layout.names)
            self.observation_layout = observation_layout.select(self.input_names)
            self.action_layout = action_layout
            self.stateful = callable(getattr(controller, "reset", None))
            self.in_keys = self.observation_layout.keys + ([is_init_key] if self.stateful else [])
        self.out_keys = [out_key, ok_key]
        self._copies: list = []

    # -- state --------------------------------------------------------------------------------
    def reset(self, mask: np.ndarray | None = None) -> None:
        """Reset the per-env controller state (all envs, or those where ``mask`` is True)."""
        for i, c in enumerate(self._copies):
            if mask is None or mask[i]:
                c.reset()

    def _instances(self, n: int) -> list:
        if not self.stateful:
            return [self.controller] * n
        if len(self._copies) != n:
            self._copies = [copy.deepcopy(self.controller) for _ in range(n)]
            self.reset()
        return self._copies

    # -- failure accounting -------------------------------------------------------------------
    def _record(self, n_failed: int, exc: BaseException | None) -> None:
        if n_failed == 0:
            if self.consecutive_failures:  # nn.Module attribute writes are slow: skip the no-op one per step
                self.consecutive_failures = 0
            return
        self.failures += n_failed
        self.consecutive_failures += 1
        self.last_exception = exc or self.last_exception
        if not self._logged and exc is not None:
            self._logged = True
            logger.warning("controller %r failed (%s: %s); falling back to the policy for those steps", self.name,
                           type(exc).__name__, exc)
            logger.debug("the controller's first failure", exc_info=exc)
        if self.consecutive_failures >= self.max_consecutive_failures:
            raise ControllerFailure(
                f"controller {self.name!r} failed on {self.consecutive_failures} consecutive calls "
                f"({self.failures} failures in all); last error: {self.last_exception!r}"
            ) from self.last_exception

    # -- forward ------------------------------------------------------------------------------
    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        action, ok = self.actions(tensordict)
        tensordict.set(self.out_key, action)
        tensordict.set(self.ok_key, ok)
        return tensordict

    def actions(self, tensordict: TensorDictBase) -> tuple[torch.Tensor, torch.Tensor]:
        """The controller's normalised actions ``f32[*B, A]`` and ``ok bool[*B, 1]`` for the batch, without
        writing them anywhere (``tensordict`` is only read); failures are counted as in :meth:`forward`."""
        return self._call_td(tensordict) if self.td_in_out else self._call_named(tensordict)

    def _call_td(self, tensordict: TensorDictBase):
        batch = tensordict.batch_size
        try:
            out = self.controller(tensordict.select(*self.in_keys, strict=False).copy())
            action = out.get(self.out_key)
            if action.shape[: len(batch)] != batch:
                raise ValueError(f"controller wrote {self.out_key!r} of shape {tuple(action.shape)} for batch {tuple(batch)}")
            ok = torch.isfinite(action).flatten(len(batch)).all(-1, keepdim=True).reshape(*batch, 1)
            action = torch.where(ok, action, torch.zeros_like(action))
            exc = None if ok.all() else FloatingPointError("controller returned NaN or inf")
        except ControllerFailure:
            raise
        except Exception as err:  # noqa: BLE001 - any controller bug falls back to the policy
            action, ok, exc = None, torch.zeros(*batch, 1, dtype=torch.bool, device=tensordict.device), err
        self._record(int((~ok).sum()), exc)
        if action is None:
            action = self._zero_action(tensordict)
        return action, ok

    def _zero_action(self, tensordict):
        if self.action_layout is not None:
            return torch.zeros(*tensordict.batch_size, self.action_layout.dim, device=tensordict.device)
        if self.out_key in tensordict.keys():
            return torch.zeros_like(tensordict.get(self.out_key))
        raise ControllerFailure(f"controller {self.name!r} failed and no action shape is known: pass action_layout")

    def _call_named(self, tensordict: TensorDictBase):
        batch = tensordict.batch_size
        n = batch.numel()
        inputs = self.observation_layout.extract_float64(tensordict)
        instances = self._instances(n)
        if self.stateful and self.is_init_key in tensordict.keys():
            self.reset(tensordict.get(self.is_init_key).reshape(n).cpu().numpy())
        dim = self.action_layout.dim
        physical = np.zeros((n, dim))
        ok = np.zeros(n, dtype=bool)
        n_ok, last_exc = 0, None
        # every env gets fresh copies (no .base back to the batch or the caller's tensors); a controller
        # with call_batch (a sandbox worker) answers the whole batch in one round trip
        call_batch = None if self.stateful else getattr(self.controller, "call_batch", None)
        if call_batch is not None and n:
            try:
                outs = list(call_batch([{k: v[i].copy() for k, v in inputs.items()} for i in range(n)]))
                if len(outs) != n:
                    raise RuntimeError(f"call_batch returned {len(outs)} results for {n} calls")
            except ControllerFailure:
                raise
            except Exception as err:  # noqa: BLE001 - the whole batch falls back to the policy
                outs = [err] * n
        else:
            outs = []
            for i in range(n):
                try:
                    outs.append(instances[i](**{k: v[i].copy() for k, v in inputs.items()}))
                except Exception as err:  # noqa: BLE001
                    outs.append(err)
        for i in range(n):
            try:
                if isinstance(outs[i], BaseException):
                    raise outs[i]
                out = np.asarray(outs[i], dtype=np.float64)
                if out.shape != (dim,):
                    raise ValueError(f"controller returned shape {out.shape}, expected ({dim},)")
                if not np.isfinite(out).all():
                    raise FloatingPointError(f"controller returned non-finite values {out}")
                physical[i], ok[i] = out, True
                n_ok += 1
            except Exception as err:  # noqa: BLE001 - any controller bug falls back to the policy
                last_exc = err
        self._record(n - n_ok, last_exc)
        action = torch.from_numpy(self.action_layout.to_normalized(physical).astype(np.float32)).reshape(*batch, dim)
        ok = torch.from_numpy(ok).reshape(*batch, 1)
        device = tensordict.device
        if device is not None and device.type != "cpu":
            action, ok = action.to(device), ok.to(device)
        return action, ok

    def get_extra_state(self) -> dict:
        return {"failures": self.failures, "consecutive_failures": self.consecutive_failures}

    def set_extra_state(self, state: dict) -> None:
        self.failures = int(state["failures"])
        self.consecutive_failures = int(state["consecutive_failures"])

    def extra_repr(self) -> str:
        return f"controller={self.name!r}, in_keys={self.in_keys}, out_keys={self.out_keys}, stateful={self.stateful}"
