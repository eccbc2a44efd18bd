"""Builders of a run's parts from a :class:`~.config.TrainConfig`: env → controller → networks → buffers
(+HER) → mixed collector → loss → optimizers → checkpoint (TorchRL's sota-implementations style)."""
from __future__ import annotations

import copy
import functools
import os
from typing import NamedTuple, Optional

import torch
from tensordict import TensorDict
from torchrl.checkpoint import Checkpoint, GlobalRNGState
from torchrl.data import LazyTensorStorage, ReplayBuffer, TensorDictReplayBuffer
from torchrl.envs import ParallelEnv, SerialEnv
from torchrl.objectives import SoftUpdate

from ..averaging import WeightAverage
from ..collectors import DecayingBernoulliSelector, LLMMixedCollector
from ..controllers import ControllerFileError, ControllerModule, load_task_controller
from ..controllers.competence import ControllerCompetence, fit_competence
from ..controllers.residual import ControllerResidual
from ..data import GoalRelabel, GoalStore
from ..envs import make_task_env
from ..evaluation import evaluate_policy
from ..models import InputNormalizer, make_exploration_policy, make_td3_actor_critic, observation_keys
from ..objectives import TD3BCLoss
from ..sandbox import UnsafeCodeError
from ..tasks import get_task
from .config import ConfigError, TrainConfig, replay_capacity

#: Env entries the losses never read: kept out of the replay buffers (smaller, faster to sample).
BOOKKEEPING_KEYS = ["step_count", "episode_reward", "is_init", "success", "controller_failed"]


class RLinguaSettings(NamedTuple):
    """The mixing and imitation settings a method actually uses (``td3``: all off)."""

    p_llm: float
    p_min: float
    warmup_steps: int
    lambda_im: float
    lambda_label: float


def rlingua_settings(cfg: TrainConfig) -> RLinguaSettings:
    if not cfg.uses_controller:
        return RLinguaSettings(0.0, 0.0, 0, 0.0, 0.0)
    return RLinguaSettings(cfg.p_llm, cfg.p_min, cfg.warmup_steps, cfg.lambda_im, cfg.lambda_label)


def make_env(cfg: TrainConfig, *, seed: Optional[int] = None, residual: bool = True, **kwargs):
    """The task's TorchRL env (``seed`` None: unseeded, e.g. the eval env, seeded per eval round).

    With ``residual_scale`` the env executes the controller's action plus the policy's correction
    (:class:`~torchrl_rlingua.controllers.residual.ControllerResidual`); ``residual=False``: the plain
    task, where the controller plays alone.
    """
    env = make_task_env(cfg.task, seed=seed, **kwargs)
    if cfg.residual and residual:
        env.append_transform(ControllerResidual(make_controller(cfg, env), cfg.residual_scale))
    return env


def make_collector_env_factory(cfg: TrainConfig):
    """What each collector steps: the task's env, or ``num_envs`` of them batched (``SerialEnv`` or
    ``ParallelEnv``; the collector's ``set_seed(seed)`` gives them seeds ``seed, seed + 1, ...``)."""
    if cfg.num_envs == 1:
        return lambda: make_env(cfg, seed=cfg.seed)
    batched = SerialEnv if cfg.vector_env == "serial" else ParallelEnv
    return lambda: batched(cfg.num_envs, functools.partial(make_env, cfg))


