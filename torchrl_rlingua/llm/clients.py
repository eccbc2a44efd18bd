"""LLM clients: one interface, three implementations.

* :class:`OpenAIChatClient` -- any OpenAI-compatible chat-completions endpoint (OpenAI, vLLM,
  llama.cpp's server, Ollama, LM Studio, ...) through the ``openai`` package;
* :class:`ReplayClient` -- answers from recorded transcripts, strictly (a prompt that is not in the
  record is an error naming the task and the stage, never a silent fallback);
* :class:`ScriptedClient` -- answers from a list or a function (tests, authored dialogues).

Every client returns a :class:`Completion`; the synthesis pipeline records each exchange into a
:class:`~torchrl_rlingua.llm.transcript.Transcript`. :class:`RecordingClient` does the same for
code that calls a client directly.
"""
from __future__ import annotations

import json
import os
import random
import threading
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Optional, Sequence, Union

from ..sandbox.errors import bounded_text
from .transcript import Exchange, Transcript, now_iso

__all__ = [
    "Completion", "LLMClient", "OpenAIChatClient", "ReplayClient", "ScriptedClient", "RecordingClient",
    "LLMError", "LLMAuthError", "LLMModelNotFoundError", "LLMConnectionError", "LLMResponseError", "ReplayMissError",
]


class LLMError(RuntimeError):
    """Base class of the client errors."""


class LLMAuthError(LLMError):
    """The endpoint rejected the API key (HTTP 401/403)."""


class LLMModelNotFoundError(LLMError):
    """The endpoint does not serve the requested model."""


class LLMConnectionError(LLMError):
    """The endpoint could not be reached, or kept failing, after the bounded retries."""


class LLMResponseError(LLMError):
    """The endpoint answered, but not with a usable chat completion."""


#: bytes of a chat-completion answer read at most (a 2 048-token reply is ~10 KB of JSON)
MAX_REPLY_BYTES = 1_000_000


class ReplayMissError(LLMError):
    """A replayed dialogue was asked a prompt that is not in the record."""

    def __init__(self, task: str, stage: str, detail: str):
        self.task, self.stage, self.detail = task, stage, detail
        super().__init__(f"replay miss for task {task!r}, stage {stage!r}: {detail}")


@dataclass
class Completion:
    text: str
    model: str
    params: dict = field(default_factory=dict)
    responder: str = ""
    latency_s: Optional[float] = None
    usage: Optional[dict] = None


class LLMClient(ABC):
    """``complete(messages, task=..., stage=...) -> Completion``.

    ``messages`` is the whole conversation so far (OpenAI chat format: ``{"role", "content"}``);
    ``task`` and ``stage`` name where in the pipeline the request comes from (replay and error
    messages use them).
    """

    @abstractmethod
    def complete(self, messages: Sequence[dict], *, task: str, stage: str) -> Completion:
        ...

    def describe(self) -> str:
        return type(self).__name__


