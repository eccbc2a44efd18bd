"""`TD3Learner`: RLingua's gradient updates from the two replay buffers."""
from __future__ import annotations

import time
from typing import Optional

import torch
from torchrl.data import ReplayBuffer
from torchrl.objectives import SoftUpdate

from ..averaging import WeightAverage
from ..objectives import TD3BCLoss, sample_mixed_batch
from .compiled import CompiledTD3Update


class TD3Learner:
    """Per update: the critics on an RL batch (with a controller batch nested, see
    :func:`~torchrl_rlingua.objectives.sample_mixed_batch`); every ``policy_delay`` updates, the actor
    (TD3 term + imitation), the target networks and the optional evaluation average.

    ``updates`` counts critic updates across resumes (it is saved in the run's progress).

    ``compile=True`` computes the two losses with :class:`~.compiled.CompiledTD3Update` (compiled
    functions of the same parameters; same values and gradients). The optimisers, ``target_update``
    and every checkpointed state stay as they are, so a run can switch between eager and compiled
    on resume. A dict instead of True gives ``CompiledTD3Update``'s keyword arguments (``warmup``,
    ``torch.compile`` options such as ``backend``).

    ``sample_ahead`` draws the batches of that many consecutive updates in one buffer sample
    (:meth:`batches`). That keeps the law of one sample per update only for samplers that draw rows
    i.i.d. with replacement (TorchRL's default ``RandomSampler``, which ``rlingua train`` builds), not
    for prioritised or without-replacement samplers, hence the default 1.
    """

    def __init__(self, loss: TD3BCLoss, optim_actor: torch.optim.Optimizer, optim_critic: torch.optim.Optimizer,
                 target_update: SoftUpdate, *, batch_size: int, policy_delay: int,
                 average: Optional[WeightAverage] = None, updates: int = 0,
                 device: torch.device | str = "cpu", compile: bool | dict = False, sample_ahead: int = 1):
        if sample_ahead < 1:
            raise ValueError(f"sample_ahead must be >= 1, got {sample_ahead}")
        self.loss, self.target_update, self.average = loss, target_update, average
        self.optim_actor, self.optim_critic = optim_actor, optim_critic
        self.batch_size, self.policy_delay, self.sample_ahead = batch_size, policy_delay, sample_ahead
        self.updates = updates
        self.device = torch.device(device)
        self.compiled = None
        if compile:
            self.compiled = CompiledTD3Update(loss, **(compile if isinstance(compile, dict) else {}))
        self._losses = loss if self.compiled is None else self.compiled

    def batches(self, rl_buffer: ReplayBuffer, llm_buffer: ReplayBuffer, n: int):
        """``n`` batches ``[batch_size]`` on the learner's device, drawn ``sample_ahead`` at a time: one
        buffer sample of ``batch_size × k`` rows, sliced. Rows are drawn i.i.d. (with replacement) from
        buffers that do not change meanwhile, so the batches have the law of one sample each."""
        size = self.batch_size
        for first in range(0, n, self.sample_ahead):
            k = min(self.sample_ahead, n - first)
            drawn = sample_mixed_batch(rl_buffer, llm_buffer, size * k)
            if drawn.device != self.device:
                drawn = drawn.to(self.device, non_blocking=True)
            for i in range(k):
                yield drawn[i * size:(i + 1) * size] if k > 1 else drawn

    def update(self, rl_buffer: ReplayBuffer, llm_buffer: ReplayBuffer, n: int, *, train_actor: bool = True) -> dict:
        """``n`` updates; returns the last losses as floats (``loss_qvalue``, and once the actor has
        stepped ``loss_actor_total``, ``loss_imitation``, ``loss_label``).

        ``train_actor=False``: the critics (and the target networks) only, the actor left as it is
        (a critic burn-in)."""
        metrics = {}
        for td in self.batches(rl_buffer, llm_buffer, n):
            compiling = self.compiled is not None and not self.compiled.ready
            started = time.perf_counter() if compiling else 0.0
            loss_q, _ = self._losses.value_loss(td)
            self.optim_critic.zero_grad()
            loss_q.backward()
            self.optim_critic.step()
            self.updates += 1
            if self.updates % self.policy_delay == 0:
                if train_actor:
                    loss_a, meta = self._losses.actor_loss(td)
                    self.optim_actor.zero_grad()
                    loss_a.backward()
                    self.optim_actor.step()
                    metrics.update(loss_actor_total=loss_a, loss_imitation=meta["loss_imitation"],
                                   loss_label=meta["loss_label"])
                self.target_update.step()
                if self.average is not None and train_actor:
                    self.average.update(self.loss.actor_network_params)
            metrics["loss_qvalue"] = loss_q
            if compiling:
                self.compiled.compile_seconds += time.perf_counter() - started
        return {k: float(v.detach()) for k, v in metrics.items()}
