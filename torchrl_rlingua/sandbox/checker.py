"""Static checks: the source is parsed and refused before any of it runs."""
from __future__ import annotations

import ast
import re
import warnings
from typing import Any, Mapping, Optional, Sequence

from .errors import CODE_FILENAME, UnsafeCodeError, Violation
import numpy as np

from .policy import (_ALLOWED_NODES, _EXCEPTIONS, _GUARDED_BUILTINS, _LINALG, _MATH, _NODE_NAMES, _NP_CONSTS, _NP_FUNCS,
                     _NP_TYPES, _PLAIN_BUILTINS, _RANDOM, ALLOWED_IMPORTS, FORBIDDEN_ATTRIBUTES, FORBIDDEN_NAMES,
                     SANDBOX_DEFAULTS)


def _bound_names(tree: ast.AST) -> set:
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Name) and isinstance(node.ctx, (ast.Store, ast.Del)):
            names.add(node.id)
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.arg):
            names.add(node.arg)
        elif isinstance(node, ast.alias):
            names.add((node.asname or node.name).split(".")[0])
        elif isinstance(node, ast.ExceptHandler) and node.name:
            names.add(node.name)
        elif isinstance(node, (ast.Global, ast.Nonlocal)):
            names.update(node.names)
    return names


def _strip_main_guard(tree: ast.Module) -> ast.Module:
    """Drop top-level ``if __name__ == "__main__":`` blocks (they never run when loaded) and
    ``from __future__ import ...`` lines (harmless; annotations are then evaluated eagerly)."""

    def is_main_guard(node):
        if not isinstance(node, ast.If) or not isinstance(node.test, ast.Compare):
            return False
        t = node.test
        return (
            isinstance(t.left, ast.Name) and t.left.id == "__name__" and len(t.ops) == 1
            and isinstance(t.ops[0], ast.Eq) and isinstance(t.comparators[0], ast.Constant)
            and t.comparators[0].value == "__main__"
        )

    def is_future(node):
        return isinstance(node, ast.ImportFrom) and node.module == "__future__"

    tree.body = [n for n in tree.body if not is_main_guard(n) and not is_future(n)]
    return tree


_WIDTH_RE = re.compile(r"\d{4,}")  # in an f-string format spec
_PCT_WIDTH_RE = re.compile(r"%(\([^)]*\))?[-+ #0]*(\*|\d{4,}|\d*\.(\*|\d{4,}))")  # in a %-format string


_PROXY_NAMES: dict = {}


def proxy_names() -> dict:
    """``{"numpy": names, "numpy.linalg": ..., "numpy.random": ..., "math": ...}`` the sandbox exposes."""
    if not _PROXY_NAMES:
        import math

        _PROXY_NAMES["numpy"] = frozenset(n for n in _NP_FUNCS + _NP_CONSTS + _NP_TYPES if hasattr(np, n)) | {
            "ndarray", "linalg", "random"}
        _PROXY_NAMES["numpy.linalg"] = frozenset(n for n in _LINALG if hasattr(np.linalg, n)) | {"LinAlgError"}
        _PROXY_NAMES["numpy.random"] = frozenset(n for n in _RANDOM if hasattr(np.random, n))
        _PROXY_NAMES["math"] = frozenset(n for n in _MATH if hasattr(math, n))
    return _PROXY_NAMES


def _module_aliases(tree: ast.AST) -> dict:
    aliases = {"np": "numpy", "numpy": "numpy", "math": "math"}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name in ALLOWED_IMPORTS:
                    if a.asname:
                        aliases[a.asname] = a.name
                    else:
                        aliases[a.name.split(".")[0]] = a.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom) and node.module in ALLOWED_IMPORTS:
            for a in node.names:
                full = f"{node.module}.{a.name}"
                if full in ALLOWED_IMPORTS:
                    aliases[a.asname or a.name] = full
    return aliases


