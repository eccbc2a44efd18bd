"""`LLMMixedCollector`: RLingua's mixed rollouts on any TorchRL collector backend."""
from __future__ import annotations

import inspect
from collections import OrderedDict
from datetime import timedelta
from typing import Callable, Iterator

from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torch import nn
from torchrl.collectors import BaseCollector, Collector
from torchrl.data import ReplayBuffer

from ..controllers.module import ControllerModule
from ..data.her import GoalStore
from .mixer import ControllerMixer
from .router import TransitionRouter
from .selector import DecayingBernoulliSelector


#: How long the learner waits for Ray workers at the weight-sync rendezvous and at each weight push.
RAY_WEIGHT_SYNC_TIMEOUT = timedelta(minutes=10)


def _allow_slow_ray_workers() -> None:
    """Raise TorchRL's 60 s torch.distributed timeout for Ray weight sync (a module constant, read when
    the process group is made): a worker that imports torch, torchrl and a simulator on a loaded
    machine can take longer than that to join, and the learner then fails with ``DistStoreError``."""
    from torchrl.weight_update import _ray

    if getattr(_ray, "_DIST_TIMEOUT", RAY_WEIGHT_SYNC_TIMEOUT) < RAY_WEIGHT_SYNC_TIMEOUT:
        _ray._DIST_TIMEOUT = RAY_WEIGHT_SYNC_TIMEOUT


class PolicyThenMixer(TensorDictModuleBase):
    """``mixer(policy(td))``: what ``TensorDictSequential(policy, mixer)`` computes, without its per-call key
    checks (~40 µs per env step). The two modules sit in ``module`` as ``0`` and ``1``, as in
    ``TensorDictSequential``, so state dicts and collector checkpoints keep their keys.

    When the policy writes nothing but the action (an actor and its exploration noise), the mixer draws
    first and the policy runs only on steps where some env acts with it (:meth:`ControllerMixer.mix`):
    on a step the controller takes alone, the policy's action would be discarded. Steps the policy
    takes, and what is written, are the same as ``mixer(policy(td))``; only the random stream differs.
    """

    def __init__(self, policy: TensorDictModuleBase, mixer: ControllerMixer):
        super().__init__()
        self.module = nn.ModuleList([policy, mixer])
        self.in_keys = list(dict.fromkeys([*policy.in_keys, *(k for k in mixer.in_keys if k not in policy.out_keys)]))
        self.out_keys = list(dict.fromkeys([*policy.out_keys, *mixer.out_keys]))
        self.skips_unused_policy_steps = set(policy.out_keys) <= {mixer.action_key}

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        policy, mixer = self.module
        if self.skips_unused_policy_steps:
            return mixer.mix(tensordict, policy)
        return mixer(policy(tensordict))