def make_controller(cfg: TrainConfig, env) -> ControllerModule:
    """The controller the run starts from, as a TensorDict module on ``env``'s layouts.

    A file that is not a usable controller is a :class:`ConfigError` naming the file, the rule it
    broke and the line, without quoting the file.
    """
    try:
        fn = load_task_controller(cfg.task, cfg.controller, variant=cfg.controller_variant, sha256=cfg.controller_sha256)
    except FileNotFoundError:
        raise ConfigError(f"--controller: no such file {cfg.controller}") from None
    except UnsafeCodeError as err:
        broken = "; ".join(v.rule + (f" at line {v.lineno}" if v.lineno else "") for v in err.violations[:3])
        more = f"; {len(err.violations) - 3} more" if len(err.violations) > 3 else ""
        raise ConfigError(f"--controller {cfg.controller}: not a usable controller file ({broken}{more}); "
                          f"`rlingua check {cfg.controller} --task {cfg.task}` explains") from None
    except ControllerFileError as err:
        raise ConfigError(f"--controller: {err}") from None
    except IsADirectoryError:
        raise ConfigError(f"--controller {cfg.controller}: a directory, not a Python source file") from None
    except ValueError as err:
        raise ConfigError(f"--controller-variant: {err}") from None
    try:
        return ControllerModule(fn, env.observation_layout, env.action_layout)
    except ValueError as err:
        raise ConfigError(f"--controller: {err}") from None


def make_selector(cfg: TrainConfig) -> DecayingBernoulliSelector:
    s = rlingua_settings(cfg)
    return DecayingBernoulliSelector(s.p_llm, cfg.lambda_annl, p_min=s.p_min, warmup_frames=s.warmup_steps)


def resolve_device(cfg: TrainConfig) -> torch.device:
    """The device of the networks and updates (``auto``: cuda when available, else the CPU)."""
    if cfg.device == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(cfg.device)


class Networks(NamedTuple):
    """The learnt networks (on the run's device), and what acts in the envs (on the CPU).

    ``acting_actor`` is ``actor`` itself when the device is the CPU, else a CPU copy that
    :func:`sync_acting_weights` refreshes; ``exploration_policy`` is it plus exploration noise.
    """

    actor: torch.nn.Module
    critic: torch.nn.Module
    exploration_policy: torch.nn.Module
    normalizer: Optional[InputNormalizer]
    acting_actor: torch.nn.Module


def make_networks(cfg: TrainConfig, env) -> Networks:
    """Deterministic actor with Gaussian exploration noise, twin critics (and the shared normaliser)."""
    normalizer = InputNormalizer(observation_keys(env)) if cfg.obs_norm else None
    actor, critic = make_td3_actor_critic(env, cfg.hidden, precision=cfg.precision, normalizer=normalizer,
                                          actor_hidden=cfg.actor_hidden)
    if cfg.residual:
        head = actor.module.mlp[-1]  # a correction of 0 at first: the policy starts as the controller
        with torch.no_grad():
            head.weight.zero_()
            head.bias.zero_()
    device = resolve_device(cfg)
    acting = actor
    if device.type != "cpu":
        acting = copy.deepcopy(actor)
        actor, critic = actor.to(device), critic.to(device)
    policy = make_exploration_policy(acting, env.action_spec, sigma=cfg.exploration_noise)
    return Networks(actor, critic, policy, normalizer, acting)


def sync_acting_weights(nets: Networks) -> None:
    """Copy the learnt actor's weights into the CPU actor that collects and evaluates (no-op on the CPU)."""
    if nets.acting_actor is not nets.actor:
        TensorDict.from_module(nets.actor).data.to("cpu").to_module(nets.acting_actor)


class ReplayBuffers(NamedTuple):
    llm_buffer: TensorDictReplayBuffer
    rl_buffer: TensorDictReplayBuffer
    goal_store: Optional[GoalStore]


def make_replay_buffers(cfg: TrainConfig, env, capacity: Optional[int] = None) -> ReplayBuffers:
    """R_LLM and R_RL of ``capacity`` transitions each (default ``buffer_size`` capped at ``total_steps``;
    a resumed run passes the capacity it was saved with). Goal tasks relabel with HER from a goal store
    both share, so relabelled goals come from the whole episode even though the buffers split it;
    termination is recomputed from the relabelled goal only on tasks that end on success."""
    capacity = capacity or replay_capacity(cfg)
    device = resolve_device(cfg) if cfg.buffers_on_device else torch.device("cpu")
    goal_store = transform = None
    spec = env.task_spec
    if cfg.her_ratio > 0 and spec.goal is not None:
        goal_store = GoalStore(2 * capacity, env.observation_spec[spec.goal.desired_key].shape[-1]).to(device)
        success_fn = env.goal_success_fn if spec.terminates_on_success else None
        transform = GoalRelabel(goal_store, env.goal_reward_fn, success_fn, her_ratio=cfg.her_ratio,
                                achieved_goal_key=spec.goal.achieved_key, desired_goal_key=spec.goal.desired_key)

    def buffer(transform=None):
        return TensorDictReplayBuffer(storage=LazyTensorStorage(capacity, device=device), transform=transform)

    # R_LLM feeds the imitation term, whose labels only hold for the goal the controller saw:
    # relabel it only when the critic learns from it too (the loss then skips relabelled rows).
    return ReplayBuffers(buffer(transform if cfg.critic_uses_controller_data else None), buffer(transform), goal_store)


