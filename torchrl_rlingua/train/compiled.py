"""`CompiledTD3Update`: the critic and actor losses of :class:`~torchrl_rlingua.objectives.TD3BCLoss` as
``torch.compile``-d functions of plain tensors (issue 25 §2).

Compiling the loss object itself does not work with TorchRL 0.15: its critic loop re-registers
TensorDict pytree nodes on every call and the recompilation limit is hit (43 ms per update). Here
the compiled functions never see a TensorDict or the loss module. Each call reads the loss's
parameters (``loss.actor_network_params`` & co., the very ``nn.Parameter`` objects the optimisers
hold and the targets ``SoftUpdate`` lerps) and the batch's entries as tensors, and runs the
networks with :func:`torch.func.functional_call`, the way LeanRL's compiled TD3 runs its critics
from a parameter TensorDict. So nothing about the run's state changes: the optimisers stay
``torch.optim`` (backward and ``step`` run outside the compiled code), ``SoftUpdate`` still
updates the target parameters in place, and checkpoints (``loss.state_dict()``, the optimisers')
are the same whether a run trains eager or compiled, so either can resume the other.

What can vary during a run is an argument, not a constant of the graph: ``lambda_im`` and
``lambda_label`` are read from the loss at every call and passed as 0-d tensors, so a schedule that
changes them takes effect at once and recompiles nothing. The target-policy smoothing noise is
drawn outside the compiled code, with the same ``torch.randn_like`` call as ``TD3Loss.value_loss``,
so a seeded compiled run draws the same random numbers as the eager one.

Like TorchRL's ``compile_with_warmup`` (sota-implementations/td3), the first ``warmup`` calls of
each function run uncompiled. Expect little from compiling on a CPU: the matmuls are the same
oneDNN/MKL kernels, what goes is the Python around them (see ``README.md``, "Compiled update").

Inductor compiles with :class:`RecomputeBoolMasks` as its partitioner: no boolean tensor is saved
for the backward pass. Left to itself, the partitioner saves the critic's ReLU masks (``x <= 0``,
one byte per element) in the actor's graph, where the critic's weights need no gradient. Inductor's
AVX2 code writes such masks about 30× slower than it writes floats (on the AMD EPYC, 1.6 ms for a
[256, 400] mask against 51 µs for a ReLU), which made the compiled actor step 1.7× slower than the
eager one (15.2 ms against 9.0 ms; ``benchmarks/bool_mask_kernels.py``, docs/speed.md).
"""
from __future__ import annotations

import functools
from typing import Callable, Optional

import torch
from tensordict import TensorDictBase
from torch._functorch.partitioners import min_cut_rematerialization_partition
from torch._inductor.custom_graph_pass import CustomPartitionerFn
from torch.func import functional_call
from torch.utils.checkpoint import CheckpointPolicy
from torchrl.objectives.utils import distance_loss
from torchrl.objectives.value import TD0Estimator

from ..objectives import TD3BCLoss
from ..objectives.imitation import both, times


def _module_params(params: TensorDictBase) -> dict[str, torch.Tensor]:
    """``{"mlp.0.weight": tensor, ...}``: a loss's parameter TensorDict keyed as the wrapped module's names."""
    out = {}
    for key, value in params.items(True, True):
        key = (key,) if isinstance(key, str) else key
        if key[0] != "module":
            raise NotImplementedError(f"CompiledTD3Update needs TensorDictModule networks, found parameter {key}")
        out[".".join(key[1:])] = value
    return out


class RecomputeBoolMasks(CustomPartitionerFn):
    """Inductor's min-cut partitioner with every boolean-valued op recomputed in the backward pass,
    so that only float tensors are saved between the forward and backward graphs.

    The masks are then rebuilt inside the fused backward kernels from the float activations they
    come from (a ReLU's output), which the backward saves instead: 4 bytes per element instead of 1,
    no extra kernel. Installed by :class:`CompiledTD3Update` as ``torch.compile(options=
    {"custom_partitioner_fn": RecomputeBoolMasks()})``; see the module's docstring for why.
    """

    def __call__(self, gm, joint_inputs, **kwargs):
        for node in gm.graph.nodes:
            value = node.meta.get("val")
            if node.op == "call_function" and isinstance(value, torch.Tensor) and value.dtype == torch.bool:
                node.meta["recompute"] = CheckpointPolicy.MUST_RECOMPUTE
        return min_cut_rematerialization_partition(gm, joint_inputs, **kwargs)

    def uuid(self):
        return "torchrl_rlingua.RecomputeBoolMasks.v1"


