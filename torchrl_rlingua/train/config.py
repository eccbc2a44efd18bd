"""`TrainConfig`: every setting of a training run, one docstring per field; the CLI is generated from it.

Where a value comes from, lowest first: the field's default here, the ``paper`` preset of the task's
family, the task's ``best`` preset (unless ``--preset paper``), then the flags given. See
:mod:`.presets`.
"""
from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import re
import typing
from dataclasses import dataclass, field
from typing import Literal, Optional


class ConfigError(ValueError):
    """A setting is invalid; the message names the flag and says why, in one line."""


@dataclass
class TrainConfig:
    """A training run of RLingua (TD3 + an LLM-written controller) or of plain TD3 (+HER on goal tasks)."""

    # -- what to train ----------------------------------------------------------------------------
    task: str = "PandaReach"
    """Registered task (``rlingua tasks`` lists them), or ``package.module:Task`` to import a module that registers it."""
    preset: str = "best"
    """Recipe to start from: ``best`` (the task's measured best recipe, else the paper's), ``paper`` (the paper's settings for the task's family), or a preset .toml file. Flags override it."""
    method: Literal["rlingua", "td3"] = "rlingua"
    """``rlingua``: TD3 plus the controller (mixed rollouts, imitation); ``td3``: the same code with p = 0 and no imitation (``--no-controller`` is short for it)."""
    total_steps: int = 3000
    """Env steps to train for."""
    seed: int = 0
    """Seeds torch, the envs and the evaluation episodes."""

    # -- the controller ----------------------------------------------------------------------------
    controller: Optional[str] = None
    """A controller .py file (e.g. from ``rlingua synthesize``), compiled in the sandbox; default: the task's shipped controller."""
    controller_variant: Optional[str] = None
    """A shipped controller by variant name (``rlingua tasks`` lists them); default: the polished one."""
    controller_sha256: Optional[str] = None
    """The SHA-256 the ``controller`` file must have; a new run records its file's own, so a resume or ``rlingua eval`` refuses a file changed since (default: that)."""

    # -- RLingua -----------------------------------------------------------------------------------
    p_llm: float = 0.25
    """Initial probability that the controller acts at an env step (the paper's p_llm)."""
    lambda_annl: float = 0.99995
    """Per-env-step decay factor of that probability (the paper's λ_annl)."""
    p_min: float = 0.0
    """Floor on that probability (not in the paper: keeps controller data flowing)."""
    warmup_steps: int = 0
    """The controller alone acts for this many env steps first, then p starts at p_llm (not in the paper)."""
    mix_episodes: bool = False
    """Draw the controller once per episode instead of once per step, so it drives whole episodes (not in the paper)."""
    lambda_im: float = 1.0
    """Weight of imitating the controller on its own transitions, λ_IM · MSE(π(s), a_controller) on R_LLM."""
    lambda_label: float = 0.0
    """Weight of imitating controller labels on the policy's own steps (DAgger-style; not in the paper; 0: off)."""
    critic_uses_controller_data: bool = False
    """Train the critics on R_LLM too (the paper trains them on R_RL only)."""
    q_filter: bool = False
    """Imitate the controller (its own steps and the labels) only where the critic prefers its action to the policy's, row by row (Nair et al. 2018's Q-filter)."""
    q_filter_below: float = 0.0
    """Turn the Q-filter on when the controller's own success, measured at the start of the run, is below this: it lets the policy pass an imperfect controller and slows learning from a polished one (0: never)."""
    normalize_q: bool = False
    """Divide the actor's −Q term by mean |Q| (TD3+BC-style scaling; not in the paper)."""
    action_weights: Optional[list[float]] = None
    """Weight of each action dimension in the imitation and label terms, e.g. ``1 1 1 100`` (default: all 1)."""
    q_target_range: Optional[list[float]] = None
    """Clamp the critics' TD targets to ``LO HI``, the returns the rewards allow (HER's clip_return): ``0 1`` on the RLBench-like tasks (reward 1 at the success that ends the episode); none: unbounded (the paper)."""
    imitate_successes: bool = False
    """Imitate only the controller's steps of episodes that were solved, leaving its failures to the critic (not in the paper)."""
    label_failures: bool = False
    """Apply the labels (``lambda_label``) only to the policy's steps of episodes that were not solved: they fade where the policy's episodes already succeed and come back where it fails again (not in the paper)."""
    schedule: Literal["fixed", "trust", "competence"] = "fixed"
    """``fixed``: the paper's blind decay of p and fixed imitation weights; ``trust``: scale p and the imitation weights down as the policy's eval success passes the controller's own (measured at the start; see ``torchrl_rlingua.train.trust``); ``competence``: per state, by the controller's chance of solving the episode from there, C(s), fitted before training on its own episodes: it acts with probability p·C(s) and its imitation and labels weigh C(s) (``torchrl_rlingua.controllers.competence``)."""
    competence_episodes: int = 200
    """With ``schedule competence``: controller-alone episodes C(s) is fitted on (a fifth held out to report its accuracy)."""
    trust_margin: float = 0.1
    """With ``schedule trust``: how far past the controller's success the policy must be for p and imitation to reach 0."""
    trust_step: float = 1.0
    """With ``schedule trust``: the most the trust may move per evaluation (1: straight to its target; smaller values damp the oscillation of an eval-level trust)."""
    trust_floor: float = 0.0
    """With ``schedule trust``: the lowest trust, so p and the imitation weights never fall below this share of the paper's schedule."""
    residual_scale: float = 0.0
    """Residual RL on the controller instead of imitating it (Silver et al. 2018; not in the paper): the env executes clamp(a_controller(s) + residual_scale · π(s)), so the policy learns a correction of at most this size per action dimension, starting from the controller's success (its output layer starts at 0; it also reads the controller's action). For tasks whose controller cannot be imitated closely enough. Needs ``--method td3`` (the controller then acts at every step, inside the env) and ``--her-ratio 0`` (the controller's action depends on the goal, so relabelled transitions are not the residual task's). 0: off."""
    residual_penalty: float = 0.0
    """With ``residual_scale``: weight of mean ‖π(s)‖² in the actor's loss, the correction's distance from the controller (TD3+BC's behaviour term with the controller as the behaviour, so the correction grows only where the critic's gain outweighs it; with ``--normalize-q``, TD3+BC's α is 1 / this). 0: off."""

    # -- TD3 ---------------------------------------------------------------------------------------
    gamma: float = 0.98
    """Discount factor."""
    lr: float = 1e-3
    """Adam learning rate of the actor and the critics."""
    batch_size: int = 256
    """Transitions per gradient update (from each buffer)."""
    tau: float = 0.005
    """Polyak rate of the target networks."""
    policy_delay: int = 2
    """Critic updates per actor (and target) update."""
    learning_starts: int = 100
    """Env steps before the first update."""
    actor_learning_starts: int = 0
    """Env steps before the actor's first update; the critics learn from ``learning_starts`` on (a critic burn-in, as residual RL's: the policy stays what it starts as until the critic has seen its returns)."""
    buffer_size: int = 1_000_000
    """Capacity of each replay buffer (capped at total_steps when the run starts; a resumed run keeps the capacity it started with, whatever its new total_steps)."""
    exploration_noise: float = 0.1
    """Std of the Gaussian noise on the policy's actions during collection."""
    her_ratio: float = 0.8
    """Fraction of hindsight-relabelled goals on goal tasks (0 disables HER)."""
    frames_per_batch: int = 50
    """Env steps collected between bursts of updates."""
    utd: float = 1.0
    """Gradient updates per env step."""
    sample_ahead: int = 64
    """Draw the batches of up to this many consecutive updates in one replay-buffer sample (``batch_size`` × N rows, then sliced). The buffers do not change between the updates of one burst, and rows are drawn i.i.d. with replacement, so the batches have the same distribution as one sample per update; it saves ~1 ms of sampling and relabelling per update. 1 draws once per update (the sampling order of runs made before 2026-12-22)."""
    obs_norm: bool = False
    """Z-score the networks' observation inputs with running statistics (HER's normaliser; not in the paper)."""
    hidden: list[int] = field(default_factory=lambda: [400, 300])
    """Hidden layer sizes of each critic, and of the actor unless actor_hidden is given (SB3's TD3: 400 300)."""
    actor_hidden: Optional[list[int]] = None
    """Hidden layer sizes of the actor (default: hidden)."""
    device: Literal["cpu", "cuda", "auto"] = "cpu"
    """Where the networks, losses and updates run (``auto``: cuda when available). Envs and the controller stay on the CPU; the collector acts with a CPU copy of the actor, refreshed after every burst of updates."""
    buffers_on_device: bool = False
    """Keep the replay buffers' storage on ``device`` too (default: on the CPU, each sampled batch moved to the device)."""
    precision: Literal["fp32", "bf16"] = "fp32"
    """bf16: hidden layers under bfloat16 autocast (faster on CPUs with AMX; several times slower without)."""
    compile: bool = False
    """Compute the critic and actor losses with torch.compile-d functions of the same parameters (same values and gradients; optimisers, target updates and checkpoints unchanged, so a run may resume either way). Compiling takes ~1 min at the first updates; on the AVX2 EPYC it saved 13–22 percent of an update (docs/speed.md)."""

    # -- collection --------------------------------------------------------------------------------
    backend: Literal["direct", "process", "ray"] = "direct"
    """Where envs step: ``direct`` (in this process; p decays after every env step), ``process`` (TorchRL's multi-process collectors) or ``ray`` (TorchRL's Ray collectors; p is pushed to the workers with the weights once per batch)."""
    collectors: int = 1
    """Collector workers for the ``process`` and ``ray`` backends (each runs its own env)."""
    async_collection: bool = False
    """With ``--backend process --collectors 1``: the collector process steps the env for the next batch while this process updates on the current one (TorchRL's ``MultiAsyncCollector``), so env steps overlap the updates and the policy acts with weights up to one batch old. It pays where a core is free for the collector; p decays per batch, as with any collector process."""
    num_envs: int = 1
    """Envs stepped together in each collector (a batch of ``num_envs``; the mix is drawn per env, seeds ``seed``, ``seed + 1``, ...). ``frames_per_batch`` must be a multiple of it."""
    vector_env: Literal["serial", "parallel"] = "serial"
    """With ``num_envs > 1``: TorchRL's ``SerialEnv`` (one process, one batched policy call per step) or ``ParallelEnv`` (one process per env)."""
    ray_address: Optional[str] = None
    """Ray cluster to join (``ray start --head`` prints it, e.g. ``192.168.1.5:6379``); default: a local Ray instance."""

    # -- evaluation --------------------------------------------------------------------------------
    eval_interval: int = 1000
    """Env steps between evaluations (also one at step 0)."""
    eval_episodes: int = 50
    """Deterministic episodes per evaluation (the controller never acts there)."""
    eval_average: Optional[float] = None
    """Evaluate an exponential moving average of the actor's weights (this rate per actor update, e.g. 0.001) beside the live actor, on the same episodes; the run hands over whichever weight set did best over its last five evals (summary.json's ``deployed``)."""
    eval_target: bool = True
    """Also evaluate TD3's target actor (the Polyak average of the live weights that the critics' targets use) on the same episodes at every eval (eval.csv's ``success_target``); it is one of the weight sets the run may hand over. Costs one more eval round per eval."""
    keep_best: bool = True
    """Keep a copy of the weight set with the highest mean success over five evals ending at an eval (``<out>/best_actor.pt``) and hand it over instead of the final weights when that mean beats every final set's last five (summary.json's ``deployed`` = ``"best"``; ``rlingua eval`` plays it as ``best``): a repair of an imperfect controller that the imitation takes back later is not lost. Training evals only; changes nothing in training. Not with ``obs_norm`` (the statistics keep moving)."""

    # -- the run -----------------------------------------------------------------------------------
    out: Optional[str] = None
    """Output folder (default ``runs/<task>-<method>-s<seed>``)."""
    resume: bool = False
    """Continue the run in ``out`` from its last checkpoint."""
    stop_after: Optional[int] = None
    """Checkpoint and stop after this many env steps of this invocation (resume later with --resume)."""
    stop_at: Optional[int] = None
    """Checkpoint and stop once the run has this many env steps in all, counting those before a resume (e.g. 30 000 on a run resumed from 15 000 runs 15 000 more)."""
    checkpoint_interval: int = 10_000
    """Env steps between checkpoints (one is also written at the end)."""
    threads: int = 1
    """Torch threads. 1 by default: with 2 threads a run on a busy 2-core machine ran 7.8× slower (5 vs 39 steps/s)."""
    progress: bool = True
    """Show a progress bar."""
    logger: Literal["csv", "tensorboard", "wandb", "mlflow"] = "csv"
    """Where scalars go, through TorchRL's loggers (tensorboard, wandb and mlflow need their packages)."""

    @property
    def run_name(self) -> str:
        return f"{self.task.split(':')[-1]}-{self.method}-s{self.seed}"

    @property
    def uses_controller(self) -> bool:
        return self.method == "rlingua"

    @property
    def residual(self) -> bool:
        """The policy acts as a correction of the controller (``residual_scale > 0``)."""
        return self.residual_scale > 0

    @property
    def plays_controller(self) -> bool:
        """The controller acts in the run (mixed rollouts, or as the base of a residual), so its own success is measured."""
        return self.uses_controller or self.residual

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


