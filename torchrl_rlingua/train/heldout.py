"""Held-out evaluation of a trained run (``rlingua eval``): its actors on fresh episodes, and a video.

The episodes are eval rounds ``1000, 1001, ...`` of the run's seed, which no training-time
evaluation uses (those are rounds 0, 1, ... and the step-0 round). Every weight set of the last
checkpoint plays the same episodes: the live actor, TD3's target actor (a Polyak average of the live
weights) and, for runs trained with ``eval_average``, that slower average; the run's controller can
play them too. Each entry also says how its failed episodes failed (:mod:`.failures`).
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import numpy as np
import torch

from ..evaluation import eval_round_seed, evaluate_policy
from .failures import FailureDiagnostics
from .run_dir import Run

FIRST_HELDOUT_ROUND = 1000  # far past any run's own eval rounds
EPISODES_PER_ROUND = 50


def heldout_rounds(run: Run, episodes: int) -> list[tuple[int, int]]:
    """``(episodes, seed)`` of each held-out eval round."""
    rounds = [min(EPISODES_PER_ROUND, episodes - k) for k in range(0, episodes, EPISODES_PER_ROUND)]
    return [(n, eval_round_seed(run.config.seed, FIRST_HELDOUT_ROUND + i)) for i, n in enumerate(rounds)]


def _play(env, policy, rounds: list[tuple[int, int]]) -> dict:
    """``{"success", "success_final", "success_ever", "stderr", "episodes", "failures"}`` of ``policy``."""
    failures = FailureDiagnostics(env)
    results = [evaluate_policy(env, policy, n, seed=s, on_episode=failures) for n, s in rounds]
    total = sum(n for n, _ in rounds)

    def share(attr):
        return sum(getattr(r, attr) * n for r, (n, _) in zip(results, rounds)) / total

    rate = share("success_rate")
    return {"success": rate, "success_final": share("final_success_rate"), "success_ever": share("ever_success_rate"),
            "stderr": math.sqrt(rate * (1 - rate) / total), "episodes": total, "failures": failures.summary()}


def heldout_success(run: Run, episodes: int = 200) -> dict:
    """``{weights: {"success", "success_final", "success_ever", "stderr", "episodes", "failures"}}`` on
    ``episodes`` held-out episodes; ``failures``: :meth:`.FailureDiagnostics.summary`."""
    env = run.make_env()
    actor, weights = run.load_actor(env)
    rounds = heldout_rounds(run, episodes)
    out = {}
    for name, params in weights.items():
        with params.to_module(actor):
            out[name] = _play(env, actor, rounds)
    env.close()
    return out


def heldout_controller(run: Run, episodes: int = 200) -> dict:
    """The run's controller alone on the same held-out episodes as :func:`heldout_success` (same entries)."""
    from .builders import make_controller

    env = run.make_env(residual=False)
    out = _play(env, make_controller(run.config, env), heldout_rounds(run, episodes))
    env.close()
    return out


def record_video(run: Run, path: str | Path, *, episodes: int = 3, weights: Optional[str] = None,
                 fps: int = 15) -> Path:
    """Render ``episodes`` deterministic held-out episodes of the run's actor to ``path`` (``.gif`` or ``.mp4``).

    Frames come from the env's ``rgb_array`` render through TorchRL's ``VideoRecorder`` transform.
    ``weights``: ``"live"``, ``"target"`` or ``"average"`` (default: the one the run hands over, :attr:`Run.deployed`).
    """
    from torchrl.record import VideoRecorder

    path = Path(path)
    if path.suffix not in (".gif", ".mp4"):
        raise ValueError(f"video file must end in .gif or .mp4, got {path.name}")
    env = run.make_env(pixels=True)
    actor, sets = run.load_actor(env)
    name = weights or run.deployed
    if name not in sets:
        raise ValueError(f"the run has no {name!r} weights; it has {list(sets)}")
    frames: list = []
    recorder = VideoRecorder(logger=_FrameSink(frames), tag="episode", in_keys=["pixels"], skip=1)
    env.append_transform(recorder)
    with sets[name].to_module(actor):
        evaluate_policy(env, actor, episodes, seed=eval_round_seed(run.config.seed, FIRST_HELDOUT_ROUND))
    recorder.dump()
    env.close()
    if not frames:
        raise RuntimeError("the env rendered no frames")
    _write_frames(np.concatenate(frames, 0), path, fps)
    return path


class _FrameSink:
    """A logger VideoRecorder can dump into: keeps the frames (``[T, H, W, 3]`` uint8)."""

    def __init__(self, frames: list):
        self.frames = frames

    def log_video(self, name, video, step=None, **kwargs):
        video = video.detach().cpu() if isinstance(video, torch.Tensor) else torch.as_tensor(video)
        video = video.reshape(-1, *video.shape[-3:])  # [T, C, H, W]
        self.frames.append(video.permute(0, 2, 3, 1).numpy().astype(np.uint8))


def video_writer_problem(path: Path) -> Optional[str]:
    """Why a video cannot be written to ``path`` here (None if it can): checked before any episode is played."""
    if path.suffix not in (".gif", ".mp4"):
        return f"write a .gif or an .mp4, not {path.suffix or 'a file without a suffix'}"
    if not path.parent.exists():
        return f"no such folder {path.parent}"
    if path.suffix == ".mp4":
        try:
            import imageio.v2  # noqa: F401
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            return "writing .mp4 needs imageio with ffmpeg: pip install 'torchrl-rlingua[video]' (or write a .gif)"
    return None


def _write_frames(frames: np.ndarray, path: Path, fps: int) -> None:
    problem = video_writer_problem(path)
    if problem:
        raise ValueError(f"{path}: {problem}")
    if path.suffix == ".gif":
        from PIL import Image

        images = [Image.fromarray(f) for f in frames]
        images[0].save(path, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
        return
    import imageio.v2 as imageio

    imageio.mimwrite(path, list(frames), fps=fps)