class _Warm:
    """``fn`` itself for the first ``warmup`` calls, then ``torch.compile(fn, **kwargs)``."""

    def __init__(self, fn: Callable, warmup: int, **compile_kwargs):
        self.fn, self.warmup, self.compile_kwargs = fn, warmup, compile_kwargs
        self.calls, self.compiled = 0, None

    def __call__(self, *args):
        self.calls += 1
        if self.calls <= self.warmup:
            return self.fn(*args)
        if self.compiled is None:
            self.compiled = torch.compile(self.fn, **self.compile_kwargs)
        return self.compiled(*args)


def _original(batch: TensorDictBase, key) -> Optional[torch.Tensor]:
    """``bool[N]``, True where the row kept its goal (None: the batch has no hindsight flag)."""
    relabelled = batch.get(key, None)
    return None if relabelled is None else ~relabelled.reshape(batch.shape[0]).bool()


def _mse(pred, target, dim_weights, weight=None, mask=None):
    """:func:`~torchrl_rlingua.objectives.imitation.action_mse`, written out for the compiled graph."""
    error = (pred - target).pow(2)
    error = (error if dim_weights is None else error * dim_weights).sum(-1)
    if weight is not None:
        error = error * weight
    if mask is None:
        return error.mean()
    return torch.where(mask, error, torch.zeros_like(error)).sum() / mask.sum().clamp_min(1)


