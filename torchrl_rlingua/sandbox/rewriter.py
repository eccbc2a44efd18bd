"""AST rewriting: operators, comparisons, subscripts, some attributes, tuple displays, loops and calls are
routed through the guards (``__rl_*__`` names in the controller's namespace, see :mod:`guards`).

* ``a + b`` -> ``__rl_add__(a, b)`` (every binary operator; ``x += y`` -> ``x = __rl_iadd__(x, y)``);
* ``a < b`` -> ``__rl_lt__(a, b)``, ``a in b`` -> ``__rl_in__(a, b)``; ``a < b <= c`` ->
  ``__rl_chain__(("lt", "le"), (False, True), a, b, lambda: c)`` (guarded pairs, each operand evaluated once,
  the third and later lazily unless they hold a walrus);
* ``x[i]`` (load) -> ``__rl_getitem__(x, i)``; ``x[i] = v`` -> ``x[i] = __rl_store__(v)`` (what a
  container keeps counts towards the state measured across calls);
* ``x.m(...)`` / ``x.m`` for the hooked method names -> ``__rl_mcall__(x, "m", ...)`` /
  ``__rl_attr__(x, "m")`` (not for ``np.``/``math.`` functions, which are guarded already);
* ``(a, b)`` with a non-constant element -> ``__rl_tup__((a, b))`` (nesting depth);
* ``def f(*a)`` / ``lambda *a:`` check ``a``'s nesting depth on entry;
* ``f"{x}"`` -> ``f"{__rl_fmt__(x)}"`` (size of what is formatted);
* ``except E as e:`` -> ``e = __rl_caught__(e)`` first (a sanitised copy; a limit raised by the guards is
  raised again), ``except E:`` and ``finally:`` start with ``__rl_caught__()``;
* ``*x`` in a display or call -> ``*__rl_star__(x)`` (the copy is charged);
* every loop body, function body, lambda and comprehension element ticks ``__rl_tick__()``, and so does
  every fourth statement of a block.
"""
from __future__ import annotations

import ast

from .policy import HOOKED_ATTRIBUTES

_BINOP_NAMES = {
    ast.Add: "add", ast.Sub: "sub", ast.Mult: "mul", ast.MatMult: "matmul", ast.Div: "truediv",
    ast.FloorDiv: "floordiv", ast.Mod: "mod", ast.Pow: "pow", ast.LShift: "lshift", ast.RShift: "rshift",
    ast.BitOr: "or_", ast.BitXor: "xor", ast.BitAnd: "and_",
}
_CMP_NAMES = {ast.Lt: "lt", ast.LtE: "le", ast.Gt: "gt", ast.GtE: "ge", ast.Eq: "eq", ast.NotEq: "ne",
              ast.In: "in", ast.NotIn: "notin"}
_CHAIN_NAMES = {**_CMP_NAMES, ast.Is: "is", ast.IsNot: "isnot"}
_TICK = "__rl_tick__"


def _NO_ARGS() -> ast.arguments:
    return ast.arguments(posonlyargs=[], args=[], vararg=None, kwonlyargs=[], kw_defaults=[], kwarg=None, defaults=[])


def _name(name: str, like: ast.AST) -> ast.Name:
    return ast.copy_location(ast.Name(id=name, ctx=ast.Load()), like)


def _call(name: str, args: list, like: ast.AST, keywords=None) -> ast.Call:
    return ast.copy_location(ast.Call(func=_name(name, like), args=args, keywords=keywords or []), like)


def _slice_call(sl: ast.Slice, like: ast.AST) -> ast.Call:
    none = ast.Constant(None)
    return _call("__rl_slice__", [sl.lower or none, sl.upper or none, sl.step or none], like)


def _tick_stmt(like: ast.AST) -> ast.Expr:
    return ast.copy_location(ast.Expr(value=_call(_TICK, [], like)), like)


