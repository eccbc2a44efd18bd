"""JSON transcripts of LLM dialogues: every exchange with its prompt messages, model, parameters,
response, timestamp and who answered it."""
from __future__ import annotations

import datetime as _dt
import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Optional

from ..atomic_files import write_text_atomic

FORMAT = "rlingua-transcript/1"

__all__ = ["Exchange", "Transcript", "TranscriptError", "FORMAT", "now_iso"]


class TranscriptError(ValueError):
    """A transcript file that cannot be replayed (not JSON, not UTF-8, or not the transcript format)."""


def now_iso() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


@dataclass
class Exchange:
    """One request/response. ``messages`` is the whole conversation sent (system, user, assistant ...)."""

    stage: str
    messages: list
    response: str
    model: str
    params: dict = field(default_factory=dict)
    timestamp: str = field(default_factory=now_iso)
    responder: str = ""
    latency_s: Optional[float] = None
    usage: Optional[dict] = None


@dataclass
class Transcript:
    """A whole synthesis dialogue of one task.

    ``rounds`` holds one summary per evaluated candidate (round index, success rate, ...);
    ``final_code`` the code of the controller written out.
    """

    task: str
    design: str
    responder: str = ""
    created: str = field(default_factory=now_iso)
    exchanges: list = field(default_factory=list)
    rounds: list = field(default_factory=list)
    final_code: Optional[str] = None
    final_round: Optional[int] = None
    notes: dict = field(default_factory=dict)

    def add(self, exchange: Exchange) -> None:
        self.exchanges.append(exchange)

    def to_dict(self) -> dict:
        d = asdict(self)
        return {"format": FORMAT, **d}

    def save(self, path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        return write_text_atomic(path, json.dumps(self.to_dict(), indent=2, ensure_ascii=False) + "\n")

    @classmethod
    def from_dict(cls, d: dict) -> "Transcript":
        if not isinstance(d, dict) or d.get("format") != FORMAT:
            found = d.get("format") if isinstance(d, dict) else type(d).__name__
            raise TranscriptError(f"not an rlingua transcript (format {str(found)[:40]!r}, expected {FORMAT!r})")
        raw = d.get("exchanges", [])
        if not isinstance(raw, list) or not all(isinstance(e, dict) for e in raw):
            raise TranscriptError("'exchanges' must be a list of objects")
        exchanges = []
        for i, e in enumerate(raw):
            try:
                ex = Exchange(**e)
            except TypeError as err:
                raise TranscriptError(f"exchange {i}: {err}") from None
            messages_ok = isinstance(ex.messages, list) and all(
                isinstance(m, dict) and isinstance(m.get("content", ""), str) for m in ex.messages)
            if not (isinstance(ex.stage, str) and isinstance(ex.response, str) and messages_ok):
                raise TranscriptError(f"exchange {i}: 'stage' and 'response' must be strings and 'messages' a list "
                                      "of {role, content} objects")
            exchanges.append(ex)
        fields = {k: v for k, v in d.items() if k not in ("format", "exchanges")}
        for key in ("task", "design"):
            if not isinstance(fields.get(key), str):
                raise TranscriptError(f"{key!r} must be a string")
        try:
            return cls(exchanges=exchanges, **fields)
        except TypeError as err:
            raise TranscriptError(str(err)) from None

    @classmethod
    def load(cls, path) -> "Transcript":
        path = Path(path)
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except json.JSONDecodeError as err:
            raise TranscriptError(f"{path}: invalid JSON: {err}") from None
        except UnicodeDecodeError:
            raise TranscriptError(f"{path}: not UTF-8 text") from None
        except RecursionError:
            raise TranscriptError(f"{path}: nested too deeply") from None
        try:
            return cls.from_dict(data)
        except (TypeError, ValueError) as err:
            raise TranscriptError(f"{path}: {err}") from None
