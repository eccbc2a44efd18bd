"""OpenAIChatClient against a fake OpenAI-compatible HTTP server: retries with backoff on transient
errors, clear errors on auth failures and unknown models, timeouts, recording."""
import json
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import pytest

pytest.importorskip("openai")

from torchrl_rlingua.llm.clients import (LLMAuthError, LLMConnectionError, LLMModelNotFoundError, OpenAIChatClient,
                                         RecordingClient)
from torchrl_rlingua.llm.transcript import Transcript

OK = {"id": "c1", "object": "chat.completion", "created": 0, "model": "tiny",
      "choices": [{"index": 0, "message": {"role": "assistant", "content": "hello"}, "finish_reason": "stop"}],
      "usage": {"prompt_tokens": 3, "completion_tokens": 1, "total_tokens": 4}}


class FakeServer:
    """Answers POST /v1/chat/completions from a script of (status, body, delay_s); GET /v1/models lists models."""

    def __init__(self, script, models=("tiny",)):
        self.script, self.models, self.requests = list(script), list(models), []
        outer = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *a):
                pass

            def _send(self, status, body):
                data = json.dumps(body).encode()
                self.send_response(status)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(data)))
                self.end_headers()
                self.wfile.write(data)

            def do_GET(self):
                if self.path.endswith("/models"):
                    self._send(200, {"object": "list", "data": [{"id": m, "object": "model", "owned_by": "x"}
                                                                for m in outer.models]})
                else:
                    self._send(404, {"error": {"message": "no such path"}})

            def do_POST(self):
                n = int(self.headers.get("Content-Length", 0))
                outer.requests.append(json.loads(self.rfile.read(n)))
                status, body, delay = outer.script.pop(0) if outer.script else (200, OK, 0)
                if delay:
                    time.sleep(delay)
                self._send(status, body)

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.httpd.shutdown()
        self.httpd.server_close()


def err(status, message, code=None):
    return (status, {"error": {"message": message, "type": "invalid_request_error", "code": code}}, 0)


MSGS = [{"role": "user", "content": "hi"}]


def client(url, **kw):
    sleeps = []
    kw.setdefault("max_retries", 3)
    c = OpenAIChatClient(model=kw.pop("model", "tiny"), base_url=url, api_key="k", sleep=sleeps.append,
                         timeout=kw.pop("timeout", 5.0), **kw)
    return c, sleeps


def test_success_and_recording():
    with FakeServer([]) as srv:
        c, _ = client(srv.url, temperature=0.0, max_tokens=32)
        t = Transcript(task="T", design="human_feedback")
        rec = RecordingClient(c, t)
        out = rec.complete(MSGS, task="T", stage="s1")
    assert out.text == "hello" and out.model == "tiny" and out.usage["total_tokens"] == 4
    assert srv.requests[0]["messages"] == MSGS and srv.requests[0]["max_tokens"] == 32
    e = t.exchanges[0]
    assert e.stage == "s1" and e.response == "hello" and e.params == {"temperature": 0.0, "max_tokens": 32}
    assert e.messages == MSGS and e.timestamp and "tiny" in e.responder


def test_transient_errors_are_retried_with_backoff():
    with FakeServer([err(500, "boom"), err(503, "busy"), err(429, "slow down")]) as srv:
        c, sleeps = client(srv.url, backoff_s=1.0)
        out = c.complete(MSGS, task="T", stage="s")
    assert out.text == "hello" and len(srv.requests) == 4
    assert len(sleeps) == 3 and sleeps[0] <= sleeps[1] * 1.01 + 1 and all(0.5 <= s <= 4.0 for s in sleeps)


def test_retries_are_bounded():
    with FakeServer([err(500, "boom")] * 10) as srv:
        c, sleeps = client(srv.url, max_retries=2)
        with pytest.raises(LLMConnectionError, match="after 3 attempts"):
            c.complete(MSGS, task="PandaPush", stage="code_guidelines")
    assert len(srv.requests) == 3 and len(sleeps) == 2


def test_auth_error_is_clear_and_not_retried():
    with FakeServer([err(401, "Incorrect API key provided")]) as srv:
        c, sleeps = client(srv.url)
        with pytest.raises(LLMAuthError, match="rejected the API key"):
            c.complete(MSGS, task="T", stage="s")
    assert len(srv.requests) == 1 and sleeps == []


def test_unknown_model_lists_the_available_ones():
    with FakeServer([err(404, "The model `gpt-9` does not exist", "model_not_found")], models=("tiny", "qwen")) as srv:
        c, _ = client(srv.url, model="gpt-9")
        with pytest.raises(LLMModelNotFoundError, match=r"'gpt-9' is not served at .*available: qwen, tiny"):
            c.complete(MSGS, task="T", stage="s")


def test_timeout_is_retried_then_reported():
    with FakeServer([(200, OK, 2.0), (200, OK, 2.0)]) as srv:
        c, sleeps = client(srv.url, timeout=0.3, max_retries=1)
        t0 = time.monotonic()
        with pytest.raises(LLMConnectionError, match="Timeout"):
            c.complete(MSGS, task="T", stage="s")
        assert time.monotonic() - t0 < 1.9
    assert len(sleeps) == 1


def test_configuration_from_environment(monkeypatch):
    monkeypatch.setenv("OPENAI_BASE_URL", "http://127.0.0.1:9/v1")
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)
    monkeypatch.setenv("RLINGUA_MODEL", "env-model")
    c = OpenAIChatClient()
    assert c.model == "env-model" and c.base_url == "http://127.0.0.1:9/v1"
    monkeypatch.delenv("OPENAI_BASE_URL")
    with pytest.raises(LLMAuthError, match="OPENAI_API_KEY"):
        OpenAIChatClient()
