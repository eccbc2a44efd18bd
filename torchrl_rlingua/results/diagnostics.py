"""Helpers of the diagnostics in ``benchmarks/`` (bc_probe, label_error, stack_progress, action_swap):
a run's replay buffers and how its actor's finger commands agree with the controller's labels."""
from __future__ import annotations

from pathlib import Path

import torch
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from ..train import load_run


def load_buffer(run: str | Path, name: str) -> TensorDictReplayBuffer:
    """The run's checkpointed ``name`` buffer (``"llm_buffer"``: R_LLM, ``"rl_buffer"``: R_RL)."""
    run = Path(run)
    folder = next((run / "checkpoint" / "components").glob(f"*-{name}"), None)
    if folder is None:
        raise FileNotFoundError(f"no {name} in {run / 'checkpoint'}: was the run trained with a controller?")
    rb = TensorDictReplayBuffer(storage=LazyTensorStorage(load_run(run).replay_capacity))
    rb.loads(folder)
    return rb


def newest_transitions(rb: TensorDictReplayBuffer, n: int):
    """The ``n`` most recently stored transitions (fewer if the buffer holds fewer), oldest first."""
    if len(rb) == rb.storage.max_size:
        raise ValueError("the buffer is full, so its storage order is no longer time order")
    return rb.storage[max(len(rb) - n, 0): len(rb)]


def finger_report(pred: torch.Tensor, label: torch.Tensor) -> list[str]:
    """Finger command (last action dim) of ``pred`` vs ``label`` (``[N, A]``): error and sign agreement,
    split into saturated labels (|a| ≥ 0.5: open or close) and gentle ones (|a| < 0.5)."""
    finger, err = label[:, -1], (pred[:, -1] - label[:, -1]).pow(2)
    lines = []
    for name, rows in (("saturated |a| >= 0.5", finger.abs() >= 0.5), ("gentle |a| < 0.5", finger.abs() < 0.5)):
        if rows.any():
            agree = ((pred[rows, -1] > 0) == (finger[rows] > 0)).float().mean()
            lines.append(f"finger labels {name}: {rows.float().mean():.2f} of steps, error {err[rows].mean():.3f}, "
                         f"sign agreement {agree:.2f}")
    return lines