def _module_shadowing(tree: ast.AST, lines: list) -> list:
    """A module's name (``np``, ``math`` or an import alias) bound any other way: the guards skip calls
    on module names, so an array under such a name would call its methods unguarded."""
    modules = set(_module_aliases(tree))
    found = []

    def add(name, node):
        lineno = getattr(node, "lineno", None)
        found.append(Violation("module-shadowed", f"{name!r} names a module and cannot be rebound "
                                                  "(as a parameter, variable, loop target or function)",
                               lineno, getattr(node, "col_offset", None),
                               lines[lineno - 1] if lineno and lineno <= len(lines) else ""))

    for node in ast.walk(tree):
        if isinstance(node, ast.Name) and not isinstance(node.ctx, ast.Load) and node.id in modules:
            add(node.id, node)
        elif isinstance(node, ast.arg) and node.arg in modules:
            add(node.arg, node)
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and node.name in modules:
            add(node.name, node)
        elif isinstance(node, ast.ExceptHandler) and node.name in modules:
            add(node.name, node)
    return found


class _Checker(ast.NodeVisitor):
    def __init__(self, lines: list, known: set, bound: set, aliases: Optional[dict] = None):
        self.lines = lines
        self.known = known
        self.bound = bound
        self.aliases = aliases or {}
        self.violations: list = []

    def _module_of(self, node) -> Optional[str]:
        """'numpy', 'numpy.linalg', ... when ``node`` is (an alias of) a sandboxed module, else None."""
        if isinstance(node, ast.Name):
            return self.aliases.get(node.id)
        if isinstance(node, ast.Attribute):
            parent = self._module_of(node.value)
            if parent == "numpy" and node.attr in ("linalg", "random"):
                return f"numpy.{node.attr}"
        return None

    def add(self, rule: str, message: str, node: ast.AST) -> None:
        lineno = getattr(node, "lineno", None)
        line = self.lines[lineno - 1] if lineno and lineno <= len(self.lines) else ""
        self.violations.append(Violation(rule, message, lineno, getattr(node, "col_offset", None), line))

    def generic_visit(self, node):
        if not isinstance(node, _ALLOWED_NODES):
            kind = type(node).__name__
            self.add("forbidden-syntax", f"{_NODE_NAMES.get(kind, kind)} not allowed in a controller", node)
            return  # do not descend: one message per construct
        super().generic_visit(node)

    def visit_Import(self, node):
        for alias in node.names:
            if alias.name not in ALLOWED_IMPORTS:
                self.add(
                    "forbidden-import",
                    f"import of {alias.name!r} is not allowed (only numpy and math; np and math are already available)",
                    node,
                )
        self.generic_visit(node)

    def visit_ImportFrom(self, node):
        if node.level or node.module not in ALLOWED_IMPORTS:
            self.add(
                "forbidden-import",
                f"import from {'.' * node.level}{node.module or ''!s} is not allowed (only numpy and math)",
                node,
            )
        for alias in node.names:
            if alias.name == "*":
                self.add("forbidden-import", "star imports are not allowed; import the names you use", node)
            elif alias.name.startswith("_"):
                self.add("private-name", f"importing private name {alias.name!r} is not allowed", node)
            elif alias.name in FORBIDDEN_ATTRIBUTES:
                self.add("forbidden-attribute", f"{node.module}.{alias.name} is not allowed", node)
            elif node.module in ALLOWED_IMPORTS and not node.level and alias.name not in proxy_names()[node.module]:
                self.add("unavailable-function", f"{node.module}.{alias.name} is not available in the controller sandbox", node)
        self.generic_visit(node)

    def _check_name(self, name: str, node, load: bool):
        if name.startswith("__"):
            self.add("private-name", f"name {name!r} (double underscore) is not allowed", node)
        elif not load:
            return
        elif name in FORBIDDEN_NAMES and name not in self.bound:
            self.add("forbidden-name", f"{name!r} is not available in a controller", node)
        elif name not in self.known:
            self.add(
                "unknown-name",
                f"name {name!r} is not defined (available: numpy as np, math, basic builtins, the function's inputs)",
                node,
            )

    def visit_Name(self, node):
        self._check_name(node.id, node, isinstance(node.ctx, ast.Load))

    def visit_Global(self, node):
        for n in node.names:
            self._check_name(n, node, load=False)

    visit_Nonlocal = visit_Global

    def visit_arg(self, node):
        self._check_name(node.arg, node, load=False)
        self.generic_visit(node)

    def visit_FunctionDef(self, node):
        self._check_name(node.name, node, load=False)
        self.generic_visit(node)

    def visit_alias(self, node):
        if node.asname:
            self._check_name(node.asname, node, load=False)

    def visit_Attribute(self, node):
        if isinstance(node.ctx, (ast.Store, ast.Del)):
            self.add("attribute-assignment", f"assigning or deleting attribute {node.attr!r} is not allowed "
                     "(objects shared with the host must not change)", node)
        if node.attr.startswith("_"):
            self.add("private-attribute", f"attribute {node.attr!r} (leading underscore) is not allowed", node)
        elif node.attr in FORBIDDEN_ATTRIBUTES:
            self.add("forbidden-attribute", f"attribute {node.attr!r} is not allowed in a controller", node)
        else:
            mod = self._module_of(node.value)
            if mod is not None and node.attr not in proxy_names()[mod]:
                self.add("unavailable-function", f"{mod}.{node.attr} is not available in the controller sandbox", node)
        self.generic_visit(node)

    def visit_Call(self, node):
        f = node.func
        if isinstance(f, ast.Attribute) and f.attr == "ndarray" and self._module_of(f.value) == "numpy":
            self.add("unavailable-function", "np.ndarray(...) is not available (use np.zeros, np.array)", node)
        self.generic_visit(node)

    def visit_Dict(self, node):
        if any(k is None for k in node.keys):
            self.add("forbidden-syntax", "'**' unpacking in a dict display is not allowed (use dict.update in a loop)", node)
        self.generic_visit(node)

    def visit_Set(self, node):
        if any(isinstance(e, ast.Starred) for e in node.elts):
            self.add("forbidden-syntax", "'*' unpacking in a set display is not allowed", node)
        self.generic_visit(node)

    def visit_keyword(self, node):
        if node.arg is not None and node.arg.startswith("__"):
            self.add("private-name", f"keyword {node.arg!r} is not allowed", node)
        self.generic_visit(node)

    def visit_FormattedValue(self, node):
        spec = node.format_spec
        if spec is not None:
            for part in spec.values:
                if isinstance(part, ast.Constant):
                    if _WIDTH_RE.search(str(part.value)):
                        self.add("format-width", "format widths above 999 are not allowed", node)
                else:
                    self.add("format-width", "computed format specs are not allowed", node)
        self.visit(node.value)

    def visit_Constant(self, node):
        if isinstance(node.value, (bytes, str)) and len(node.value) > 10_000:
            self.add("too-large", "string constants longer than 10000 characters are not allowed", node)