class CompiledTD3Update:
    """``value_loss(td)`` and ``actor_loss(td)`` of a :class:`TD3BCLoss`, same values and gradients,
    computed by compiled functions of the loss's parameters and the batch's tensors.

    A drop-in for the loss in :class:`~torchrl_rlingua.train.learner.TD3Learner`: call
    ``.backward()`` on what they return and step the loss's optimisers as usual. ``value_loss``
    returns ``(loss, {})``; ``actor_loss`` returns ``(loss, metadata)`` with ``loss_imitation``,
    ``loss_label`` and ``state_action_value_actor`` as :meth:`TD3BCLoss.actor_loss`.

    Supported: everything the training CLI configures (``critic_uses_controller_data``,
    ``q_filter``, ``normalize_q``, ``lambda_label``, ``action_weights``, ``imitate_successes``,
    ``label_failures``, ``q_target_range``, HER flags, row weights held by the data (``controller_weight``), bf16 autocast inside the networks, a shared
    :class:`~torchrl_rlingua.models.InputNormalizer`). A batch the
    functions do not cover (prioritised-replay weights, a loss mask, ``steps_to_next_obs``) goes
    to the loss's own eager methods; ``fallbacks`` counts those calls. Read at every call: the
    parameters, ``lambda_im`` and ``lambda_label`` (as tensors: the ``trust`` schedule's changes,
    down to 0, recompile nothing), ``critic_uses_controller_data``, ``imitate_successes``, ``label_failures``, gamma
    and the action bounds; read once, here: the keys,
    ``q_filter``, ``normalize_q``, ``q_target_range``, ``policy_noise``, ``noise_clip`` and ``loss_function``.
    ``state_action_value_actor`` holds the first critic's values only (as the loss's fused path).

    TorchDynamo caches compiled code per function, at most ``torch._dynamo.config.recompile_limit``
    (8) variants: one instance per process (a training run) is the intended use; call
    ``torch._dynamo.reset()`` before building many in one process (tests do). Inductor's CPU
    backend needs a C++ compiler; it caches what it built on disk, so only a machine's first
    compile is slow (~1 min, then seconds).

    Args:
        loss: the loss (after ``make_value_estimator`` and ``.to(device)``), with TD0 targets.
        warmup: uncompiled calls of each function before compiling (TorchRL's compile_with_warmup).
        **compile_kwargs: for :func:`torch.compile` (default ``fullgraph=True``, ``dynamic=False``, and
            with inductor ``options={"custom_partitioner_fn": RecomputeBoolMasks()}``).

    Raises:
        NotImplementedError: a loss configuration the compiled functions do not reproduce.
    """

    def __init__(self, loss: TD3BCLoss, *, warmup: int = 1, **compile_kwargs):
        if not isinstance(loss.value_estimator, TD0Estimator) or loss.value_estimator.average_rewards:
            raise NotImplementedError("CompiledTD3Update computes TD(0) targets: use loss.make_value_estimator(gamma=...)")
        if not (loss.delay_actor and loss.delay_qvalue):
            raise NotImplementedError("CompiledTD3Update needs target networks (delay_actor=delay_qvalue=True)")
        if loss.lambda_residual:
            raise NotImplementedError("CompiledTD3Update does not compute the residual penalty (lambda_residual)")
        if loss.reduction != "mean":
            raise NotImplementedError(f"CompiledTD3Update reduces by the mean, the loss by {loss.reduction!r}")
        self.loss = loss
        keys = loss.tensor_keys
        self._actor_in = list(loss.actor_network.in_keys)
        self._critic_in = list(loss.qvalue_network.in_keys)
        if list(loss.actor_network.out_keys) != [keys.action] or \
                list(loss.qvalue_network.out_keys) != [keys.state_action_value]:
            raise NotImplementedError("CompiledTD3Update needs an actor writing the action and a critic writing "
                                      "state_action_value, one output each")
        estimator_keys = loss.value_estimator.tensor_keys
        self._reward, self._terminated = ("next", estimator_keys.reward), ("next", estimator_keys.terminated)
        self._done = ("next", estimator_keys.done)
        self._skip_keys = [*loss._loss_mask_keys(), estimator_keys.steps_to_next_obs]
        self.fallbacks = 0
        #: Seconds of the updates that compiled (measured by TD3Learner; the warm-up ones included).
        self.compile_seconds = 0.0
        options = {"fullgraph": True, "dynamic": False, **compile_kwargs}
        if options.get("backend", "inductor") == "inductor":
            options["options"] = {"custom_partitioner_fn": RecomputeBoolMasks(), **options.get("options", {})}
        actor, critic = loss.actor_network.module, loss.qvalue_network.module
        self._value = _Warm(functools.partial(
            _value_loss, actor, critic, self._critic_in.index(keys.action), loss.num_qvalue_nets, float(loss.policy_noise),
            float(loss.noise_clip), loss.loss_function, loss.q_target_range), warmup, **options)
        self._actor = _Warm(functools.partial(
            _actor_loss, actor, critic, self._critic_in.index(keys.action), bool(loss.q_filter), bool(loss.normalize_q)),
            warmup, **options)

    # -- what the functions read --------------------------------------------------------------------
    def _eager_only(self, td: TensorDictBase) -> bool:
        if any(td.get(k, None) is not None for k in self._skip_keys) or self.loss._maybe_get_priority_weight(td) is not None:
            self.fallbacks += 1
            return True
        return False

    def _scalar(self, value: float) -> torch.Tensor:
        return torch.tensor(float(value), dtype=torch.float32, device=self.loss.max_action.device)

    @property
    def ready(self) -> bool:
        """Both functions have run compiled once (their forward and backward graphs are built)."""
        return all(f.calls > f.warmup for f in (self._value, self._actor))

    @property
    def compiled_calls(self) -> int:
        """Calls that ran compiled code (both functions, warm-up excluded)."""
        return sum(max(0, f.calls - f.warmup) for f in (self._value, self._actor))

    # -- the losses ---------------------------------------------------------------------------------
    def value_loss(self, tensordict: TensorDictBase) -> tuple[torch.Tensor, dict]:
        """:meth:`TD3BCLoss.value_loss`'s loss (the critics' TD(0) loss), from the compiled function."""
        loss = self.loss
        rl_batch, ctrl_batch = loss._split(tensordict)
        if self._eager_only(rl_batch):
            return loss.value_loss(tensordict)
        get = rl_batch.get
        if loss.critic_uses_controller_data and ctrl_batch is not None:
            def get(key, *default):  # noqa: E306 - both batches, as TD3BCLoss.value_loss concatenates them
                first = rl_batch.get(key, *default)
                return first if first is None else torch.cat([first, ctrl_batch.get(key)], 0)
        action = get(loss.tensor_keys.action)
        noise = torch.randn_like(action)  # as TD3Loss.value_loss draws it, before anything else
        terminated = get(self._terminated, None)
        if terminated is None:
            terminated = get(self._done)
        value = self._value(
            _module_params(loss.qvalue_network_params), _module_params(loss.target_actor_network_params),
            _module_params(loss.target_qvalue_network_params), tuple(get(k) for k in self._critic_in),
            tuple(get(("next", k)) for k in self._actor_in), noise, get(self._reward), terminated,
            loss.value_estimator.gamma, loss.min_action, loss.max_action)
        return value, {}

    def actor_loss(self, tensordict: TensorDictBase) -> tuple[torch.Tensor, dict]:
        """:meth:`TD3BCLoss.actor_loss`: TD3's actor term + imitation + labels, from the compiled function."""
        loss, keys = self.loss, self.loss.tensor_keys
        rl_batch, ctrl_batch = loss._split(tensordict)
        if self._eager_only(rl_batch):
            return loss.actor_loss(tensordict)
        ctrl_obs = ctrl_action = ctrl_original = ctrl_critic = ctrl_weight = None
        if ctrl_batch is not None:
            ctrl_weight = loss.data_weight(ctrl_batch)
            ctrl_obs = tuple(ctrl_batch.get(k) for k in self._actor_in)
            ctrl_action = ctrl_batch.get(keys.controller_action)
            ctrl_original = both(_original(ctrl_batch, keys.relabelled), loss._successful(ctrl_batch))
            if loss.q_filter:
                ctrl_critic = tuple(ctrl_batch.get(k) for k in self._critic_in if k != keys.action)
        label = label_mask = None
        if rl_batch.get(keys.controller_label, None) is not None:  # even at lambda_label = 0: no recompiling
            label = rl_batch.get(keys.controller_label)
            label_mask = loss.label_mask(rl_batch)
        total, imitation_and_label, label_term, q1 = self._actor(
            _module_params(loss.actor_network_params), _module_params(loss.qvalue_network_params),
            tuple(rl_batch.get(k) for k in self._actor_in),
            tuple(rl_batch.get(k) for k in self._critic_in if k != keys.action),
            ctrl_obs, ctrl_critic, ctrl_action, ctrl_original, ctrl_weight, label, label_mask, loss.data_weight(rl_batch),
            self._scalar(loss.lambda_im), self._scalar(loss.lambda_label), loss.action_weights)
        metadata = {"state_action_value_actor": q1.unsqueeze(0), "loss_imitation": imitation_and_label,
                    "loss_label": label_term}
        return total, metadata


