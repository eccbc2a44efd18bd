"""The pipe protocol between the host and the worker: length-prefixed JSON frames, never pickle.

A frame is a 4-byte little-endian length and that many bytes of UTF-8 JSON (an object). Arrays
travel as ``{"~a": [numbers], "s": shape, "t": "f8" | "i8" | "b1"}``; nothing else but JSON
numbers, strings, booleans, null, lists and string-keyed objects can cross, so a compromised
worker can at worst send wrong numbers, never code. Both sides bound what they accept: the host
drops (kills and restarts) a worker whose frame is larger than :data:`MAX_REPLY_BYTES`, is not
JSON, or does not have the expected shape; the worker never sends a frame larger than that (an
oversized result or message is replaced by a short error before it is sent).
"""
from __future__ import annotations

import json
import math
import os
import select
import struct
import time
from typing import Any, Optional

import numpy as np

__all__ = ["ProtocolError", "MAX_REPLY_BYTES", "MAX_REQUEST_BYTES", "MAX_ARRAY_NUMBERS", "write_frame", "FrameReader",
           "encode_value", "decode_value", "dumps"]

MAX_REPLY_BYTES = 1 << 18          # 256 KiB: a reply (results, errors, printed lines) never needs more
MAX_REQUEST_BYTES = 16 << 20       # what the worker accepts from the host (a batch of observations)
MAX_ARRAY_NUMBERS = 100_000        # numbers in one array crossing the pipe
MAX_DEPTH = 8                      # nesting of lists/objects crossing the pipe
_DTYPES = {"f8": np.float64, "i8": np.int64, "b1": np.bool_}


class ProtocolError(RuntimeError):
    """The other side broke the protocol (oversized, malformed or unexpected frame, or closed pipe)."""


def dumps(obj) -> bytes:
    return json.dumps(obj, separators=(",", ":"), allow_nan=True).encode()


def write_frame(fd: int, payload: bytes) -> None:
    data = struct.pack("<I", len(payload)) + payload
    view = memoryview(data)
    while view:
        n = os.write(fd, view)
        view = view[n:]


class FrameReader:
    """Reads frames from ``fd`` with a size limit and an optional deadline (``time.monotonic``)."""

    def __init__(self, fd: int, max_bytes: int):
        self.fd, self.max_bytes = fd, max_bytes
        self.buf = bytearray()

    def _fill(self, n: int, deadline: Optional[float]) -> None:
        while len(self.buf) < n:
            if deadline is not None:
                left = deadline - time.monotonic()
                if left <= 0 or not select.select([self.fd], [], [], left)[0]:
                    raise TimeoutError("no frame before the deadline")
            chunk = os.read(self.fd, max(65536, n - len(self.buf)))
            if not chunk:
                raise EOFError("the other side closed the pipe")
            self.buf += chunk

    def read(self, deadline: Optional[float] = None) -> dict:
        self._fill(4, deadline)
        (n,) = struct.unpack_from("<I", self.buf)
        if n > self.max_bytes:
            raise ProtocolError(f"frame of {n} bytes (limit {self.max_bytes})")
        self._fill(4 + n, deadline)
        payload = bytes(self.buf[4:4 + n])
        del self.buf[:4 + n]
        try:
            obj = json.loads(payload)
        except (ValueError, RecursionError) as err:
            raise ProtocolError(f"frame is not JSON ({type(err).__name__})") from None
        if not isinstance(obj, dict):
            raise ProtocolError("frame is not a JSON object")
        return obj

    def pending(self) -> bool:
        return bool(self.buf)


# --- values ---------------------------------------------------------------------------------------
def encode_value(x, depth: int = 0):
    """A JSON-able copy of an input or result value (arrays, numbers, strings, lists of those)."""
    if isinstance(x, np.ndarray):
        kind = x.dtype.kind
        if kind == "f" or kind == "c":
            code, arr = "f8", x.astype(np.float64, copy=False)
        elif kind in "iu":
            code, arr = "i8", x.astype(np.int64, copy=False)
        elif kind == "b":
            code, arr = "b1", x
        else:
            raise TypeError(f"arrays of dtype {x.dtype.str!r} cannot be sent to the sandbox worker")
        if arr.size > MAX_ARRAY_NUMBERS:
            raise ValueError(f"array of {arr.size} numbers (limit {MAX_ARRAY_NUMBERS})")
        return {"~a": arr.ravel().tolist(), "s": list(arr.shape), "t": code}
    if x is None or isinstance(x, (bool, str)):
        return x
    if isinstance(x, (int, np.integer)):
        v = int(x)
        if abs(v) > 2 ** 63:
            raise ValueError("integer too large to send to the sandbox worker")
        return v
    if isinstance(x, (float, np.floating)):
        return float(x)
    if isinstance(x, (list, tuple)):
        if depth >= MAX_DEPTH or len(x) > MAX_ARRAY_NUMBERS:
            raise ValueError("nested or long list cannot be sent to the sandbox worker")
        return [encode_value(v, depth + 1) for v in x]
    if hasattr(x, "__array__") and not isinstance(x, (dict, set)):
        return encode_value(np.array(x), depth)
    raise TypeError(f"a {type(x).__name__} cannot be sent to the sandbox worker")


def decode_value(x, depth: int = 0):
    """The inverse of :func:`encode_value`; anything unexpected raises :class:`ProtocolError`."""
    if x is None or isinstance(x, (bool, int, float, str)):
        return x
    if depth >= MAX_DEPTH:
        raise ProtocolError("value nested too deeply")
    if isinstance(x, list):
        if len(x) > MAX_ARRAY_NUMBERS:
            raise ProtocolError("list too long")
        return [decode_value(v, depth + 1) for v in x]
    if isinstance(x, dict) and set(x) == {"~a", "s", "t"}:
        data, shape, code = x["~a"], x["s"], x["t"]
        if code not in _DTYPES or not isinstance(data, list) or not isinstance(shape, list) or len(shape) > 32:
            raise ProtocolError("malformed array")
        if not all(isinstance(d, int) and not isinstance(d, bool) and 0 <= d <= MAX_ARRAY_NUMBERS for d in shape):
            raise ProtocolError("malformed array shape")
        if math.prod(shape) != len(data) or len(data) > MAX_ARRAY_NUMBERS:
            raise ProtocolError("array data does not match its shape")
        if not all(type(v) in (int, float, bool) for v in data):
            raise ProtocolError("array data is not numbers")
        try:
            return np.array(data, dtype=_DTYPES[code]).reshape(shape)
        except (ValueError, OverflowError, TypeError):
            raise ProtocolError("malformed array data") from None
    raise ProtocolError(f"unexpected value of type {type(x).__name__}")


def get(obj: dict, key: str, types, default: Any = ...):
    """``obj[key]`` checked against ``types`` (a ProtocolError otherwise)."""
    if key not in obj:
        if default is ...:
            raise ProtocolError(f"frame has no {key!r}")
        return default
    v = obj[key]
    if not isinstance(v, types) or (isinstance(v, bool) and bool not in (types if isinstance(types, tuple) else (types,))):
        raise ProtocolError(f"frame field {key!r} has the wrong type")
    return v