# ------------------------------------------------------------------------------------------
# OpenAI-compatible endpoints
# ------------------------------------------------------------------------------------------
class OpenAIChatClient(LLMClient):
    """Chat completions from an OpenAI-compatible endpoint.

    Args:
        model: model name; default ``$RLINGUA_MODEL`` or ``$OPENAI_MODEL``.
        base_url: endpoint, e.g. ``http://127.0.0.1:8080/v1``; default ``$OPENAI_BASE_URL`` (else
            OpenAI's own API).
        api_key: default ``$OPENAI_API_KEY``; local servers that ignore keys get a placeholder.
        temperature, max_tokens, seed, extra_params: request parameters (recorded in transcripts).
        timeout: seconds per request, in all (an endpoint that drips its answer is cut off there).
        max_reply_bytes: the most bytes of an answer read; a longer one is an error.
        max_retries: retries of transient failures (connection errors, timeouts, HTTP 408/409/429/5xx)
            with exponential backoff from ``backoff_s`` (capped at ``max_backoff_s``, with jitter).
            Authentication failures and unknown models are not retried.
    """

    def __init__(
        self,
        model: Optional[str] = None,
        base_url: Optional[str] = None,
        api_key: Optional[str] = None,
        *,
        temperature: float = 0.2,
        max_tokens: int = 2048,
        seed: Optional[int] = None,
        timeout: float = 120.0,
        max_retries: int = 4,
        backoff_s: float = 1.0,
        max_backoff_s: float = 30.0,
        max_reply_bytes: int = MAX_REPLY_BYTES,
        extra_params: Optional[dict] = None,
        sleep: Callable[[float], None] = time.sleep,
    ):
        try:
            import openai
        except ImportError as err:
            raise LLMError("OpenAIChatClient needs the openai package: pip install openai") from err
        self._openai = openai
        self.model = model or os.environ.get("RLINGUA_MODEL") or os.environ.get("OPENAI_MODEL")
        if not self.model:
            raise LLMError("no model name: pass model=... (CLI: --model) or set RLINGUA_MODEL")
        self.base_url = base_url or os.environ.get("OPENAI_BASE_URL") or None
        key = api_key or os.environ.get("OPENAI_API_KEY")
        if not key:
            if self.base_url is None:
                raise LLMAuthError("no API key: set OPENAI_API_KEY (or pass --llm URL for a local server)")
            key = "not-needed"  # local OpenAI-compatible servers usually ignore the key
        self._key = key
        self.params = {"temperature": float(temperature), "max_tokens": int(max_tokens)}
        if seed is not None:
            self.params["seed"] = int(seed)
        self.params.update(extra_params or {})
        self.timeout = float(timeout)
        self.max_retries = int(max_retries)
        self.backoff_s, self.max_backoff_s = float(backoff_s), float(max_backoff_s)
        self.max_reply_bytes = int(max_reply_bytes)
        self._sleep = sleep
        self._client = self._new_client()

    def _new_client(self):
        # No redirects: the prompts go to the URL the user gave, or nowhere (a redirect is an error naming its target).
        return self._openai.OpenAI(api_key=self._key, base_url=self.base_url, timeout=self.timeout, max_retries=0,
                                   http_client=self._openai.DefaultHttpxClient(follow_redirects=False,
                                                                               timeout=self.timeout))

    def describe(self) -> str:
        return bounded_text(f"{self.model} at {self.base_url or 'api.openai.com'}", 200)

    def _available_models(self) -> Optional[list]:
        try:
            return sorted(bounded_text(str(m.id), 80) for m in self._within_deadline(lambda: list(self._client.models.list())))
        except Exception:  # noqa: BLE001 - only used to improve an error message
            return None

    def _model_error(self, err) -> LLMModelNotFoundError:
        models = self._available_models()
        where = self.base_url or "the OpenAI API"
        if models is not None and self.model not in models:
            shown = ", ".join(models[:20]) + (" ..." if len(models) > 20 else "")
            return LLMModelNotFoundError(bounded_text(f"model {self.model!r} is not served at {where}; available: "
                                                      f"{shown or 'none'}", 1000))
        return LLMModelNotFoundError(bounded_text(
            f"{where} answered 404 for model {self.model!r} ({err}); check the model name and that the URL ends in /v1", 600))

    def _within_deadline(self, request: Callable):
        """``request()`` in a thread, given ``timeout`` seconds in all: the HTTP client's own timeout is per
        read, so an endpoint that drips a byte at a time would hold the caller for ever. A request past
        the deadline is abandoned (its connections closed, a new client for the next one)."""
        box: dict = {}

        def run():
            try:
                box["r"] = request()
            except BaseException as err:  # noqa: BLE001 - handed to the caller
                box["e"] = err

        worker = threading.Thread(target=run, name="rlingua-llm-request", daemon=True)
        worker.start()
        worker.join(self.timeout)
        if worker.is_alive():
            stale, self._client = self._client, self._new_client()
            threading.Thread(target=stale.close, daemon=True).start()
            raise RequestTimeout(f"no complete answer within {self.timeout:g} s")
        if "e" in box:
            raise box["e"]
        return box["r"]

    def _request(self, messages: list) -> bytes:
        """The response body of one chat-completions request, read up to ``max_reply_bytes``."""
        create = self._client.chat.completions.with_streaming_response.create
        with create(model=self.model, messages=messages, **self.params) as response:
            chunks, size = [], 0
            for chunk in response.iter_bytes():
                size += len(chunk)
                if size > self.max_reply_bytes:
                    raise LLMResponseError(f"{self.describe()} answered with more than {self.max_reply_bytes} bytes "
                                           f"(limit max_reply_bytes; the request asked for {self.params['max_tokens']} tokens)")
                chunks.append(chunk)
        return b"".join(chunks)

    def _completion(self, body: bytes, task: str, stage: str) -> tuple:
        """``(text, model, usage)`` of a chat-completion body, or :class:`LLMResponseError` saying what is wrong."""
        where = f"{self.describe()} for {task}/{stage}"
        try:
            data = json.loads(body)
        except (ValueError, RecursionError):
            raise LLMResponseError(f"{where}: the answer is not a JSON chat completion") from None
        choices = data.get("choices") if isinstance(data, dict) else None
        first = choices[0] if isinstance(choices, list) and choices else None
        message = first.get("message") if isinstance(first, dict) else None
        content = message.get("content") if isinstance(message, dict) else None
        if isinstance(content, list):  # content parts: keep the text ones
            parts = [p.get("text") for p in content if isinstance(p, dict) and p.get("type") == "text"]
            content = "".join(p for p in parts if isinstance(p, str)) if parts else None
        if not isinstance(content, str):
            found = "no choices" if first is None else "no message" if message is None else \
                f"content of type {type(content).__name__}"
            raise LLMResponseError(f"{where}: the answer has no text content ({found})")
        model = data.get("model")
        model = bounded_text(model, 120) if isinstance(model, str) and model else self.model
        usage = data.get("usage")
        usage = {bounded_text(str(k), 40): v for k, v in list(usage.items())[:16]
                 if isinstance(v, (int, float)) and not isinstance(v, bool)} if isinstance(usage, dict) else None
        return content, model, usage

    def complete(self, messages: Sequence[dict], *, task: str, stage: str) -> Completion:
        oa = self._openai
        transient = (oa.APIConnectionError, oa.APITimeoutError, oa.RateLimitError, oa.InternalServerError,
                     RequestTimeout)
        last: Optional[BaseException] = None
        for attempt in range(self.max_retries + 1):
            t0 = time.monotonic()
            try:
                body = self._within_deadline(lambda: self._request(list(messages)))
            except oa.AuthenticationError as err:
                raise LLMAuthError(f"{self.describe()} rejected the API key (HTTP 401): {_said(err)}") from None
            except oa.PermissionDeniedError as err:
                raise LLMAuthError(f"{self.describe()}: permission denied (HTTP 403): {_said(err)}") from None
            except oa.NotFoundError as err:
                raise self._model_error(_said(err)) from None
            except oa.BadRequestError as err:
                text = str(err).lower()
                if "model" in text and ("not found" in text or "does not exist" in text or "unknown" in text):
                    raise self._model_error(_said(err)) from None
                raise LLMResponseError(f"{self.describe()} refused the request for {task}/{stage} (HTTP 400): "
                                       f"{_said(err)}") from None
            except transient as err:
                last = err
            except oa.APIStatusError as err:
                status = getattr(err, "status_code", 0)
                if status in (408, 409):
                    last = err
                elif 300 <= status < 400:
                    target = bounded_text(str(err.response.headers.get("location", "?")), 200)
                    raise LLMResponseError(f"{self.describe()} answered with a redirect (HTTP {status}) to {target}; "
                                           "requests are not redirected: pass the final URL as --llm") from None
                else:
                    raise LLMResponseError(f"{self.describe()} failed for {task}/{stage}: {_said(err)}") from None
            else:
                latency = time.monotonic() - t0
                text, model, usage = self._completion(body, task, stage)
                return Completion(text=text, model=model, params=dict(self.params),
                                  responder=f"model {self.model} via {self.base_url or 'api.openai.com'}",
                                  latency_s=round(latency, 3), usage=usage)
            if attempt < self.max_retries:
                delay = min(self.max_backoff_s, self.backoff_s * 2 ** attempt) * (0.5 + random.random() / 2)
                self._sleep(delay)
        raise LLMConnectionError(
            f"{self.describe()} kept failing for {task}/{stage} after {self.max_retries + 1} attempts: "
            f"{type(last).__name__}: {_said(last)}"
        )


