"""OpenAIChatClient against a fake OpenAI-compatible HTTP server: retries with backoff on transient
errors, clear errors on auth failures and unknown models, timeouts, recording."""
import json
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import pytest

pytest.importorskip("openai")

from torchrl_rlingua.llm.clients import (LLMAuthError, LLMConnectionError, LLMModelNotFoundError, LLMResponseError,
                                         OpenAIChatClient, RecordingClient)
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
                if callable(body):  # the handler writes the answer itself (dripping it, say)
                    return body(self)
                data = body if isinstance(body, bytes) else json.dumps(body).encode()
                self.send_response(status)
                self.send_header("Content-Type", "application/json")
                if status in (301, 302, 307, 308):
                    self.send_header("Location", f"http://127.0.0.1:9/v1{self.path}")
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


# -- a hostile or broken endpoint (red-team round 7) ------------------------------------------


def drip(handler):
    """Valid headers, then one byte of the body every 0.2 s, for ever (each read is within the timeout)."""
    handler.send_response(200)
    handler.send_header("Content-Type", "application/json")
    handler.send_header("Content-Length", "100000000")
    handler.end_headers()
    try:
        while True:
            handler.wfile.write(b" ")
            handler.wfile.flush()
            time.sleep(0.2)
    except OSError:
        pass


def test_a_dripping_endpoint_is_cut_off_at_the_timeout_in_all():
    with FakeServer([(200, drip, 0)]) as srv:
        c, _ = client(srv.url, timeout=1.0, max_retries=0)
        t0 = time.monotonic()
        with pytest.raises(LLMConnectionError, match="no complete answer within 1 s"):
            c.complete(MSGS, task="T", stage="s")
        assert time.monotonic() - t0 < 8.0  # without the deadline: until the server stops


def test_an_oversized_answer_is_refused_without_reading_it_all():
    big = json.dumps({**OK, "choices": [{"index": 0, "message": {"role": "assistant", "content": "x" * 3_000_000},
                                         "finish_reason": "stop"}]}).encode()
    with FakeServer([(200, big, 0)]) as srv:
        c, _ = client(srv.url, max_retries=0)
        with pytest.raises(LLMResponseError, match="more than 1000000 bytes"):
            c.complete(MSGS, task="T", stage="s")


@pytest.mark.parametrize("body", [b'{"choices": [', b"[" * 100_000, b'{"choices": {"0": 1}}', b'{"choices": [1]}',
                                  b'{"choices": [{"message": "hi"}]}', b'{"choices": [{"message": {"content": 7}}]}',
                                  b'{"choices": "abc"}', b"<html>busy</html>"],
                         ids=["truncated", "deep", "dict", "int-choice", "str-message", "int-content", "str-choices", "html"])
def test_a_malformed_answer_is_one_error_naming_the_problem(body):
    with FakeServer([(200, body, 0)]) as srv:
        c, _ = client(srv.url, max_retries=0)
        with pytest.raises(LLMResponseError) as info:
            c.complete(MSGS, task="T", stage="s")
    text = str(info.value)
    assert "T/s" in text and len(text.splitlines()) == 1 and ("not a JSON" in text or "no text content" in text)


def test_content_parts_and_a_broken_usage_are_read_as_text():
    body = {**OK, "usage": "lots", "choices": [{"index": 0, "message": {"role": "assistant", "content": [
        {"type": "text", "text": "def controller"}, {"type": "image_url"}, {"type": "text", "text": "(a): ..."}]}}]}
    with FakeServer([(200, body, 0)]) as srv:
        out = client(srv.url)[0].complete(MSGS, task="T", stage="s")
    assert out.text == "def controller(a): ..." and out.usage is None


def test_server_text_in_errors_is_escaped_and_bounded():
    evil = "\x1b]0;PWNED\x07\x1b[31mred\u202e" + "m" * 100_000
    for script, kind in (([err(400, evil)], LLMResponseError), ([err(500, evil)] * 2, LLMConnectionError)):
        with FakeServer(script) as srv:
            c, _ = client(srv.url, max_retries=len(script) - 1)
            with pytest.raises(kind) as info:
                c.complete(MSGS, task="T", stage="s")
        text = str(info.value)
        assert text.isprintable() and len(text) < 2000, text[:200]


def test_a_redirect_is_not_followed():
    with FakeServer([err(307, "moved")]) as srv:
        c, _ = client(srv.url, max_retries=0)
        with pytest.raises(LLMResponseError, match=r"redirect \(HTTP 307\) to http://127.0.0.1:9/v1"):
            c.complete(MSGS, task="T", stage="s")
    assert len(srv.requests) == 1
