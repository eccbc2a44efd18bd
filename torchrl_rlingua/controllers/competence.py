"""`ControllerCompetence`: the chance that the controller, left alone from a state, solves the episode.

Fitted once before training, on the controller's own episodes: every state of an episode is
labelled with that episode's outcome (a Monte-Carlo estimate), and a small classifier learns
``C(s) = P(the controller solves the episode | s)``. A polished controller scores near 1 in every
state; an imperfect one scores low exactly where its mistake bites (PandaPush's ``arctan-heading``:
wherever the target lies behind the cube). The ``competence`` schedule of
:mod:`torchrl_rlingua.train` uses it per state, through :class:`~torchrl_rlingua.collectors.ControllerMixer`
(the controller acts with probability ``p · C(s)``) and the loss (imitation and label rows weighted
by ``C(s)``, read from the data). Not in the RLingua paper.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Sequence

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torch import nn


class ControllerCompetence(TensorDictModuleBase):
    """``C(s)`` in ``[0, 1]``, from the concatenated ``in_keys`` (the actor's observation entries).

    The inputs are standardised with the mean and spread of the states it was fitted on (buffers,
    so they are in ``state_dict()``). Before :func:`fit_competence` it outputs 0.5 everywhere.

    Entries (``B`` = batch shape): in ``in_keys`` (``f32[*B, D_k]`` each); out ``out_key f32[*B, 1]``.

    Args:
        in_keys: the observation entries it reads, e.g. ``["observation", "desired_goal"]``.
        in_features: their total width ``sum(D_k)``.
        hidden: hidden layer sizes.
        out_key: where :meth:`forward` writes ``C(s)``.
    """

    def __init__(self, in_keys: Sequence, in_features: int, hidden: Sequence[int] = (256, 256),
                 out_key: str = "controller_competence"):
        super().__init__()
        self.in_keys, self.out_keys = list(in_keys), [out_key]
        layers, width = [], int(in_features)
        for size in hidden:
            layers += [nn.Linear(width, int(size)), nn.ReLU()]
            width = int(size)
        self.net = nn.Sequential(*layers, nn.Linear(width, 1))
        nn.init.zeros_(self.net[-1].weight)
        nn.init.zeros_(self.net[-1].bias)
        self.register_buffer("loc", torch.zeros(int(in_features)))
        self.register_buffer("spread", torch.ones(int(in_features)))

    def inputs(self, tensordict: TensorDictBase) -> torch.Tensor:
        """``f32[*B, D]``: the ``in_keys`` concatenated."""
        return torch.cat([tensordict.get(k).float() for k in self.in_keys], -1)

    def logits(self, x: torch.Tensor) -> torch.Tensor:
        """``f32[*B, 1]`` logits of ``C`` for inputs ``x`` ``f32[*B, D]``."""
        return self.net((x - self.loc) / self.spread)

    @torch.no_grad()
    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        tensordict.set(self.out_keys[0], torch.sigmoid(self.logits(self.inputs(tensordict))))
        return tensordict


@dataclass
class CompetenceFit:
    """What :func:`fit_competence` measured: its data and how well ``C`` predicts held-out episodes.

    ``heldout_accuracy`` is per state on the held-out episodes (``C ≥ 0.5`` against the episode's
    outcome); ``majority_accuracy`` is what always guessing the commoner outcome scores there, the
    floor a useful ``C`` must beat. ``mean_competence``: ``C`` averaged over all fitted states.
    """

    episodes: int
    states: int
    solved_rate: float
    heldout_episodes: int
    heldout_accuracy: float
    majority_accuracy: float
    mean_competence: float

    def as_dict(self) -> dict:
        return asdict(self)

    def summary_line(self) -> str:
        """One line for the user: the fit against the majority guess, and whether C can help."""
        line = (f"controller competence C(s): fitted on {self.episodes} of its episodes (solved {self.solved_rate:.2f}); "
                f"held-out accuracy {self.heldout_accuracy:.2f} against {self.majority_accuracy:.2f} for always "
                f"guessing the commoner outcome")
        if self.solved_rate == 1.0:
            return line + "; it solved every one: C ≈ 1, the schedule changes nothing"
        if self.heldout_accuracy <= self.majority_accuracy:
            return line + "; no better than the guess, so C only scales p and the imitation down uniformly"
        return line


def fit_competence(module: ControllerCompetence, states: torch.Tensor, solved: torch.Tensor,
                   episode: torch.Tensor, *, steps: int = 1500, batch_size: int = 256, lr: float = 1e-3,
                   heldout: float = 0.2, seed: int = 0) -> CompetenceFit:
    """Fit ``module`` in place on the controller's episodes; return what it measured.

    Args:
        states: ``f32[N, D]`` the states the controller acted in (``module.inputs`` of each step).
        solved: ``bool[N]`` whether the episode of each state was solved.
        episode: ``int64[N]`` which episode each state belongs to.
        steps, batch_size, lr: Adam on the binary cross-entropy.
        heldout: share of the episodes (whole episodes) kept out of the fit to measure it; the
            module is then refitted on all of them.
        seed: for the split, the initial weights and the minibatches (the global RNG is left untouched).
    """
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        return _fit(module, states, solved, episode, steps, batch_size, lr, heldout, seed)


def _fit(module, states, solved, episode, steps, batch_size, lr, heldout, seed) -> CompetenceFit:
    if states.ndim != 2 or states.shape[0] == 0:
        raise ValueError(f"states must be [N, D] with N > 0, got {tuple(states.shape)}")
    if not (solved.shape[0] == episode.shape[0] == states.shape[0]):
        raise ValueError("states, solved and episode must have one row per state")
    generator = torch.Generator().manual_seed(seed)
    states, target = states.float(), solved.float().reshape(-1, 1)
    ids, episode_index = episode.unique(return_inverse=True)
    shuffled = ids[torch.randperm(len(ids), generator=generator)]
    n_held = int(round(heldout * len(ids))) if len(ids) >= 5 else 0
    held = torch.isin(episode, shuffled[:n_held])

    accuracy = majority = float("nan")
    if n_held:
        _train(module, states[~held], target[~held], steps, batch_size, lr, generator)
        with torch.no_grad():
            guess = torch.sigmoid(module.logits(states[held])) >= 0.5
        truth = target[held] > 0.5
        accuracy = float((guess == truth).float().mean())
        share = float(truth.float().mean())
        majority = max(share, 1 - share)
    _train(module, states, target, steps, batch_size, lr, generator)
    with torch.no_grad():
        mean = float(torch.sigmoid(module.logits(states)).mean())
    episode_solved = torch.zeros(len(ids)).scatter(0, episode_index, target[:, 0])  # one outcome per episode
    return CompetenceFit(episodes=len(ids), states=int(states.shape[0]), solved_rate=float(episode_solved.mean()),
                         heldout_episodes=n_held, heldout_accuracy=accuracy, majority_accuracy=majority,
                         mean_competence=mean)


def _train(module: ControllerCompetence, x: torch.Tensor, y: torch.Tensor, steps: int, batch_size: int,
           lr: float, generator: torch.Generator) -> None:
    """Reset and fit ``module`` on ``x`` ``[N, D]``, ``y`` ``[N, 1]`` (BCE)."""
    module.loc.copy_(x.mean(0))
    module.spread.copy_(x.std(0, unbiased=False).clamp_min(1e-3) if x.shape[0] > 1 else torch.ones_like(x[0]))
    for layer in module.net:
        if isinstance(layer, nn.Linear):
            layer.reset_parameters()
    optim = torch.optim.Adam(module.net.parameters(), lr=lr)
    with torch.enable_grad():
        for _ in range(steps):
            rows = torch.randint(0, x.shape[0], (min(batch_size, x.shape[0]),), generator=generator)
            loss = nn.functional.binary_cross_entropy_with_logits(module.logits(x[rows]), y[rows])
            optim.zero_grad(set_to_none=True)
            loss.backward()
            optim.step()