class RequestTimeout(LLMError):
    """A request that gave no complete answer within the client's timeout (retried like a timeout)."""


def _said(err) -> str:
    """What an endpoint's error says, on one line, escaped and bounded (a server chooses this text)."""
    return bounded_text(str(err), 300)


# ------------------------------------------------------------------------------------------
# replay
# ------------------------------------------------------------------------------------------
def _norm(messages: Iterable[dict]) -> list:
    return [(m.get("role"), (m.get("content") or "").replace("\r\n", "\n")) for m in messages]


def _first_difference(recorded: list, asked: list) -> str:
    for i, (r, a) in enumerate(zip(recorded, asked)):
        if r == a:
            continue
        if r[0] != a[0]:
            return f"message {i} has role {a[0]!r}, the record has {r[0]!r}"
        rl, al = r[1].split("\n"), a[1].split("\n")
        for j, (x, y) in enumerate(zip(rl, al)):
            if x != y:
                return f"message {i} ({a[0]}), line {j + 1}: now {y[:120]!r}, recorded {x[:120]!r}"
        return f"message {i} ({a[0]}) has {len(al)} lines, the record has {len(rl)}"
    return f"the conversation has {len(asked)} messages, the record has {len(recorded)}"


class ReplayClient(LLMClient):
    """Answers from recorded transcripts: ``ReplayClient("dir/")`` or ``ReplayClient([t1, t2])``.

    A request is answered only if a recorded exchange of the same task and stage has exactly the
    same messages; otherwise :class:`ReplayMissError` says which task and stage and where the
    prompt differs from the record. ``recorded_feedback(task, stage)`` returns the feedback text a
    recorded round sent (for ``--feedback replay``).
    """

    def __init__(self, source: Union[str, Path, Transcript, Sequence]):
        items = source if isinstance(source, (list, tuple)) else [source]
        self.transcripts: dict = {}
        for item in items:
            if isinstance(item, Transcript):
                self._add(item, "<memory>")
                continue
            path = Path(item)
            files = sorted(path.glob("*.json")) if path.is_dir() else [path]
            if not files:
                raise FileNotFoundError(f"no transcripts (*.json) in {path}")
            for f in files:
                self._add(Transcript.load(f), str(f))

    def _add(self, t: Transcript, origin: str) -> None:
        self.transcripts.setdefault(t.task, []).append((t, origin))

    def describe(self) -> str:
        return f"replay of {sorted(self.transcripts)}"

    def _exchanges(self, task: str, stage: str) -> list:
        if task not in self.transcripts:
            raise ReplayMissError(task, stage, f"no recorded dialogue for this task (recorded tasks: {sorted(self.transcripts)})")
        return [(e, t) for t, _ in self.transcripts[task] for e in t.exchanges if e.stage == stage]

    def complete(self, messages: Sequence[dict], *, task: str, stage: str) -> Completion:
        candidates = self._exchanges(task, stage)
        if not candidates:
            stages = sorted({e.stage for t, _ in self.transcripts[task] for e in t.exchanges})
            raise ReplayMissError(task, stage, f"the record has no exchange at this stage (recorded stages: {stages})")
        asked = _norm(messages)
        for e, t in candidates:
            if _norm(e.messages) == asked:
                return Completion(text=e.response, model=e.model, params=dict(e.params),
                                  responder=f"replay of: {e.responder or t.responder}", latency_s=0.0, usage=e.usage)
        detail = _first_difference(_norm(candidates[-1][0].messages), asked)
        raise ReplayMissError(task, stage, f"the prompt differs from the recorded one ({detail}); re-record the dialogue "
                                           "(python tools/record_dialogues.py in a source checkout) or use a live LLM")

    def recorded_feedback(self, task: str, stage: str) -> str:
        candidates = self._exchanges(task, stage)
        if not candidates:
            raise ReplayMissError(task, stage, "the record has no feedback round at this stage")
        last_user = [m for m in candidates[-1][0].messages if m.get("role") == "user"][-1]
        return last_user["content"]


