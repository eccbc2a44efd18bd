"""JSON transcripts of LLM dialogues: every exchange with its prompt messages, model, parameters,
response, timestamp and who answered it."""
from __future__ import annotations

import datetime as _dt
import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Optional

FORMAT = "rlingua-transcript/1"

__all__ = ["Exchange", "Transcript", "FORMAT", "now_iso"]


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
        path.write_text(json.dumps(self.to_dict(), indent=2, ensure_ascii=False) + "\n")
        return path

    @classmethod
    def from_dict(cls, d: dict) -> "Transcript":
        if d.get("format") != FORMAT:
            raise ValueError(f"not an rlingua transcript (format {d.get('format')!r}, expected {FORMAT!r})")
        exchanges = [Exchange(**e) for e in d.get("exchanges", [])]
        fields = {k: v for k, v in d.items() if k not in ("format", "exchanges")}
        return cls(exchanges=exchanges, **fields)

    @classmethod
    def load(cls, path) -> "Transcript":
        path = Path(path)
        try:
            data = json.loads(path.read_text())
        except json.JSONDecodeError as err:
            raise ValueError(f"{path}: invalid JSON: {err}") from None
        try:
            return cls.from_dict(data)
        except (TypeError, ValueError) as err:
            raise ValueError(f"{path}: {err}") from None
