"""Pull the controller code out of an LLM reply (fenced or not, with prose around it)."""
from __future__ import annotations

import ast
import re
import textwrap
from typing import Optional

__all__ = ["NoCodeError", "extract_code", "code_blocks"]


class NoCodeError(ValueError):
    """The reply contains no usable Python code defining the entry function."""


_FENCE = re.compile(r"^[ \t]*(`{3,}|~{3,})[ \t]*([A-Za-z0-9_+.-]*)[^\n]*$", re.MULTILINE)
_PY_LANGS = {"", "python", "python3", "py", "py3", "python3.11", "ipython", "pycon", "numpy"}
_CODE_START = re.compile(r"^(import |from \S+ import |def |@|[A-Za-z_][A-Za-z0-9_]*\s*(:[^=]+)?=[^=]|#)")


def code_blocks(reply: str) -> list:
    """Fenced blocks as ``(language, code)``; an unterminated last fence runs to the end of the reply."""
    text = reply.replace("\r\n", "\n").replace("\r", "\n")
    blocks = []
    pos = 0
    while True:
        m = _FENCE.search(text, pos)
        if not m:
            break
        fence, lang = m.group(1), m.group(2).lower()
        body_start = m.end() + 1
        closing = re.compile(r"^[ \t]*" + re.escape(fence[0]) + "{" + str(len(fence)) + r",}[ \t]*$", re.MULTILINE)
        c = closing.search(text, body_start)
        body = text[body_start:c.start()] if c else text[body_start:]
        indent = len(m.group(0)) - len(m.group(0).lstrip())
        if indent:  # fence indented inside a list item: dedent the body by the same amount
            body = textwrap.dedent(body)
        blocks.append((lang, body))
        if not c:
            break
        pos = c.end()
    return blocks


def _parses(code: str) -> bool:
    try:
        ast.parse(code)
        return True
    except (SyntaxError, ValueError):
        return False


def _defines(code: str, entry: str) -> bool:
    # [ \t], not \s: \s also matches newlines, so every line start of a run of blank lines would scan to its end
    return re.search(rf"^[ \t]*def[ \t]+{re.escape(entry)}[ \t]*\(", code, re.MULTILINE) is not None


_MAX_TRIMS = 200
#: characters parsed at most while trimming one candidate (a few parses of a long reply, 200 of a short one)
_TRIM_PARSE_BUDGET = 2_000_000


def _trim_to_parse(lines: list) -> Optional[str]:
    """Drop trailing lines until what is left parses (prose after an unfenced function). Each failed parse
    jumps back to the line the error names, and there are at most ``_MAX_TRIMS`` tries: dropping one
    line at a time would parse a long reply once per line."""
    end, budget = len(lines), _TRIM_PARSE_BUDGET
    for _ in range(_MAX_TRIMS):
        if end <= 0:
            return None
        code = "\n".join(lines[:end]).rstrip()
        budget -= len(code)
        if budget < 0:
            return None
        try:
            if code:
                ast.parse(code)
                return code
        except SyntaxError as err:
            if err.lineno and err.lineno < end:
                end = err.lineno  # keep the line the error names for one more try, then drop it
                continue
        except (RecursionError, MemoryError):
            return None  # nested too deeply to parse (one try: a caught RecursionError inside the parser
            # can leave CPython 3.11's AST depth counter off, and the next compile() fails)
        except ValueError:
            pass
        end -= 1
    return None


def _unfenced(text: str, entry: str) -> Optional[str]:
    lines = text.split("\n")
    def_idx = next((i for i, ln in enumerate(lines) if re.match(rf"\s*def\s+{re.escape(entry)}\s*\(", ln)), None)
    if def_idx is None:
        return None
    indent = len(lines[def_idx]) - len(lines[def_idx].lstrip())
    lines = [ln[indent:] if ln[:indent].strip() == "" else ln for ln in lines]
    start = def_idx
    while start > 0:  # walk up over imports, constants, decorators, comments, blank lines
        prev = lines[start - 1]
        if prev.strip() == "" or _CODE_START.match(prev) or prev.startswith((" ", "\t")):
            start -= 1
        else:
            break
    while start < def_idx and not lines[start].strip():
        start += 1
    # forward: the def, its indented body and further top-level code, up to the first prose line
    end = def_idx + 1
    while end < len(lines):
        ln = lines[end]
        if ln.strip() == "" or ln.startswith((" ", "\t")) or _CODE_START.match(ln) or ln.startswith(("return", ")", "]", "}")):
            end += 1
        else:
            break
    body = lines[start:end]
    code = _trim_to_parse(body)
    if code is None:
        # maybe the region above the def holds prose that looks like code: retry from the def
        code = _trim_to_parse(lines[def_idx:end])
    return code


def extract_code(reply: str, entry: str = "controller") -> str:
    """Return the Python source in ``reply`` that defines ``entry``.

    Rules: fenced blocks (```python, ```py, ``` or ~~~; indented fences; an unterminated last fence)
    are preferred. If exactly one block defines ``entry``, all Python blocks are joined when the
    result still parses (imports/constants are often in a separate block); if several blocks define
    it, the last one wins (a reply that shows the old and the revised version). Without fences, the
    code is cut out around ``def entry(`` by dropping the prose before and after it.

    Raises:
        NoCodeError: no parseable code defining ``entry``; the message says what was found.
    """
    if not isinstance(reply, str) or not reply.strip():
        raise NoCodeError("the reply is empty")
    text = reply.replace("\r\n", "\n").replace("\r", "\n").expandtabs(4) if "\t" in reply else reply.replace("\r\n", "\n")
    blocks = [(lang, body) for lang, body in code_blocks(text) if lang in _PY_LANGS or _defines(body, entry)]
    defining = [b for _, b in blocks if _defines(b, entry)]
    if defining:
        if len(defining) == 1:
            joined = "\n\n".join(b.strip("\n") for _, b in blocks if _parses(b))
            if _defines(joined, entry) and _parses(joined):
                return joined.strip("\n") + "\n"
        candidate = defining[-1]
        if _parses(candidate):
            return candidate.strip("\n") + "\n"
        trimmed = _trim_to_parse(candidate.split("\n"))
        if trimmed and _defines(trimmed, entry):
            return trimmed + "\n"
        try:
            ast.parse(candidate)
        except SyntaxError as err:
            raise NoCodeError(
                f"the code block defining {entry}() is not valid Python (line {err.lineno}: {err.msg})"
            ) from None
    code = _unfenced(text, entry)
    if code and _defines(code, entry):
        return code.strip("\n") + "\n"
    if blocks:
        names = sorted(set(re.findall(r"^[ \t]*def[ \t]+([A-Za-z_]\w*)", "\n".join(b for _, b in blocks), re.MULTILINE)))
        found = f"functions {names}" if names else "no function definitions"
        raise NoCodeError(f"the reply's code blocks define {found}, but no function named {entry!r}")
    raise NoCodeError(f"the reply contains no Python code (no fenced block and no 'def {entry}(')")
