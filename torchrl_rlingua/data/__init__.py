"""Replay-buffer pieces: hindsight relabelling across the two buffers."""
from .her import GoalRelabel, GoalStore

__all__ = ["GoalRelabel", "GoalStore"]