def _call(module, params: dict, inputs) -> torch.Tensor:
    return functional_call(module, params, tuple(inputs))


def _with_action(inputs: tuple, position: int, action: torch.Tensor) -> list:
    """The critic's inputs: ``inputs`` (its in_keys but the action) with ``action`` put at ``position``."""
    out = list(inputs)
    out.insert(position, action)
    return out


def _value_loss(actor, critic, action_at: int, n_critics: int, policy_noise: float, noise_clip: float,
                loss_function: str, target_range, critic_params, target_actor, target_critic,
                critic_inputs: tuple, next_obs: tuple, noise, reward, terminated, gamma, min_action, max_action):
    """TD3's clipped double-Q loss (``TD3Loss.value_loss`` with TD(0) targets), on plain tensors."""
    noise = (noise * policy_noise).clamp(-noise_clip, noise_clip)
    with torch.no_grad():
        next_action = (_call(actor, target_actor, next_obs) + noise).clamp(min_action, max_action)
        next_inputs = _with_action(next_obs, action_at, next_action)
        next_q = torch.stack([_call(critic, {k: v[i] for k, v in target_critic.items()}, next_inputs)
                              for i in range(n_critics)]).squeeze(-1)
        next_value = next_q.min(0)[0].unsqueeze(-1)
        target = (reward + gamma * (~terminated).int() * next_value).squeeze(-1)
        if target_range is not None:
            target = target.clamp(*target_range)
    current = torch.stack([_call(critic, {k: v[i] for k, v in critic_params.items()}, critic_inputs)
                           for i in range(n_critics)]).squeeze(-1)
    return distance_loss(current, target.expand_as(current), loss_function=loss_function).sum(0).mean()


def _actor_loss(actor, critic, action_at: int, q_filter: bool, normalize_q: bool, actor_params, critic_params,
                rl_obs: tuple, rl_critic: tuple, ctrl_obs, ctrl_critic, ctrl_action, ctrl_original, ctrl_weight,
                label, label_mask, label_data_weight, lambda_im, lambda_label, dim_weights):
    """``TD3BCLoss.actor_loss`` on plain tensors: one actor call on the RL and controller rows together."""
    n_rl = rl_obs[0].shape[0]
    obs = rl_obs if ctrl_obs is None else tuple(torch.cat([a, b], 0) for a, b in zip(rl_obs, ctrl_obs))
    actions = _call(actor, actor_params, obs)
    first = {k: v[0].detach() for k, v in critic_params.items()}  # the actor's gradient only
    q1 = _call(critic, first, _with_action(rl_critic, action_at, actions[:n_rl])).squeeze(-1)
    loss = (-q1).mean()
    if normalize_q:
        loss = loss / q1.detach().abs().mean().clamp_min(1e-6)
    imitation = torch.zeros((), device=loss.device)
    if ctrl_obs is not None:
        weight = None
        if q_filter:
            with torch.no_grad():
                twice = tuple(torch.cat([c, c], 0) for c in ctrl_critic)
                candidates = torch.cat([ctrl_action, actions[n_rl:].detach()], 0)
                q = _call(critic, first, _with_action(twice, action_at, candidates)).squeeze(-1)
                weight = (q[: ctrl_action.shape[0]] > q[ctrl_action.shape[0]:]).float()
        weight = times(weight, ctrl_weight)
        imitation = lambda_im * _mse(actions[n_rl:], ctrl_action, dim_weights, weight, ctrl_original)
    label_term = torch.zeros((), device=loss.device)
    if label is not None:
        label_weight = None
        if q_filter:
            with torch.no_grad():
                q_label = _call(critic, first, _with_action(rl_critic, action_at, label)).squeeze(-1)
                label_weight = (q_label > q1.detach()).float()
        label_weight = times(label_weight, label_data_weight)
        label_term = lambda_label * _mse(actions[:n_rl], label, dim_weights, label_weight, label_mask)
    return loss + imitation + label_term, (imitation + label_term).detach(), label_term.detach(), q1.detach()