# ------------------------------------------------------------------------------------------
# scripted answers and recording
# ------------------------------------------------------------------------------------------
class ScriptedClient(LLMClient):
    """Answers from a list (in order) or from ``fn(messages, task, stage) -> str``."""

    def __init__(self, replies, *, model: str = "scripted", responder: str = "scripted test client; no model was called"):
        self._fn = replies if callable(replies) else None
        self._replies = list(replies) if not callable(replies) else []
        self.model, self.responder = model, responder
        self.calls: list = []

    def complete(self, messages: Sequence[dict], *, task: str, stage: str) -> Completion:
        self.calls.append((task, stage, [dict(m) for m in messages]))
        if self._fn is not None:
            text = self._fn(list(messages), task, stage)
        else:
            if not self._replies:
                raise LLMError(f"ScriptedClient ran out of replies at {task}/{stage}")
            text = self._replies.pop(0)
        return Completion(text=text, model=self.model, params={}, responder=self.responder, latency_s=0.0)


class RecordingClient(LLMClient):
    """Wraps a client and appends every exchange to ``transcript`` (saved after each when ``path``)."""

    def __init__(self, inner: LLMClient, transcript: Transcript, path=None):
        self.inner, self.transcript, self.path = inner, transcript, path

    def describe(self) -> str:
        return self.inner.describe()

    def complete(self, messages: Sequence[dict], *, task: str, stage: str) -> Completion:
        c = self.inner.complete(messages, task=task, stage=stage)
        self.transcript.add(Exchange(stage=stage, messages=[dict(m) for m in messages], response=c.text, model=c.model,
                                     params=c.params, timestamp=now_iso(), responder=c.responder,
                                     latency_s=c.latency_s, usage=c.usage))
        if self.path is not None:
            self.transcript.save(self.path)
        return c