def _check_entry(tree: ast.Module, entry: str, inputs: Optional[Sequence[str]], lines) -> list:
    out = []
    defs = [n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == entry]
    if not defs:
        others = [n.name for n in tree.body if isinstance(n, ast.FunctionDef)]
        hint = f" (module-level functions found: {others})" if others else " (no module-level function found)"
        out.append(Violation("entry-missing", f"no module-level function named {entry!r}{hint}"))
        return out
    fn = defs[-1]
    line = lines[fn.lineno - 1] if fn.lineno <= len(lines) else ""
    a = fn.args
    for star, arg in (("*", a.vararg), ("**", a.kwarg)):
        if arg is not None:
            out.append(Violation(
                "entry-signature", f"{entry}() must name its inputs; {star}{arg.arg} is not allowed", fn.lineno,
                fn.col_offset, line,
            ))
    if inputs is None:
        return out
    allowed = set(inputs)
    positional = a.posonlyargs + a.args
    n_defaults = len(a.defaults)
    required = positional[: len(positional) - n_defaults] if n_defaults else positional
    for arg in required:
        if arg.arg not in allowed:
            out.append(Violation(
                "entry-signature",
                f"{entry}() parameter {arg.arg!r} is not one of the task's inputs {sorted(allowed)}",
                fn.lineno, fn.col_offset, line,
            ))
    for arg, default in zip(a.kwonlyargs, a.kw_defaults):
        if default is None and arg.arg not in allowed:
            out.append(Violation(
                "entry-signature",
                f"{entry}() keyword parameter {arg.arg!r} is not one of the task's inputs {sorted(allowed)}",
                fn.lineno, fn.col_offset, line,
            ))
    return out