def collector_backend(cfg: TrainConfig) -> dict:
    """The ``torchrl.collectors.Collector`` keywords that select the backend (none for ``direct``)."""
    if cfg.backend == "direct":
        return {}
    options = {"backend": cfg.backend, "num_collectors": cfg.collectors, "sync": not cfg.async_collection}
    if cfg.backend == "process":
        from torchrl.weight_update import SharedMemWeightSyncScheme

        # Atomic: a worker acting while the learner updates (--async-collection) reads one version of the
        # weights, the one pushed with the last batch, never a mix of two (TorchRL 0.16's default).
        options["weight_sync_schemes"] = {"policy": SharedMemWeightSyncScheme(atomic=True)}
    if cfg.backend == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            raise ConfigError("--backend ray needs Ray: pip install 'torchrl-rlingua[distributed]'") from None
        if cfg.ray_address:
            options["ray_init_config"] = {"address": cfg.ray_address}
        else:
            # A local instance: Ray's default worker niceness (15) starves the collectors of CPU
            # whenever anything else runs on the machine; they are this run's env steppers.
            os.environ.setdefault("RAY_worker_niceness", "0")
            options["ray_init_config"] = {}
    return options


def make_competence(cfg: TrainConfig, env) -> Optional[ControllerCompetence]:
    """The controller's competence ``C(s)`` for the ``competence`` schedule (unfitted), else None."""
    if cfg.schedule != "competence" or not cfg.uses_controller:
        return None
    keys = observation_keys(env)
    return ControllerCompetence(keys, sum(env.observation_spec[k].shape[-1] for k in keys))


def fit_controller_competence(cfg: TrainConfig, competence: ControllerCompetence, controller: ControllerModule,
                              env, seed: int) -> dict:
    """Fit ``competence`` on ``cfg.competence_episodes`` episodes of ``controller`` alone on ``env``
    (seeded ``seed``), each state labelled with its episode's outcome; return the fit's figures."""
    states, solved, episode = [], [], []

    def keep(trajectory, success: bool) -> None:
        n = trajectory.shape[-1]
        states.append(competence.inputs(trajectory).reshape(n, -1))
        solved.append(torch.full((n,), bool(success)))
        episode.append(torch.full((n,), len(episode), dtype=torch.int64))

    evaluate_policy(env, controller, cfg.competence_episodes, seed=seed, on_episode=keep)
    return fit_competence(competence, torch.cat(states), torch.cat(solved), torch.cat(episode), seed=cfg.seed).as_dict()


def make_collector(cfg: TrainConfig, policy, controller: ControllerModule, selector: DecayingBernoulliSelector,
                   buffers: ReplayBuffers, env_factory, competence: Optional[ControllerCompetence] = None
                   ) -> LLMMixedCollector:
    """The mixed collector: per env step (or episode) the controller acts with probability p (``p · C(s)``
    with a ``competence``), in this process or on TorchRL's multi-process or Ray collectors (routing
    and HER stay in the learner)."""
    collector = LLMMixedCollector(
        env_factory, policy, controller, selector, frames_per_batch=cfg.frames_per_batch,
        total_frames=cfg.total_steps, llm_buffer=buffers.llm_buffer, rl_buffer=buffers.rl_buffer,
        goal_store=buffers.goal_store, label_key="controller_action" if rlingua_settings(cfg).lambda_label > 0 else None,
        per_episode=cfg.mix_episodes, exclude_keys=[k for key in BOOKKEEPING_KEYS for k in (key, ("next", key))],
        outcome_key=("next", "success") if cfg.imitate_successes or cfg.label_failures else None,
        outcome_at=get_task(cfg.task).success_at, competence=competence,
        **collector_backend(cfg),
    )
    collector.set_seed(cfg.seed)
    return collector


