"""`ControllerMixer`: per env step, replace the policy's action by the controller's with probability p."""
from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.envs.utils import ExplorationType, exploration_type

from ..controllers.module import ControllerModule
from .selector import DecayingBernoulliSelector

_COLLECTING = (ExplorationType.RANDOM, None)


class ControllerMixer(TensorDictModuleBase):
    """Put this after the exploration policy: it swaps in controller actions and flags them.

    Under ``ExplorationType.RANDOM`` (collection) each env element independently uses the
    controller's action with probability ``selector.p``; the controller's action carries no
    exploration noise. Where the controller failed (``ok_key`` False) the policy's action stays.
    Under any other exploration type (evaluation, losses) the controller is never used.

    With ``per_episode=True`` the draw is made once per episode instead (at the steps where
    ``init_key`` is True, as :class:`torchrl.envs.InitTracker` writes it) and holds until the
    episode ends, so the controller drives whole episodes along its own path (not in the RLingua
    paper, which mixes per step). ``p`` still decays per env step.

    With ``label_key`` set, the controller also runs on the steps the policy takes, and its
    action is written as a label on every step (DAgger-style relabelling of the policy's own
    states; not in the RLingua paper): ``label_key f32[*B, A]`` and ``label_ok_key bool[*B, 1]``
    (False where the controller failed, so the label is a zero placeholder).

    With a ``competence`` module (:class:`~torchrl_rlingua.controllers.competence.ControllerCompetence`,
    writing ``C(s) f32[*B, 1]``, the controller's chance of solving the episode from each state) the
    controller acts with probability ``p · C(s)`` instead of ``p``, and ``C(s)`` is written to the
    step under the module's out key, where the loss reads it as the row's imitation weight. Not in
    the paper.

    ``failed_key bool[*B, 1]`` marks the steps where the controller was asked and failed (raised,
    or returned NaN/inf or a wrong shape), so failures are counted from the collected data on any
    backend, including workers in other processes.

    Entries (``B`` = batch shape):
        in: ``action f32[*B, A]`` (the noisy policy action) and the controller's in_keys.
        out: ``action f32[*B, A]``; ``flag_key bool[*B, 1]`` (True where the controller acted);
        ``failed_key bool[*B, 1]``; with labels, ``label_key`` and ``label_ok_key``.

    Args:
        controller: a :class:`ControllerModule`.
        selector: the decaying probability.
        flag_key: name of the provenance flag.
        advance_per_step: advance ``selector`` by the batch size at every forward (exact
            per-step decay; for in-process collection). Multi-process collectors turn it off and
            advance the main-process selector per batch instead.
        label_key, label_ok_key: where to write the controller's action on every step (None:
            no labels, and the controller runs only where it acts).
        per_episode: draw once per episode instead of once per step.
        init_key: the ``bool[*B, 1]`` entry that marks an episode's first step (per-episode mode).
        competence: scales p per state (see above); None: p everywhere.
    """

    def __init__(self, controller: ControllerModule, selector: DecayingBernoulliSelector, *,
                 action_key: str = "action", flag_key: str = "from_controller", advance_per_step: bool = True,
                 label_key: str | None = None, label_ok_key: str = "controller_ok",
                 per_episode: bool = False, init_key: str = "is_init", failed_key: str = "controller_failed",
                 competence: TensorDictModuleBase | None = None):
        super().__init__()
        self.controller = controller
        self.selector = selector
        self.action_key, self.flag_key = action_key, flag_key
        self.label_key, self.label_ok_key = label_key, label_ok_key
        self.advance_per_step = advance_per_step
        self.per_episode, self.init_key, self.failed_key = per_episode, init_key, failed_key
        self._episode_draw: torch.Tensor | None = None  # per-episode mode: this episode's draw, bool[*B, 1]
        self.competence = competence
        self.in_keys = list(dict.fromkeys([action_key, *controller.in_keys] + ([init_key] if per_episode else [])
                                          + (list(competence.in_keys) if competence is not None else [])))
        self.out_keys = ([action_key, flag_key, failed_key] + ([label_key, label_ok_key] if label_key else [])
                         + (list(competence.out_keys) if competence is not None else []))

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        return self.mix(tensordict)

    def mix(self, tensordict: TensorDictBase, policy: TensorDictModuleBase | None = None) -> TensorDictBase:
        """:meth:`forward`; with ``policy`` (not yet run on ``tensordict``; it must write nothing but the
        action), the policy runs only if some env of the batch acts with it: where the controller acts
        on every env and none of its actions failed, the policy's action would be thrown away."""
        batch = tensordict.batch_size
        if exploration_type() not in _COLLECTING:
            if policy is not None:
                policy(tensordict)
            tensordict.set(self.flag_key, torch.zeros(*batch, 1, dtype=torch.bool, device=tensordict.device))
            tensordict.set(self.failed_key, torch.zeros(*batch, 1, dtype=torch.bool, device=tensordict.device))
            return tensordict
        use, some, every = self._draw(tensordict)
        controller = self.controller
        if some or controller.stateful or self.label_key:
            ctrl_action, ok = controller.actions(tensordict)  # reads the in_keys only: no copy of the batch
            failed = ~ok
            if some and not bool(ok.all()):
                use = use & ok
                every = bool(use.all())
                some = bool(use.any())
            if policy is not None and not every:
                policy(tensordict)
                policy = None
            if every and policy is not None:  # the policy did not run: its action is not needed anywhere
                tensordict.set(self.action_key, ctrl_action)
            elif some:
                policy_action = tensordict.get(self.action_key)
                tensordict.set(self.action_key, torch.where(use, ctrl_action.to(policy_action.dtype), policy_action))
            if self.label_key:
                tensordict.set(self.label_key, ctrl_action)
                tensordict.set(self.label_ok_key, ok)
        else:
            if policy is not None:
                policy(tensordict)
            failed = torch.zeros_like(use)  # nothing was asked
        tensordict.set(self.flag_key, use)
        tensordict.set(self.failed_key, failed)
        if self.advance_per_step:
            self.selector.step(batch.numel())
        return tensordict

    def _draw(self, tensordict: TensorDictBase) -> tuple[torch.Tensor, bool, bool]:
        """Where the controller is to act: ``bool[*B, 1]``, and whether it does anywhere / everywhere."""
        shape = (*tensordict.batch_size, 1)
        if not self.per_episode and self.competence is None:
            flags = self.selector.draws(tensordict.batch_size.numel())
            some, every = any(flags), all(flags)
            device = tensordict.device
            on = {} if device is None or device.type == "cpu" else {"device": device}  # 2x cheaper without
            if every or not some:  # every step with one env: a fill is 3x cheaper than a tensor of a list
                use = (torch.ones if every else torch.zeros)(shape, dtype=torch.bool, **on)
            else:
                use = torch.tensor(flags, dtype=torch.bool, **on).reshape(shape)
            return use, some, every
        draw = self.selector.sample(shape, device=tensordict.device)
        if self.per_episode:
            starts = tensordict.get(self.init_key, None)
            if starts is None:
                raise KeyError(f"per-episode mixing needs {self.init_key!r} marking each episode's first step: "
                               f"append torchrl.envs.InitTracker() to the env")
            if self._episode_draw is None or self._episode_draw.shape != draw.shape:
                # The first call (or a new batch shape): every env starts a fresh episode draw.
                self._episode_draw = draw
            else:
                self._episode_draw = torch.where(starts.reshape(draw.shape), draw, self._episode_draw)
            draw = self._episode_draw.clone()
        if self.competence is not None:
            competence = self.competence(tensordict).get(self.competence.out_keys[0])
            draw = draw & (torch.rand_like(competence) < competence)
        return draw, bool(draw.any()), bool(draw.all())
