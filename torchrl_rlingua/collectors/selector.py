"""The decaying Bernoulli switch between the LLM controller and the learnt policy."""
from __future__ import annotations

import torch
from torch import nn


class DecayingBernoulliSelector(nn.Module):
    """Probability of acting with the controller, decaying per env step: ``p = max(p_min, s · p0 · decay^frames)``
    (``s`` = :attr:`scale`, 1 unless an evidence-driven schedule lowers it).

    With ``warmup_frames`` W > 0, ``p = 1`` for the first W env steps (the controller alone
    collects demonstrations) and the decay counts from there: ``max(p_min, p0 · decay^(frames - W))``.
    Not in the paper.

    The paper's annealing ``p ← λ_annl · p`` applied once per env step is exactly this closed form.
    The schedule lives in registered buffers, so it is part of ``state_dict()`` and travels with
    TorchRL's policy-weight synchronisation to multi-process collectors.

    Args:
        p0: initial probability (the paper's ``p_llm``: 0.25).
        decay: per-step factor (the paper's ``λ_annl``: 0.99995 on panda-gym, 0.999999 on RLBench).
        p_min: floor of the probability.
        warmup_frames: env steps at the start with ``p = 1``. Plain configuration, not state: it
            is not in ``state_dict()``, so checkpoints of selectors without it still load.

    Example:
        >>> sel = DecayingBernoulliSelector(0.25, 0.99995)
        >>> sel.step(10_000); round(sel.p, 4)
        0.1516
        >>> sel.sample((4, 1)).dtype
        torch.bool
    """

    def __init__(self, p0: float, decay: float, p_min: float = 0.0, warmup_frames: int = 0):
        super().__init__()
        if not 0.0 <= p0 <= 1.0:
            raise ValueError(f"p0 must be in [0, 1], got {p0}")
        if not 0.0 < decay <= 1.0:
            raise ValueError(f"decay must be in (0, 1], got {decay}")
        if not 0.0 <= p_min <= p0:
            raise ValueError(f"p_min must be in [0, p0={p0}], got {p_min}")
        if warmup_frames < 0:
            raise ValueError(f"warmup_frames must be >= 0, got {warmup_frames}")
        self.warmup_frames = int(warmup_frames)
        self.register_buffer("p0", torch.tensor(float(p0), dtype=torch.float64))
        self.register_buffer("decay", torch.tensor(float(decay), dtype=torch.float64))
        self.register_buffer("p_min", torch.tensor(float(p_min), dtype=torch.float64))
        self.register_buffer("frames", torch.zeros((), dtype=torch.int64))
        # A multiplier of the decayed p set by an evidence-driven schedule (ControllerTrust); not
        # persistent, so checkpoints without it still load (the schedule restores it).
        self.register_buffer("scale", torch.ones((), dtype=torch.float64), persistent=False)

    @property
    def p(self) -> float:
        """Current probability of using the controller."""
        # Python floats, buffers read from ``_buffers``: this runs every env step, where five scalar tensor
        # ops cost ~10× more and nn.Module's attribute lookup of a buffer ~1 µs each.
        b = self._buffers
        decayed = b["frames"].item() - self.warmup_frames
        if decayed < 0:
            return 1.0
        return max(b["scale"].item() * b["p0"].item() * b["decay"].item() ** decayed, b["p_min"].item())

    def step(self, n_frames: int = 1) -> None:
        """Advance the schedule by ``n_frames`` env steps."""
        if n_frames < 0:
            raise ValueError(f"n_frames must be >= 0, got {n_frames}")
        self._buffers["frames"].add_(int(n_frames))

    def set_frames(self, n_frames: int) -> None:
        """Set the number of env steps the schedule has seen."""
        self.frames.fill_(int(n_frames))

    def sample(self, shape, device=None) -> torch.Tensor:
        """A bool tensor of ``shape``, each entry True with probability :attr:`p`."""
        # One in-place op: half the cost of ``torch.rand(shape) < p`` at the batch sizes of a collector.
        return torch.empty(shape, dtype=torch.bool, device=device).bernoulli_(self.p)

    def draws(self, n: int) -> list[bool]:
        """``n`` draws as Python bools, each True with probability :attr:`p` (uniforms from torch's global
        generator): :meth:`sample` for a collector's per-step path, where a bool tensor would then
        have to be asked whether any of it is True. At p = 0 or 1 nothing is drawn."""
        p = self.p
        if p <= 0.0:
            return [False] * n
        if p >= 1.0:
            return [True] * n
        return [u < p for u in torch.rand(n, dtype=torch.float64).tolist()]

    def extra_repr(self) -> str:
        warmup = f", warmup_frames={self.warmup_frames}" if self.warmup_frames else ""
        return (f"p0={float(self.p0)}, decay={float(self.decay)}, p_min={float(self.p_min)}{warmup}, "
                f"frames={int(self.frames)}, p={self.p:.4f}")