def make_loss(cfg: TrainConfig, actor, critic, env) -> tuple[TD3BCLoss, SoftUpdate]:
    """TD3 on R_RL + λ_IM · MSE(π(s), a_controller) on R_LLM (+ labels), and its target updater."""
    s = rlingua_settings(cfg)
    try:
        # deactivate_vmap: on a CPU a loop over the two critics is faster than vmap (measured 10 vs 15 ms/update).
        loss = TD3BCLoss(actor, critic, action_spec=env.action_spec, lambda_im=s.lambda_im,
                         critic_uses_controller_data=cfg.critic_uses_controller_data, q_filter=cfg.q_filter,
                         lambda_label=s.lambda_label, normalize_q=cfg.normalize_q, action_weights=cfg.action_weights,
                         q_target_range=cfg.q_target_range, lambda_residual=cfg.residual_penalty,
                         imitate_successes=cfg.imitate_successes and cfg.uses_controller,
                         label_failures=cfg.label_failures and cfg.uses_controller, deactivate_vmap=True)
    except ValueError as err:
        raise ConfigError(f"--action-weights: {err}") from None
    loss.make_value_estimator(gamma=cfg.gamma)
    loss = loss.to(resolve_device(cfg))
    return loss, SoftUpdate(loss, tau=cfg.tau)


def make_optimizers(cfg: TrainConfig, loss: TD3BCLoss) -> tuple[torch.optim.Optimizer, torch.optim.Optimizer]:
    """Adam for the actor and the critics (fused: one kernel for all parameters, 2.6× faster on a CPU)."""
    actor = torch.optim.Adam(loss.actor_network_params.values(True, True), lr=cfg.lr, fused=True)
    critic = torch.optim.Adam(loss.qvalue_network_params.values(True, True), lr=cfg.lr, fused=True)
    return actor, critic


def make_weight_average(cfg: TrainConfig, loss: TD3BCLoss) -> Optional[WeightAverage]:
    return WeightAverage(loss.actor_network_params, cfg.eval_average) if cfg.eval_average else None


def make_checkpoint(**components) -> Checkpoint:
    """A TorchRL checkpoint of the given components (None ones left out) and the global RNG state."""
    return Checkpoint(rng=GlobalRNGState(), **{k: v for k, v in components.items() if v is not None})


def save_checkpoint(checkpoint: Checkpoint, path) -> None:
    """Save every component but the replay buffers that hold nothing yet (they have no storage to save:
    R_LLM of a td3 run)."""
    empty = {name for name, c in checkpoint.components.items() if isinstance(c, ReplayBuffer) and len(c) == 0}
    checkpoint.save(path, components=[name for name in checkpoint.components if name not in empty])


def make_logger(cfg: TrainConfig, log_dir):
    """The run's scalar logger (TorchRL's): CSV files under ``log_dir``, or TensorBoard / W&B / MLflow."""
    from torchrl.record.loggers import get_logger

    try:
        if cfg.logger == "csv":
            from torchrl.record.loggers import CSVLogger

            return CSVLogger(exp_name=".", log_dir=str(log_dir))
        kwargs = {"wandb_kwargs": {"mode": "offline", "dir": str(log_dir)}} if cfg.logger == "wandb" else {}
        return get_logger(cfg.logger, logger_name=str(log_dir), experiment_name=cfg.run_name, **kwargs)
    except ImportError as err:
        raise ConfigError(f"--logger {cfg.logger}: its package is not installed ({err.name or err}); "
                          f"pip install 'torchrl-rlingua[loggers]'") from None