class _Rewriter(ast.NodeTransformer):
    def __init__(self, module_aliases=None):
        self.modules = set(module_aliases or {"np", "numpy", "math"})

    def _is_module(self, node) -> bool:
        if isinstance(node, ast.Name):
            return node.id in self.modules
        if isinstance(node, ast.Attribute) and node.attr in ("linalg", "random"):
            return self._is_module(node.value)
        return False

    # -- operators ------------------------------------------------------------------------------
    def visit_BinOp(self, node):
        self.generic_visit(node)
        return _call(f"__rl_{_BINOP_NAMES[type(node.op)]}__", [node.left, node.right], node)

    def visit_Compare(self, node):
        self.generic_visit(node)
        ops = node.ops
        if any(type(op) not in _CMP_NAMES and type(op) not in (ast.Is, ast.IsNot) for op in ops):
            return node

        def pair(op, a, b):
            if type(op) in (ast.Is, ast.IsNot):
                return ast.copy_location(ast.Compare(left=a, ops=[op], comparators=[b]), node)
            return _call(f"__rl_{_CMP_NAMES[type(op)]}__", [a, b], node)

        if len(ops) == 1:
            return pair(ops[0], node.left, node.comparators[0])
        # a < b < c  ->  __rl_chain__(("lt", "lt"), (False, True), a, b, lambda: c): each operand evaluated
        # at most once, the third and later only while the chain holds (a walrus in a rewritten temporary
        # would be refused in a comprehension's iterable). An operand holding a walrus stays in place,
        # evaluated eagerly, so that its name is bound where the code expects it (``0 < (d := f(x)) < 1``).
        names = ast.Tuple(elts=[ast.Constant(_CHAIN_NAMES[type(op)]) for op in ops], ctx=ast.Load())
        lazy = [i > 0 and not any(isinstance(n, ast.NamedExpr) for n in ast.walk(right))
                for i, right in enumerate(node.comparators)]
        rights = [ast.copy_location(ast.Lambda(args=_NO_ARGS(), body=right), right) if is_lazy else right
                  for is_lazy, right in zip(lazy, node.comparators)]
        flags = ast.Tuple(elts=[ast.Constant(f) for f in lazy], ctx=ast.Load())
        return _call("__rl_chain__", [names, flags, node.left, *rights], node)

    def visit_AugAssign(self, node):
        self.generic_visit(node)
        name = "__rl_i" + _BINOP_NAMES[type(node.op)].rstrip("_") + "__"
        target = node.target
        if isinstance(target, ast.Name):
            load = ast.Name(id=target.id, ctx=ast.Load())
        elif isinstance(target, ast.Attribute):
            load = ast.Attribute(value=target.value, attr=target.attr, ctx=ast.Load())
        else:  # Subscript (the subscript expression is evaluated twice)
            idx = target.slice
            if isinstance(idx, ast.Slice):
                idx = _slice_call(idx, target)
            elif isinstance(idx, ast.Tuple) and any(isinstance(e, ast.Slice) for e in idx.elts):
                idx = ast.copy_location(ast.Tuple(elts=[_slice_call(e, target) if isinstance(e, ast.Slice) else e
                                                        for e in idx.elts], ctx=ast.Load()), target)
            load = _call("__rl_getitem__", [target.value, idx], target)
        ast.copy_location(load, target)
        return ast.copy_location(ast.Assign(targets=[target], value=_call(name, [load, node.value], node)), node)

    def visit_Assign(self, node):
        self.generic_visit(node)
        if any(isinstance(t, ast.Subscript) for t in node.targets):
            node.value = _call("__rl_store__", [node.value], node.value)
        return node

    # -- subscripts, attributes, calls ----------------------------------------------------------
    def visit_Subscript(self, node):
        self.generic_visit(node)
        if not isinstance(node.ctx, ast.Load):
            return node
        if isinstance(node.slice, ast.Constant) and isinstance(node.slice.value, (int, str)) and not isinstance(
                node.slice.value, bool):
            return node
        idx = node.slice
        if isinstance(idx, ast.Slice):
            idx = _slice_call(idx, node)
        elif isinstance(idx, ast.Tuple) and any(isinstance(e, ast.Slice) for e in idx.elts):
            elts = [_slice_call(e, node) if isinstance(e, ast.Slice) else e for e in idx.elts]
            idx = ast.copy_location(ast.Tuple(elts=elts, ctx=ast.Load()), node)
        return _call("__rl_getitem__", [node.value, idx], node)

    def visit_Call(self, node):
        f = node.func
        if isinstance(f, ast.Attribute) and isinstance(f.ctx, ast.Load) and f.attr in HOOKED_ATTRIBUTES \
                and not self._is_module(f.value):
            obj = self.visit(f.value)
            args = [self.visit(a) for a in node.args]
            keywords = [self.visit(k) for k in node.keywords]
            return _call("__rl_mcall__", [obj, ast.Constant(f.attr)] + args, node, keywords)
        self.generic_visit(node)
        return node

    def visit_Attribute(self, node):
        self.generic_visit(node)
        if isinstance(node.ctx, ast.Load) and node.attr in HOOKED_ATTRIBUTES and not self._is_module(node.value):
            return _call("__rl_attr__", [node.value, ast.Constant(node.attr)], node)
        return node

    # -- displays and formatting ----------------------------------------------------------------
    def visit_Tuple(self, node):
        self.generic_visit(node)
        if isinstance(node.ctx, ast.Load) and any(not isinstance(e, ast.Constant) for e in node.elts) \
                and not any(isinstance(e, ast.Slice) for e in node.elts):
            return _call("__rl_tup__", [node], node)
        return node

    def visit_FormattedValue(self, node):
        self.generic_visit(node)
        node.value = _call("__rl_fmt__", [node.value], node.value)
        return node

    # -- caught exceptions and starred operands ------------------------------------------------
    def visit_ExceptHandler(self, node):
        # a limit the guards raised is not caught (it is raised again at once), and ``e`` is a fresh
        # exception of the nearest allowed class with the message only: no numpy ufunc, dtypes or frames
        self.generic_visit(node)
        if node.name:
            target = ast.copy_location(ast.Name(id=node.name, ctx=ast.Store()), node)
            check = ast.Assign(targets=[target], value=_call("__rl_caught__", [_name(node.name, node)], node))
        else:
            check = ast.Expr(value=_call("__rl_caught__", [], node))
        node.body = [ast.copy_location(check, node)] + node.body
        return node

    def visit_Try(self, node):
        self.generic_visit(node)
        if node.finalbody:
            node.finalbody = [ast.copy_location(ast.Expr(value=_call("__rl_caught__", [], node)), node)] + node.finalbody
        return node

    def visit_Starred(self, node):
        self.generic_visit(node)
        if isinstance(node.ctx, ast.Load):  # ``[*x]``, ``f(*x)``: a copy of x's items, charged
            node.value = _call("__rl_star__", [node.value], node.value)
        return node

    # -- ticks and varargs ----------------------------------------------------------------------
    def _tick_body(self, node):
        self.generic_visit(node)
        body = node.body
        start = 1 if (isinstance(node, ast.FunctionDef) and body and isinstance(body[0], ast.Expr)
                      and isinstance(body[0].value, ast.Constant) and isinstance(body[0].value.value, str)) else 0
        extra = [_tick_stmt(node)]
        if isinstance(node, ast.FunctionDef) and node.args.vararg is not None:
            extra.append(ast.copy_location(ast.Expr(value=_call("__rl_va__", [_name(node.args.vararg.arg, node)],
                                                                 node)), node))
        node.body = body[:start] + extra + body[start:]
        return node

    visit_For = visit_While = visit_FunctionDef = _tick_body

    def visit_Lambda(self, node):
        self.generic_visit(node)
        checks = [_call(_TICK, [], node)]
        if node.args.vararg is not None:
            checks.append(_call("__rl_va__", [_name(node.args.vararg.arg, node)], node))
        node.body = ast.copy_location(ast.BoolOp(op=ast.And(), values=checks + [node.body]), node.body)
        return node

    def visit_comprehension(self, node):
        self.generic_visit(node)
        node.ifs = [_call(_TICK, [], node.iter)] + list(node.ifs)
        return node


_STATEMENTS_PER_TICK = 4


def _tick_straight_lines(tree: ast.AST) -> None:
    """A tick before every fourth statement of a block: straight-line code has no loop to tick in, and
    each statement may be one bounded C-level operation (a sum over a range, a list scan)."""
    for node in ast.walk(tree):
        for field in ("body", "orelse", "finalbody"):
            block = getattr(node, field, None)
            if not isinstance(block, list) or len(block) <= _STATEMENTS_PER_TICK or not isinstance(block[0], ast.stmt):
                continue
            out = []
            for i, stmt in enumerate(block):
                if i and i % _STATEMENTS_PER_TICK == 0:
                    out.append(_tick_stmt(stmt))
                out.append(stmt)
            setattr(node, field, out)


def rewrite(tree: ast.Module, module_aliases=None) -> ast.Module:
    tree = _Rewriter(module_aliases).visit(tree)
    _tick_straight_lines(tree)
    return ast.fix_missing_locations(tree)