#: Fields a preset may not set: they say which run this is, not how to train.
#: Settings added after runs were saved, with the value that reproduces those runs: a run whose
#: config.json predates one is read back (and resumed) as it ran.
UNSAVED_BEFORE = {"sample_ahead": 1, "eval_target": False, "residual_scale": 0.0, "residual_penalty": 0.0,
                  "actor_learning_starts": 0, "label_failures": False,
                  "keep_best": False}

RUN_FIELDS = ("task", "preset", "seed", "out", "resume", "stop_after", "stop_at", "progress")


def replay_capacity(cfg: TrainConfig, run_meta: Optional[dict] = None) -> int:
    """Transitions each replay buffer holds: the capacity a run's run.json recorded, else ``buffer_size``
    capped at ``total_steps`` (a new run, or one saved before run.json recorded it)."""
    return (run_meta or {}).get("replay_capacity", min(cfg.buffer_size, cfg.total_steps))


def field_docs(cls=TrainConfig) -> dict[str, str]:
    """``{field: docstring}`` read from the class source (the string literal under each field)."""
    tree = ast.parse(inspect.getsource(cls))
    body = tree.body[0].body
    docs = {}
    for node, nxt in zip(body, body[1:]):
        if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) and isinstance(nxt, ast.Expr)
                and isinstance(nxt.value, ast.Constant) and isinstance(nxt.value.value, str)):
            docs[node.target.id] = " ".join(nxt.value.value.split())
    return docs


def flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def field_type(cls, name: str):
    """``(base type, optional, is_list, choices)`` of a field."""
    hint = typing.get_type_hints(cls)[name]
    optional = False
    if typing.get_origin(hint) is typing.Union:
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        optional, hint = True, args[0]
    if typing.get_origin(hint) is Literal:
        return str, optional, False, list(typing.get_args(hint))
    if typing.get_origin(hint) is list:
        return typing.get_args(hint)[0], optional, True, None
    return hint, optional, False, None


def convert(name: str, value, cls=TrainConfig):
    """``value`` (a string, or what a TOML file holds) as field ``name``'s type; ConfigError if it is not."""
    base, optional, is_list, choices = field_type(cls, name)
    if value is None or (optional and isinstance(value, str) and value.lower() == "none"):
        if optional:
            return None
        raise ConfigError(f"{flag(name)} needs a value")
    if is_list:
        items = value if isinstance(value, (list, tuple)) else str(value).split()
        return [convert_scalar(name, base, v) for v in items]
    out = convert_scalar(name, base, value)
    if choices is not None and out not in choices:
        raise ConfigError(f"{flag(name)} must be one of {', '.join(choices)}, got {value!r}")
    return out


def convert_scalar(name: str, base, value):
    try:
        if base is bool:
            if isinstance(value, bool):
                return value
            text = str(value).lower()
            if text not in ("true", "false", "1", "0", "yes", "no"):
                raise ValueError(value)
            return text in ("true", "1", "yes")
        if base is int:
            if isinstance(value, bool):
                raise ValueError(value)
            if isinstance(value, str):
                try:
                    return int(value)
                except ValueError:
                    value = float(value)  # "1e5"
            if isinstance(value, float) and not value.is_integer():
                raise ValueError(value)
            return int(value)
        return base(value)
    except (TypeError, ValueError):
        kind = {int: "a whole number", float: "a number", bool: "true or false"}.get(base, base.__name__)
        raise ConfigError(f"{flag(name)} must be {kind}, got {value!r}") from None


