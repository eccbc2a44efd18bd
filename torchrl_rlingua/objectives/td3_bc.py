"""RLingua's online TD3 + imitation loss."""
from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.utils import NestedKey
from torchrl.objectives import TD3Loss
from torchrl.objectives.value import TD0Estimator

from .imitation import RELABELLED, action_mse, both, imitation_mse, original_goal_mask, times


def _declared_out_keys(cls) -> list:
    """``cls``'s class-level ``out_keys``. tensordict turns that list into a property (keeping the
    list as ``_out_keys``) when the first instance is built, so read whichever is there."""
    keys = cls.__dict__.get("out_keys")
    return list(cls._out_keys if keys is None or isinstance(keys, property) else keys)


class BoundedTD0Estimator(TD0Estimator):
    """TD(0) targets clamped to ``target_range`` ``(low, high)``: the range of returns the rewards allow, as
    HER's ``clip_return`` (Andrychowicz et al. 2017). A critic whose targets bootstrap from its own
    overestimates cannot climb past it."""

    target_range: tuple[float, float]

    def value_estimate(self, tensordict, *args, **kwargs):
        return super().value_estimate(tensordict, *args, **kwargs).clamp(*self.target_range)


class TD3BCLoss(TD3Loss):
    """TD3 with RLingua's imitation term (Chen et al. 2024, Algorithm 1).

    .. note::
        Not :class:`torchrl.objectives.TD3BCLoss`: that is Fujimoto & Gu's *offline* TD3+BC
        (behaviour cloning on the same dataset batch, Q normalised by its mean magnitude). This
        is the online RLingua loss: TD3 on the policy's own transitions (R_RL) plus imitation of
        the LLM controller on its transitions (R_LLM), two different batches.

    Losses, for an RL batch ``td`` ``[B]`` and a controller batch ``td["controller"]`` ``[N]``:

    * ``loss_qvalue``: TD3's clipped double-Q loss on the RL batch only (the paper), or on both
      batches concatenated when ``critic_uses_controller_data=True``.
    * ``loss_actor``: TD3's actor term ``−Q₁(s, π(s))`` on the RL batch.
    * ``loss_imitation``: ``lambda_im · mean ‖π(s) − a_ctrl‖²`` on the controller batch (0 when
      the nested batch is absent or empty). Its gradient reaches the actor only. Rows whose goal
      hindsight relabelling replaced (``("her", "relabelled")``) are left out of the mean: the
      controller's action answers the goal it was collected with. With ``lambda_label > 0`` it
      also holds ``lambda_label · mean ‖π(s) − label(s)‖²`` on the RL batch, where the collector
      labelled the policy's own steps with the controller's action (``label_key`` of
      :class:`~torchrl_rlingua.collectors.LLMMixedCollector`; DAgger-style, not in the paper).

    ``forward`` returns the three separately; their sum is the full objective (TorchRL trainers
    sum every ``loss_*`` entry). :meth:`actor_loss` returns ``loss_actor + loss_imitation``, so
    TorchRL's ``TD3OptimizationStepper`` and plain ``value_loss``/``actor_loss`` loops work unchanged;
    :class:`~torchrl.objectives.SoftUpdate` and ``make_value_estimator`` are TD3Loss's own.

    Early training: when the RL buffer is still empty there is no RL batch to give;
    :func:`torchrl_rlingua.objectives.sample_mixed_batch` then draws the RL batch from the
    controller buffer (off-policy data is valid for the critic), and leaves out the controller
    batch while the controller buffer is empty.

    Args:
        actor_network, qvalue_network, action_spec, **td3_kwargs: as :class:`~torchrl.objectives.TD3Loss`.
        lambda_im: weight of the imitation term (the paper's λ_IM = 1.0).
        critic_uses_controller_data: also train the critics on the controller batch.
        q_filter: imitate only where the first critic rates the controller's action above the
            policy's (Nair et al. 2018's Q-filter; not in the RLingua paper), so the imitation
            term stops holding the policy back where it has surpassed the controller. It gates
            the labels on the RL batch the same way, row by row: ``Q₁(s, label) > Q₁(s, π(s))``.
        lambda_label: weight of imitating the controller's labels on the RL batch (0: off).
        lambda_residual: weight of ``mean ‖π(s)‖²`` on the RL batch, for a policy that is a correction
            of a controller (:meth:`residual_loss`; counted in ``loss_imitation``; 0: off).
        normalize_q: divide the actor term by the batch's mean ``|Q₁(s, π(s))|`` (detached), as
            Fujimoto & Gu's TD3+BC does with α = 1: the RL term then has unit scale and
            ``lambda_im``/``lambda_label`` weigh imitation against it whatever the returns' scale
            (with sparse rewards of −1 and γ = 0.975, |Q| reaches ~40). Not in the RLingua paper.
        action_weights: ``[A]`` weights of each action dimension's squared error in the imitation
            and label terms (default: all 1). E.g. ``(1, 1, 1, 100)`` on PandaStack, whose
            controller holds a cube with finger commands of a few hundredths. Not in the paper.
        imitate_successes: imitate only the controller's steps of episodes that were solved
            (``tensor_keys.episode_success`` on the controller batch, written by the collector's
            router with ``outcome_key``): an imperfect controller's failures (a cube knocked off the
            table) are left to the critic instead of being copied. Not in the paper.
        label_failures: apply the labels only to the policy's steps of episodes that were *not* solved
            (``tensor_keys.episode_success`` on the RL batch, as for ``imitate_successes``): where the
            policy's episodes already succeed its own actions are left to the critic, so the labels
            fade as the policy gets better and return wherever it fails again. Not in the paper.
        q_target_range: ``(low, high)``: clamp the critics' TD(0) targets to it (see
            :class:`BoundedTD0Estimator`), e.g. ``(0, 1)`` where the only reward is 1 at the success
            that ends the episode, ``(-1 / (1 - gamma), 0)`` for rewards of -1 per step until
            success. None: unbounded (the paper, TD3). Not in the paper.

    Row weights from the data: where a batch holds ``tensor_keys.controller_weight`` (``f32[N, 1]``,
    e.g. the controller's competence ``C(s)`` that :class:`~torchrl_rlingua.collectors.ControllerMixer`
    writes with the ``competence`` schedule) each imitation and label row's error is scaled by it
    (times the Q-filter's 0/1 where that is on). Absent: weight 1.

    Keys (``set_keys``): TD3Loss's, plus ``controller="controller"`` (the nested batch),
    ``controller_action="action"`` (the controller's action inside it) and
    ``relabelled=("her", "relabelled")`` (the hindsight flag; absent means no row was relabelled),
    ``controller_label="controller_action"`` and ``controller_label_ok="controller_ok"`` (the
    labels on RL-batch rows), ``controller_weight="controller_competence"`` (the rows' weights).
    """

    @dataclass
    class _AcceptedKeys(TD3Loss._AcceptedKeys):
        controller: NestedKey = "controller"
        controller_action: NestedKey = "action"
        relabelled: NestedKey = RELABELLED
        controller_label: NestedKey = "controller_action"
        controller_label_ok: NestedKey = "controller_ok"
        episode_success: NestedKey = "episode_success"
        controller_weight: NestedKey = "controller_competence"

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys
    out_keys = [*_declared_out_keys(TD3Loss), "loss_imitation"]

    def __init__(self, actor_network, qvalue_network, *, action_spec=None, lambda_im: float = 1.0,
                 critic_uses_controller_data: bool = False, q_filter: bool = False, lambda_label: float = 0.0,
                 normalize_q: bool = False, action_weights=None, imitate_successes: bool = False,
                 label_failures: bool = False, q_target_range=None, lambda_residual: float = 0.0, loss_function: str = "l2", **td3_kwargs):
        if q_target_range is not None:
            low, high = (float(v) for v in q_target_range)
            if not low < high:
                raise ValueError(f"q_target_range must be (low, high) with low < high, got {q_target_range}")
            q_target_range = (low, high)
        self.q_target_range = q_target_range  # before TD3Loss builds its value estimator
        super().__init__(actor_network, qvalue_network, action_spec=action_spec,
                         loss_function=loss_function, **td3_kwargs)
        if not (lambda_im >= 0 and lambda_label >= 0 and lambda_residual >= 0):  # NaN too
            raise ValueError(f"lambda_im, lambda_label and lambda_residual must be >= 0, got {lambda_im}, "
                             f"{lambda_label} and {lambda_residual}")
        # Not persistent: follows .to(device) without changing the checkpointed state_dict.
        self.register_buffer("action_weights", self._check_action_weights(action_weights), persistent=False)
        self.lambda_im = float(lambda_im)
        self.lambda_label = float(lambda_label)
        self.lambda_residual = float(lambda_residual)
        self.critic_uses_controller_data = critic_uses_controller_data
        self.q_filter = q_filter
        self.normalize_q = normalize_q
        self.imitate_successes = imitate_successes
        self.label_failures = label_failures

    def make_value_estimator(self, value_type=None, **hyperparams):
        out = super().make_value_estimator(value_type, **hyperparams)
        estimator = getattr(self, "_value_estimator", None)
        if self.q_target_range is not None and estimator is not None:
            if type(estimator) not in (TD0Estimator, BoundedTD0Estimator):
                raise ValueError(f"q_target_range needs TD(0) targets, not {type(estimator).__name__}")
            estimator.__class__ = BoundedTD0Estimator  # the very estimator TD3Loss built, targets clamped
            estimator.target_range = self.q_target_range
        return out

    def _check_action_weights(self, action_weights) -> torch.Tensor | None:
        if action_weights is None:
            return None
        weights = torch.as_tensor(action_weights, dtype=torch.float32, device=self.max_action.device)
        action_dim = self.max_action.shape[-1] if self.max_action.ndim else None
        if weights.ndim != 1 or (action_dim is not None and weights.shape[0] != action_dim) or (weights < 0).any():
            raise ValueError(f"action_weights must be {action_dim} non-negative values (one per action dimension), "
                             f"got {weights.tolist()}")
        return weights

    def _set_in_keys(self):
        super()._set_in_keys()
        self._in_keys = [*self._in_keys, self.tensor_keys.controller]

    def _split(self, tensordict: TensorDictBase) -> tuple[TensorDictBase, TensorDictBase | None]:
        key = self.tensor_keys.controller
        batch = tensordict.get(key, None)
        if batch is not None and batch.shape[0] == 0:
            batch = None
        return tensordict.exclude(key), batch

    def imitation_loss(self, tensordict: TensorDictBase) -> torch.Tensor:
        """``lambda_im · mean ‖π(s) − a_ctrl‖²`` on the nested controller batch (a scalar)."""
        _, batch = self._split(tensordict)
        if batch is None or self.lambda_im == 0:
            return torch.zeros((), device=self.max_action.device)
        weight = times(self._q_filter_weight(batch) if self.q_filter else None, self.data_weight(batch))
        return self.lambda_im * imitation_mse(self.actor_network, self.actor_network_params, batch,
                                              self.tensor_keys.controller_action, weight, self.tensor_keys.relabelled,
                                              self.action_weights, keep=self._successful(batch))

    def _successful(self, batch: TensorDictBase) -> torch.Tensor | None:
        """``bool[N]``: the rows of solved episodes when ``imitate_successes``, else None (all rows)."""
        return self._solved(batch, "imitate_successes", "controller") if self.imitate_successes else None

    def _solved(self, batch: TensorDictBase, option: str, which: str) -> torch.Tensor:
        solved = batch.get(self.tensor_keys.episode_success, None)
        if solved is None:
            raise KeyError(f"{option} needs {self.tensor_keys.episode_success!r} on the {which} batch: "
                           f"build the collector with outcome_key=('next', 'success')")
        return solved.reshape(batch.shape[0]).bool()

    def label_mask(self, rl_batch: TensorDictBase) -> torch.Tensor:
        """``bool[B]``: the RL rows the labels apply to: labelled, on their original goal, and (with
        ``label_failures``) of an episode that was not solved."""
        mask = rl_batch.get(self.tensor_keys.controller_label_ok).reshape(rl_batch.shape[0]).bool()
        original = original_goal_mask(rl_batch, self.tensor_keys.relabelled)
        if original is not None:
            mask = mask & original
        if self.label_failures:
            mask = mask & ~self._solved(rl_batch, "label_failures", "RL")
        return mask

    def label_loss(self, rl_batch: TensorDictBase, actions: torch.Tensor | None = None) -> torch.Tensor:
        """``lambda_label · mean ‖π(s) − label(s)‖²`` over the labelled RL rows (0 without labels).

        ``actions`` (``[B, A]``): π(s) on ``rl_batch`` when the caller already computed it.
        """
        label = rl_batch.get(self.tensor_keys.controller_label, None)
        if self.lambda_label == 0 or label is None:
            return torch.zeros((), device=self.max_action.device)
        if actions is None:
            with self.actor_network_params.to_module(self.actor_network, preserve_module_state=False):
                obs = rl_batch.select(*self.actor_network.in_keys, strict=False).clone(False)
                actions = self.actor_network(obs).get(self.tensor_keys.action)
        mask = self.label_mask(rl_batch)
        weight = times(self._prefers_demo(rl_batch, label, actions.detach()) if self.q_filter else None,
                       self.data_weight(rl_batch))
        return self.lambda_label * action_mse(actions, label, weight, mask=mask, dim_weights=self.action_weights)

    def data_weight(self, batch: TensorDictBase) -> torch.Tensor | None:
        """``f32[N]``: the rows' imitation weights held by the data (``tensor_keys.controller_weight``), or None."""
        weight = batch.get(self.tensor_keys.controller_weight, None)
        return None if weight is None else weight.reshape(batch.shape[0]).to(self.max_action.dtype)

    @torch.no_grad()
    def _q_filter_weight(self, batch: TensorDictBase) -> torch.Tensor:
        """``[N]`` 1.0 where the first critic rates the controller's action above the policy's, else 0."""
        with self.actor_network_params.to_module(self.actor_network, preserve_module_state=False):
            policy_td = self.actor_network(batch.select(*self.actor_network.in_keys, strict=False).clone())
        return self._prefers_demo(batch, batch.get(self.tensor_keys.controller_action),
                                  policy_td.get(self.tensor_keys.action))

    @torch.no_grad()
    def _prefers_demo(self, batch: TensorDictBase, demo: torch.Tensor, policy: torch.Tensor) -> torch.Tensor:
        """``[N]`` 1.0 where ``Q₁(s, demo) > Q₁(s, policy)`` on ``batch``'s states (``demo``, ``policy``: ``[N, A]``)."""
        states = batch.select(*self.qvalue_network.in_keys, strict=False).exclude(self.tensor_keys.action)
        candidates = torch.stack([states, states.clone(False)], 0)
        candidates.set(self.tensor_keys.action, torch.stack([demo, policy], 0))
        q = self._vmap_qvalue_network00(candidates.unsqueeze(0).expand(self.num_qvalue_nets, *candidates.shape),
                                        self._cached_detach_qvalue_network_params)
        q1 = q.get(self.tensor_keys.state_action_value)[0].squeeze(-1)  # [2, N]: demo, policy
        return (q1[0] > q1[1]).float()

    def actor_loss(self, tensordict: TensorDictBase) -> tuple[torch.Tensor, dict]:
        """TD3's actor term on the RL batch plus the imitation term; ``loss_imitation`` in the metadata.

        Same value and gradients as ``TD3Loss.actor_loss(rl_batch) + imitation_loss(td)``, computed
        leaner: one actor call on both batches concatenated (``[B + N]``), and only the first critic
        (``TD3Loss`` also runs the second one and discards it).
        """
        rl_batch, ctrl_batch = self._split(tensordict)
        loss, metadata, imitation, label = self._fused_actor_loss(rl_batch, ctrl_batch)
        loss = self._maybe_normalize_q(loss, metadata)
        metadata["loss_imitation"] = (imitation + label).detach()
        metadata["loss_label"] = label.detach()
        return loss + imitation + label, metadata

    def _maybe_normalize_q(self, loss: torch.Tensor, metadata: dict) -> torch.Tensor:
        if not self.normalize_q:
            return loss
        q1 = metadata["state_action_value_actor"][0]  # [B]; TD3Loss's path holds both critics' values
        return loss / q1.abs().mean().clamp_min(1e-6)

    def _fused_actor_loss(self, rl_batch: TensorDictBase, ctrl_batch: TensorDictBase | None):
        obs_keys = self.actor_network.in_keys
        n_rl = rl_batch.shape[0]
        use_ctrl = ctrl_batch is not None and self.lambda_im > 0
        obs = rl_batch.select(*obs_keys, strict=False)
        if use_ctrl:
            obs = torch.cat([obs, ctrl_batch.select(*obs_keys, strict=False)], 0)
        else:
            obs = obs.clone(False)
        with self.actor_network_params.to_module(self.actor_network, preserve_module_state=False):
            actions = self.actor_network(obs).get(self.tensor_keys.action)
        policy_td = rl_batch.select(*self.qvalue_network.in_keys, strict=False).clone(False)
        policy_td.set(self.tensor_keys.action, actions[:n_rl])
        with self._cached_detach_qvalue_network_params[0].to_module(self.qvalue_network,
                                                                     preserve_module_state=False):
            q1 = self.qvalue_network(policy_td).get(self.tensor_keys.state_action_value).squeeze(-1)
        weights = self._maybe_get_priority_weight(rl_batch)
        loss = self._reduce_loss(-q1, tensordict=rl_batch, weights=weights)
        imitation = torch.zeros((), device=loss.device)
        if use_ctrl:
            mask = both(original_goal_mask(ctrl_batch, self.tensor_keys.relabelled), self._successful(ctrl_batch))
            demo = ctrl_batch.get(self.tensor_keys.controller_action)
            weight = times(self._prefers_demo(ctrl_batch, demo, actions[n_rl:].detach()) if self.q_filter else None,
                           self.data_weight(ctrl_batch))
            imitation = self.lambda_im * action_mse(actions[n_rl:], demo, weight, mask=mask,
                                                    dim_weights=self.action_weights)
        imitation = imitation + self.residual_loss(actions[:n_rl])
        label = self.label_loss(rl_batch, actions[:n_rl])
        return loss, {"state_action_value_actor": q1.detach().unsqueeze(0)}, imitation, label

    def residual_loss(self, actions: torch.Tensor) -> torch.Tensor:
        """``lambda_residual · mean ‖π(s)‖²`` over the RL batch's actions ``[B, A]`` (0 when off).

        For a policy that is a correction of a controller (``ControllerResidual``), 0 *is* the
        controller's action, so this is TD3+BC's behaviour term with the controller as the behaviour:
        the correction grows only where the critic's gain outweighs it."""
        if self.lambda_residual == 0:
            return torch.zeros((), device=self.max_action.device)
        return self.lambda_residual * action_mse(actions, torch.zeros_like(actions), None,
                                                 dim_weights=self.action_weights)

    def value_loss(self, tensordict: TensorDictBase) -> tuple[torch.Tensor, dict]:
        """TD3's critic loss on the RL batch (plus the controller batch when configured)."""
        rl_batch, ctrl_batch = self._split(tensordict)
        if not (self.critic_uses_controller_data and ctrl_batch is not None):
            return super().value_loss(rl_batch)
        keys = [k for k in rl_batch.keys(True, True) if k in ctrl_batch.keys(True, True)]
        both = torch.cat([rl_batch.select(*keys), ctrl_batch.select(*keys)], 0)
        loss, metadata = super().value_loss(both)
        metadata["td_error"] = metadata["td_error"][..., : rl_batch.shape[0]]
        return loss, metadata

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        rl_batch, _ = self._split(tensordict)
        loss_actor, metadata_actor = TD3Loss.actor_loss(self, rl_batch)
        loss_actor = self._maybe_normalize_q(loss_actor, metadata_actor)
        loss_imitation = self.imitation_loss(tensordict) + self.label_loss(rl_batch)
        if self.lambda_residual:
            with self.actor_network_params.to_module(self.actor_network, preserve_module_state=False):
                actions = self.actor_network(rl_batch.select(*self.actor_network.in_keys, strict=False).clone(False))
            loss_imitation = loss_imitation + self.residual_loss(actions.get(self.tensor_keys.action))
        loss_qvalue, metadata_value = self.value_loss(tensordict)
        tensordict.set(self.tensor_keys.priority, metadata_value.pop("td_error").detach().max(0)[0])
        return TensorDict(loss_actor=loss_actor, loss_qvalue=loss_qvalue, loss_imitation=loss_imitation,
                          **metadata_actor, **metadata_value)