class LLMMixedCollector(BaseCollector):
    """Collects with ``policy`` or, with probability ``selector.p`` per env step, with ``controller``.

    The controller's transitions go to ``llm_buffer`` (the paper's R_LLM) and the policy's to
    ``rl_buffer`` (R_RL); every transition also carries ``"from_controller" bool[..., 1]``.
    Iteration yields the collected batches (shape ``[*env_batch, T]``, as the wrapped TorchRL
    collector yields them) after they have been routed, so stock trainers and plain loops both work.
    Don't also give the batches to a trainer's replay-buffer hook: they are already stored.

    Internally the policy becomes ``PolicyThenMixer(policy, ControllerMixer(controller, selector))``
    and runs in a stock :class:`torchrl.collectors.Collector`, so ``backend=``,
    ``num_collectors=`` and every other ``Collector`` keyword work; routing happens in the main process.

    Decay of p: with the in-process backend p decays after every env step, exactly as in the
    paper. With multi-process or Ray collection (``backend="process"|"ray", num_collectors=N``)
    the workers' p is refreshed once per batch (the main-process selector advances by the
    frames of all workers and is pushed with the policy weights), so keep ``frames_per_batch``
    small against the decay horizon (``1 / (1 - decay)`` steps). Controller failures are counted
    from the collected batches (:attr:`controller_failures`), whichever process ran the controller.

    Args:
        create_env_fn: env or env factory, as for ``Collector``.
        policy: the exploration policy (actor followed by its noise module); writes ``"action"``.
        controller: a :class:`ControllerModule`, or a TensorDict-in/TensorDict-out module
            (wrapped in a ``ControllerModule``).
        selector: the decaying probability of acting with the controller.
        frames_per_batch, total_frames: as for ``Collector``.
        llm_buffer, rl_buffer: the two :class:`~torchrl.data.TensorDictReplayBuffer` s.
        goal_store: for hindsight relabelling; whole episodes' achieved goals are written there
            (see :mod:`torchrl_rlingua.data.her`) and transitions are routed when their episode ends.
        flag_key: name of the provenance flag.
        label_key: also label every step with the controller's action under this key (and
            ``"controller_ok"``), for imitation on the policy's own states (see
            :class:`ControllerMixer`); None: no labels.
        exclude_keys: entries not written to the buffers (they are still in the yielded batches).
        per_episode: draw the controller once per episode instead of once per step, so it drives
            whole episodes (see :class:`ControllerMixer`; not in the paper). The env must carry
            an :class:`~torchrl.envs.InitTracker`.
        outcome_key, outcome_at: tag every transition with whether its episode was solved
            (``"episode_success"``, see :class:`TransitionRouter`); e.g. ``("next", "success")``.
        competence: a :class:`~torchrl_rlingua.controllers.competence.ControllerCompetence`: the
            controller acts with probability ``p · C(s)`` and every step carries ``C(s)`` (see
            :class:`ControllerMixer`); None: p everywhere.
        **collector_kwargs: passed to :class:`torchrl.collectors.Collector`.
    """

    def __init__(self, create_env_fn, policy: TensorDictModuleBase, controller: ControllerModule | Callable,
                 selector: DecayingBernoulliSelector, *, frames_per_batch: int, total_frames: int = -1,
                 llm_buffer: ReplayBuffer, rl_buffer: ReplayBuffer, goal_store: GoalStore | None = None,
                 flag_key: str = "from_controller", label_key: str | None = None, exclude_keys: list | None = None,
                 per_episode: bool = False, outcome_key=None, outcome_at: str = "ever",
                 competence: TensorDictModuleBase | None = None, **collector_kwargs):
        super().__init__()
        if "replay_buffer" in collector_kwargs:
            raise TypeError("LLMMixedCollector writes to llm_buffer and rl_buffer itself: don't pass replay_buffer")
        if collector_kwargs.get("backend") == "ray" and not collector_kwargs.get("sync") and goal_store is not None:
            raise ValueError("with hindsight relabelling the Ray backend needs sync=True: its workers number their "
                             "trajectories from 0, so episodes are told apart by worker, which async batches hide")
        if not isinstance(controller, ControllerModule):
            controller = ControllerModule(controller, td_in_out=True)
        self.controller, self.selector = controller, selector
        in_process = collector_kwargs.get("num_collectors") is None and collector_kwargs.get("backend", "direct") == "direct"
        self.mixer = ControllerMixer(controller, selector, flag_key=flag_key, advance_per_step=in_process,
                                     label_key=label_key, per_episode=per_episode, competence=competence)
        self.policy = PolicyThenMixer(policy, self.mixer)
        self.router = TransitionRouter(llm_buffer, rl_buffer, flag_key=flag_key, goal_store=goal_store,
                                       exclude_keys=exclude_keys, outcome_key=outcome_key, outcome_at=outcome_at)
        self.llm_buffer, self.rl_buffer, self.goal_store = llm_buffer, rl_buffer, goal_store
        self.in_process = in_process
        # Ray workers receive the policy (and the selector's p) when they are built and later only
        # with each batch's weight push, so they are built at the first batch: after a resume they
        # start from the restored p. The other backends are built at once.
        self._build_inner = lambda: Collector(create_env_fn, self.policy, frames_per_batch=frames_per_batch,
                                              total_frames=total_frames, **collector_kwargs)
        self._on_ray = collector_kwargs.get("backend") == "ray"
        self._inner: BaseCollector | None = None if self._on_ray else self._build_inner()
        self._inner_state = None  # a restored inner state waiting for the lazily built collector
        self._seed = None
        self.total_frames = self._inner.total_frames if self._inner is not None else total_frames
        self.requested_frames_per_batch = frames_per_batch
        self.frames_per_batch = frames_per_batch
        self.init_random_frames = collector_kwargs.get("init_random_frames") or 0
        self.frames = 0
        self.controller_failures = 0
        self.failed_key = self.mixer.failed_key
        self._flush_before_next_batch = False
        # The collector's construction probes the policy once: undo its effect on the schedule.
        self.selector.set_frames(0)

    @property
    def inner(self) -> BaseCollector:
        """The wrapped TorchRL collector (built on first use on the Ray backend)."""
        if self._inner is None:
            frames = int(self.selector.frames)
            if self._on_ray:
                _allow_slow_ray_workers()
            self._inner = self._build_inner()
            self.selector.set_frames(frames)  # its construction probes the policy
            if self._on_ray:
                # Set up the weight sync while the workers are idle: begun after the first batch, its
                # rendezvous queues behind the workers' next collection and can stall for minutes.
                self._inner.update_policy_weights_()
            if self._seed is not None:
                self._inner.set_seed(*self._seed)
            if self._inner_state is not None:
                self._inner.load_state_dict(self._inner_state)
                self._inner_state = None
        return self._inner

    def iterator(self) -> Iterator[TensorDictBase]:
        if self._flush_before_next_batch:
            self.router.flush()
            self._flush_before_next_batch = False
        for batch in self.inner:
            self.router.route(batch)
            self.frames += batch.numel()
            self.controller_failures += int(batch.get(self.failed_key).sum())
            if self.in_process:
                self.selector.set_frames(self.frames)
            else:
                self.selector.step(batch.numel())
                self.inner.update_policy_weights_()
            yield batch

    @property
    def p(self) -> float:
        """Current probability of acting with the controller."""
        return self.selector.p

    def update_policy_weights_(self, *args, **kwargs) -> None:
        if self._inner is not None:  # a collector built later starts from the current weights
            self._inner.update_policy_weights_(*args, **kwargs)

    def set_seed(self, seed: int, static_seed: bool = False) -> int:
        if self._inner is None:
            self._seed = (seed, static_seed)
            return seed
        return self._inner.set_seed(seed, static_seed=static_seed)

    def shutdown(self, timeout: float | None = None, close_env: bool = True, raise_on_error: bool = True) -> None:
        if self._inner is None:
            return
        options = {"timeout": timeout, "close_env": close_env, "raise_on_error": raise_on_error}
        accepted = inspect.signature(self._inner.shutdown).parameters
        self._inner.shutdown(**{k: v for k, v in options.items() if k in accepted})

    def getattr_rb(self, attr: str):
        return getattr(self.rl_buffer, attr)

    def state_dict(self) -> OrderedDict:
        """Inner collector, selector, controller failure counts, router counts and pending episodes.

        The replay buffers are not included: save them with ``dumps`` (see
        :func:`torchrl_rlingua.checkpoint.save_checkpoint`).
        """
        return OrderedDict(
            inner=self._inner.state_dict() if self._inner is not None else self._inner_state,
            selector=self.selector.state_dict(),
            controller=self.controller.state_dict(),
            router=self.router.state_dict(),
            frames=self.frames,
            controller_failures=self.controller_failures,
        )

    def load_state_dict(self, state_dict: OrderedDict) -> None:
        if self._inner is not None:
            self._inner.load_state_dict(state_dict["inner"])
        else:
            self._inner_state = state_dict["inner"]
        self.controller.load_state_dict(state_dict["controller"])
        self.router.load_state_dict(state_dict["router"])
        self.frames = int(state_dict["frames"])
        self.controller_failures = int(state_dict.get("controller_failures", 0))
        # The env restarts on resume, so the episodes that were in flight end. They are written at
        # the next iteration, not now: the buffers may be restored after this collector.
        self._flush_before_next_batch = True
        self.selector.load_state_dict(state_dict["selector"])
        if self._inner is not None and not self.in_process:
            self._inner.update_policy_weights_()

    def __repr__(self) -> str:
        return (f"{type(self).__name__}(p={self.p:.4f}, frames={self.frames}, routed_llm={self.router.routed_llm}, "
                f"routed_rl={self.router.routed_rl}, inner={type(self._inner).__name__ if self._inner else 'not built yet'})")