def _max_depth(tree: ast.AST) -> int:
    """Nesting depth of the syntax tree (iteratively: deep trees must not exhaust the stack here)."""
    best, stack = 0, [(tree, 1)]
    while stack:
        node, d = stack.pop()
        best = max(best, d)
        for child in ast.iter_child_nodes(node):
            stack.append((child, d + 1))
    return best


def check_source(
    source: str,
    *,
    entry: str = "controller",
    inputs: Optional[Sequence[str]] = None,
    allowed_names: Sequence[str] = (),
    limits: Optional[Mapping[str, Any]] = None,
) -> ast.Module:
    """Run the static checks; return the (main-guard-stripped) AST or raise :class:`UnsafeCodeError`."""
    lim = {**SANDBOX_DEFAULTS, **(limits or {})}
    if not isinstance(source, str):
        raise UnsafeCodeError([Violation("syntax", f"source must be a str, got {type(source).__name__}")])
    if len(source) > lim["max_source_chars"]:
        raise UnsafeCodeError([Violation("too-large", f"source has {len(source)} characters (limit {lim['max_source_chars']})")])
    lines = source.splitlines()
    try:
        tree = ast.parse(source, filename="<llm-controller>", mode="exec")
    except SyntaxError as err:
        line = err.text or (lines[err.lineno - 1] if err.lineno and err.lineno <= len(lines) else "")
        raise UnsafeCodeError([Violation("syntax", f"invalid Python: {err.msg}", err.lineno, err.offset, line)]) from None
    except (ValueError, RecursionError, MemoryError) as err:
        # CPython's parser raises these bare (an empty MemoryError for deep nesting): name the cause
        reason = str(err) or "the parser ran out of memory (brackets or expressions nested too deeply)"
        raise UnsafeCodeError([Violation("syntax", f"cannot parse: {reason}")]) from None
    n_nodes = sum(1 for _ in ast.walk(tree))
    if n_nodes > lim["max_ast_nodes"]:
        raise UnsafeCodeError([Violation("too-large", f"code has {n_nodes} syntax nodes (limit {lim['max_ast_nodes']})")])
    tree = _strip_main_guard(tree)
    depth = _max_depth(tree)
    if depth > lim["max_ast_depth"]:
        raise UnsafeCodeError([Violation("too-complex", f"code is nested {depth} levels deep (limit {lim['max_ast_depth']})")])
    bound = _bound_names(tree)
    known = (
        bound | set(_PLAIN_BUILTINS) | set(_GUARDED_BUILTINS) | set(_EXCEPTIONS)
        | {"np", "numpy", "math", "True", "False", "None"}
        | set(allowed_names)
    )
    checker = _Checker(lines, known, bound, _module_aliases(tree))
    try:
        checker.visit(tree)
    except RecursionError:
        raise UnsafeCodeError([Violation("too-complex", "code is nested too deeply to check")]) from None
    violations = checker.violations + _check_entry(tree, entry, inputs, lines) + _module_shadowing(tree, lines)
    if violations:
        violations.sort(key=lambda v: (v.lineno or 0))
        raise UnsafeCodeError(violations)
    _check_compiles(source, lines)
    return tree


def _check_compiles(source: str, lines: list) -> None:
    """Errors the parser accepts but the compiler refuses (``return`` outside a function, duplicate
    arguments, a module-level ``nonlocal``, ...), as one-line violations instead of a SyntaxError."""
    try:
        with warnings.catch_warnings():  # the code's SyntaxWarnings are not the host's to print
            warnings.simplefilter("ignore")
            compile(source, CODE_FILENAME, "exec", dont_inherit=True)
    except SyntaxError as err:
        line = err.text or (lines[err.lineno - 1] if err.lineno and err.lineno <= len(lines) else "")
        raise UnsafeCodeError([Violation("syntax", f"invalid Python: {err.msg}", err.lineno, err.offset,
                                         (line or "").rstrip("\n"))]) from None
    except (ValueError, RecursionError, MemoryError) as err:
        raise UnsafeCodeError([Violation("syntax", f"cannot compile: {err}")]) from None

