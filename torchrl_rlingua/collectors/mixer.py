"""`ControllerMixer`: per env step, replace the policy's action by the controller's with probability p."""
from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.envs.utils import ExplorationType, exploration_type

from ..controllers.module import ControllerModule
from .selector import DecayingBernoulliSelector


class ControllerMixer(TensorDictModuleBase):
    """Put this after the exploration policy: it swaps in controller actions and flags them.

    Under ``ExplorationType.RANDOM`` (collection) each env element independently uses the
    controller's action with probability ``selector.p``; the controller's action carries no
    exploration noise. Where the controller failed (``ok_key`` False) the policy's action stays.
    Under any other exploration type (evaluation, losses) the controller is never used.

    With ``label_key`` set, the controller also runs on the steps the policy takes, and its
    action is written as a label on every step (DAgger-style relabelling of the policy's own
    states; not in the RLingua paper): ``label_key f32[*B, A]`` and ``label_ok_key bool[*B, 1]``
    (False where the controller failed, so the label is a zero placeholder).

    Entries (``B`` = batch shape):
        in: ``action f32[*B, A]`` (the noisy policy action) and the controller's in_keys.
        out: ``action f32[*B, A]``; ``flag_key bool[*B, 1]`` (True where the controller acted);
        with labels, ``label_key`` and ``label_ok_key``.

    Args:
        controller: a :class:`ControllerModule`.
        selector: the decaying probability.
        flag_key: name of the provenance flag.
        advance_per_step: advance ``selector`` by the batch size at every forward (exact
            per-step decay; for in-process collection). Multi-process collectors turn it off and
            advance the main-process selector per batch instead.
        label_key, label_ok_key: where to write the controller's action on every step (None:
            no labels, and the controller runs only where it acts).
    """

    def __init__(self, controller: ControllerModule, selector: DecayingBernoulliSelector, *,
                 action_key: str = "action", flag_key: str = "from_controller", advance_per_step: bool = True,
                 label_key: str | None = None, label_ok_key: str = "controller_ok"):
        super().__init__()
        self.controller = controller
        self.selector = selector
        self.action_key, self.flag_key = action_key, flag_key
        self.label_key, self.label_ok_key = label_key, label_ok_key
        self.advance_per_step = advance_per_step
        self.in_keys = list(dict.fromkeys([action_key, *controller.in_keys]))
        self.out_keys = [action_key, flag_key] + ([label_key, label_ok_key] if label_key else [])

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        batch = tensordict.batch_size
        etype = exploration_type()
        if etype not in (ExplorationType.RANDOM, None):
            tensordict.set(self.flag_key, torch.zeros(*batch, 1, dtype=torch.bool, device=tensordict.device))
            return tensordict
        use = self.selector.sample((*batch, 1), device=tensordict.device)
        if use.any() or self.controller.stateful or self.label_key:
            out = self.controller(tensordict.select(*self.controller.in_keys, strict=False).copy())
            ok = out.get(self.controller.ok_key)
            use = use & ok
            policy_action = tensordict.get(self.action_key)
            ctrl_action = out.get(self.controller.out_key).to(policy_action.dtype)
            tensordict.set(self.action_key, torch.where(use, ctrl_action, policy_action))
            if self.label_key:
                tensordict.set(self.label_key, ctrl_action)
                tensordict.set(self.label_ok_key, ok)
        tensordict.set(self.flag_key, use)
        if self.advance_per_step:
            self.selector.step(batch.numel())
        return tensordict