class OneLineArgumentParser(argparse.ArgumentParser):
    """Reports a bad flag as one line naming it (argparse's own format, without the usage block), exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def add_config_arguments(parser: argparse.ArgumentParser, cls=TrainConfig) -> None:
    """One flag per field (``--total-steps``, ...; booleans also as ``--no-...``), defaults suppressed
    so that only the flags given override the preset."""
    docs = field_docs(cls)
    for f in dataclasses.fields(cls):
        base, optional, is_list, choices = field_type(cls, f.name)
        kwargs = {"default": argparse.SUPPRESS, "help": docs.get(f.name, "").replace("``", ""), "dest": f.name}
        if base is bool and not is_list:
            parser.add_argument(flag(f.name), action=argparse.BooleanOptionalAction, **kwargs)
            continue
        metavar = "|".join(choices) if choices else ("N" if base in (int, float) else f.name.upper())
        if is_list:
            kwargs["nargs"] = "+"
        parser.add_argument(flag(f.name), metavar=metavar, **kwargs)
    parser.add_argument("--no-controller", dest="method", action="store_const", const="td3", default=argparse.SUPPRESS,
                        help="plain TD3 (+HER): the same as --method td3")


def config_parser(prog: str = "rlingua train", description: str | None = None) -> argparse.ArgumentParser:
    parser = OneLineArgumentParser(prog=prog, description=description or TrainConfig.__doc__,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
    add_config_arguments(parser)
    return parser


def overrides_from_namespace(ns: argparse.Namespace, cls=TrainConfig) -> dict:
    """The fields given on the command line, converted to their types."""
    names = {f.name for f in dataclasses.fields(cls)}
    return {k: convert(k, v, cls) for k, v in vars(ns).items() if k in names}


def _check(condition: bool, name: str, what: str, value) -> None:
    if not condition:
        raise ConfigError(f"{flag(name)} must be {what}, got {value!r}")


def validate(cfg: TrainConfig) -> TrainConfig:
    """Raise :class:`ConfigError` (naming the flag) for a value no run can use; return ``cfg``."""
    for name in ("total_steps", "batch_size", "buffer_size", "frames_per_batch", "eval_interval", "eval_episodes",
                 "checkpoint_interval", "threads", "policy_delay"):
        _check(getattr(cfg, name) >= 1, name, ">= 1", getattr(cfg, name))
    for name in ("warmup_steps", "learning_starts", "actor_learning_starts"):
        _check(getattr(cfg, name) >= 0, name, ">= 0", getattr(cfg, name))
    for name in ("lambda_im", "lambda_label", "exploration_noise", "residual_scale", "residual_penalty"):
        _check(getattr(cfg, name) >= 0, name, ">= 0", getattr(cfg, name))
    _check(0 <= cfg.p_llm <= 1, "p_llm", "in [0, 1]", cfg.p_llm)
    _check(0 < cfg.lambda_annl <= 1, "lambda_annl", "in (0, 1]", cfg.lambda_annl)
    _check(0 <= cfg.p_min <= cfg.p_llm, "p_min", f"in [0, p_llm = {cfg.p_llm}]", cfg.p_min)
    _check(0 < cfg.gamma < 1, "gamma", "in (0, 1)", cfg.gamma)
    _check(cfg.lr > 0, "lr", "> 0", cfg.lr)
    _check(0 < cfg.tau <= 1, "tau", "in (0, 1]", cfg.tau)
    _check(0 <= cfg.her_ratio <= 1, "her_ratio", "in [0, 1]", cfg.her_ratio)
    _check(cfg.competence_episodes >= 10, "competence_episodes", ">= 10", cfg.competence_episodes)
    _check(0 < cfg.trust_margin <= 1, "trust_margin", "in (0, 1]", cfg.trust_margin)
    _check(0 < cfg.trust_step <= 1, "trust_step", "in (0, 1]", cfg.trust_step)
    _check(0 <= cfg.trust_floor <= 1, "trust_floor", "in [0, 1]", cfg.trust_floor)
    _check(0 <= cfg.q_filter_below <= 1, "q_filter_below", "in [0, 1]", cfg.q_filter_below)
    if cfg.label_failures and cfg.lambda_label == 0:
        raise ConfigError(f"--label-failures needs --lambda-label > 0 (the labels it keeps to failed episodes), "
                          f"got {cfg.lambda_label}")
    _check(cfg.utd > 0, "utd", "> 0", cfg.utd)
    _check(cfg.sample_ahead >= 1, "sample_ahead", ">= 1", cfg.sample_ahead)
    _check(all(h >= 1 for h in cfg.hidden) and len(cfg.hidden) > 0, "hidden", "positive layer sizes", cfg.hidden)
    if cfg.actor_hidden is not None:
        _check(all(h >= 1 for h in cfg.actor_hidden) and len(cfg.actor_hidden) > 0, "actor_hidden",
               "positive layer sizes", cfg.actor_hidden)
    if cfg.q_target_range is not None:
        _check(len(cfg.q_target_range) == 2 and cfg.q_target_range[0] < cfg.q_target_range[1], "q_target_range",
               "two values LO HI with LO < HI", cfg.q_target_range)
    if cfg.action_weights is not None:
        _check(all(w >= 0 for w in cfg.action_weights), "action_weights", "non-negative", cfg.action_weights)
    if cfg.eval_average is not None:
        _check(0 < cfg.eval_average < 1, "eval_average", "in (0, 1)", cfg.eval_average)
    if cfg.stop_after is not None:
        _check(cfg.stop_after >= 1, "stop_after", ">= 1", cfg.stop_after)
    if cfg.stop_at is not None:
        _check(cfg.stop_at >= 1, "stop_at", ">= 1", cfg.stop_at)
    if cfg.device == "cuda":
        import torch

        if not torch.cuda.is_available():
            raise ConfigError("--device cuda: torch sees no CUDA device here (use --device auto to fall back to the CPU)")
    if cfg.obs_norm and cfg.device != "cpu":
        raise ConfigError("--obs-norm runs on the CPU only: drop it or use --device cpu")
    _check(cfg.collectors >= 1, "collectors", ">= 1", cfg.collectors)
    _check(cfg.num_envs >= 1, "num_envs", ">= 1", cfg.num_envs)
    if cfg.frames_per_batch % cfg.num_envs:
        raise ConfigError(f"--frames-per-batch {cfg.frames_per_batch} is not a multiple of --num-envs {cfg.num_envs}")
    if cfg.backend == "direct" and cfg.collectors > 1:
        raise ConfigError(f"--collectors {cfg.collectors} needs --backend process or ray")
    if cfg.async_collection and (cfg.backend != "process" or cfg.collectors != 1):
        raise ConfigError(f"--async-collection needs --backend process --collectors 1 (one collector process beside "
                          f"the learner), got --backend {cfg.backend} --collectors {cfg.collectors}")
    if cfg.ray_address is not None and cfg.backend != "ray":
        raise ConfigError("--ray-address needs --backend ray")
    if cfg.residual_penalty and not cfg.residual:
        raise ConfigError("--residual-penalty needs --residual-scale: it keeps a correction of the controller small")
    if cfg.residual_penalty and cfg.compile:
        raise ConfigError("--residual-penalty runs eager only: drop --compile")
    if cfg.residual and cfg.method != "td3":
        raise ConfigError(f"--residual-scale {cfg.residual_scale} needs --method td3: the controller acts at every step "
                          f"inside the env, so there is nothing to mix or imitate")
    if cfg.residual and cfg.her_ratio > 0:
        raise ConfigError(f"--residual-scale {cfg.residual_scale} needs --her-ratio 0: the controller's action depends on "
                          f"the goal, so a relabelled transition is not one of the residual task")
    if cfg.controller is not None and cfg.controller_variant is not None:
        raise ConfigError("--controller and --controller-variant both name a controller: give one")
    if cfg.controller_sha256 is not None:
        if cfg.controller is None:
            raise ConfigError("--controller-sha256 needs --controller: it pins a controller file")
        if not re.fullmatch(r"[0-9a-fA-F]{64}", cfg.controller_sha256):
            raise ConfigError(f"--controller-sha256 must be 64 hex digits, got {cfg.controller_sha256[:80]!r}")
    return cfg
