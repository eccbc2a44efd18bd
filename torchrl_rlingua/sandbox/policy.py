"""What the sandbox allows: limits, names, attributes, syntax, builtins, numpy/math functions, dtypes."""
from __future__ import annotations

import ast

import numpy as np

#: Default limits; every one can be overridden per call of :func:`compile_controller`.
SANDBOX_DEFAULTS = dict(
    time_limit=0.05,               # CPU s per controller call (a panda-gym step takes ~2 ms)
    module_time_limit=2.0,         # CPU s for running the module body (definitions, constants)
    max_ticks=1_000_000,           # loop iterations + function calls per controller call
    max_object_bytes=16 << 20,     # bytes of any one array / list / string / int built by the code
    call_alloc_bytes=128 << 20,    # bytes allocated by guarded operations in one call, in total
    state_bytes=64 << 20,          # bytes of module-level state (globals, defaults, closures), across calls
    max_int_bits=4096,             # bits of any Python int computed by *, **, <<, pow
    max_nesting=64,                # depth of tuples nested in tuples (hashing them recurses in C)
    max_iter_chain=64,             # map/filter/zip/enumerate/reversed wrapped around each other
    max_sort_items=200_000,        # items in one Python-level sort / bulk hash-table operation
    max_source_chars=100_000,
    max_ast_nodes=20_000,
    max_ast_depth=100,
    seed=0,                        # of the controller's own np.random (never the host's global RNG)
)

# --------------------------------------------------------------------------------------------
# names and attributes
# --------------------------------------------------------------------------------------------
FORBIDDEN_NAMES = frozenset(
    """open exec eval compile getattr setattr delattr hasattr globals locals vars dir type input
    breakpoint help memoryview object super exit quit id hash classmethod staticmethod property
    bytearray bytes iter aiter anext callable repr ascii format __import__ __builtins__ __build_class__
    __loader__ __spec__ os sys subprocess socket shutil pathlib importlib builtins ctypes pickle marshal io
    signal threading multiprocessing resource gc inspect code codeop runpy""".split()
)

FORBIDDEN_ATTRIBUTES = frozenset(
    """format format_map tofile dump dumps ctypes mro load loads save savez savez_compressed savetxt
    loadtxt genfromtxt fromfile fromregex frombuffer memmap lib f_globals f_locals f_builtins f_back f_code
    gi_frame gi_code gi_yieldfrom cr_frame cr_code ag_frame tb_frame tb_next func_globals system
    popen resize ljust rjust center zfill expandtabs replace translate setflags getfield setfield
    ctypeslib distutils f2py testing os sys base data view tobytes tostring to_bytes from_bytes
    newbyteorder byteswap itemset args add_note with_traceback popitem fromkeys encode decode maketrans
    flags obj""".split()
)

#: the only modules code may import (they are already bound as np/numpy and math)
ALLOWED_IMPORTS = ("numpy", "numpy.linalg", "numpy.random", "math")

_ALLOWED_NODES = tuple(
    getattr(ast, n)
    for n in """Module Expression FunctionDef Lambda arguments arg keyword Return Assign AugAssign
    AnnAssign For While If Expr Pass Break Continue Import ImportFrom alias Global Nonlocal Assert
    Delete Raise Try ExceptHandler BoolOp BinOp UnaryOp IfExp Dict Set ListComp SetComp DictComp
    GeneratorExp comprehension Compare Call FormattedValue JoinedStr Constant Attribute Subscript
    Starred Name List Tuple Slice NamedExpr Load Store Del And Or Add Sub Mult MatMult Div Mod Pow
    LShift RShift BitOr BitXor BitAnd FloorDiv Invert Not UAdd USub Eq NotEq Lt LtE Gt GtE Is IsNot
    In NotIn""".split()
)
_NODE_NAMES = {
    "ClassDef": "class definitions", "AsyncFunctionDef": "async functions", "Await": "await",
    "AsyncFor": "async for", "AsyncWith": "async with", "With": "'with' blocks", "Yield": "generators (yield)",
    "YieldFrom": "generators (yield from)", "Match": "'match' statements", "TryStar": "'except*'",
}

_EXCEPTIONS = (
    "Exception ValueError TypeError ZeroDivisionError ArithmeticError FloatingPointError OverflowError "
    "IndexError KeyError LookupError RuntimeError AssertionError NotImplementedError StopIteration"
).split()

#: builtins exposed as they are (cheap and bounded by their arguments' sizes)
_PLAIN_BUILTINS = "abs all any bool divmod float int isinstance len complex chr ord next slice".split()
#: builtins replaced by guarded versions of the same name
_GUARDED_BUILTINS = ("range sum pow round print max min sorted reversed enumerate zip map filter list tuple dict "
                     "set frozenset str").split()

# --------------------------------------------------------------------------------------------
# numpy and math
# --------------------------------------------------------------------------------------------
#: numpy functions exposed behind the generic guard (arguments checked, output size charged)
_NP_FUNCS = """abs absolute all allclose any arccos arccosh arcsin arcsinh arctan arctanh argmax argmin
argsort around array_equal cbrt ceil copy cos cosh cumprod cumsum deg2rad degrees diff exp expm1 fabs fix
flip floor isfinite isinf isnan log log10 log1p log2 max mean median min nan_to_num nanmax nanmean nanmin
negative prod ptp rad2deg radians ravel real reciprocal reshape rint round sign signbit sin sinc sinh sort
sqrt square squeeze std sum swapaxes tan tanh transpose trunc unwrap var argwhere count_nonzero nonzero
flatnonzero searchsorted interp polyval gradient ndim shape size isscalar expand_dims moveaxis rollaxis
roll fliplr flipud rot90 angle conj imag isreal iscomplex atleast_1d atleast_2d asarray array
add subtract multiply divide true_divide floor_divide power float_power mod fmod remainder maximum minimum
fmax fmin arctan2 hypot copysign logical_and logical_or logical_xor logical_not greater greater_equal less
less_equal equal not_equal isclose where clip cross heaviside bitwise_and bitwise_or bitwise_xor
zeros ones empty full zeros_like ones_like empty_like full_like arange linspace eye identity tile repeat
concatenate stack hstack vstack column_stack append outer diag dot matmul inner vdot select polyfit trapezoid trapz
""".split()
#: numpy constants and scalar types exposed as they are
_NP_CONSTS = "e inf nan pi newaxis euler_gamma".split()
_NP_TYPES = "float16 float32 float64 int8 int16 int32 int64 uint8 uint16 uint32 uint64 bool_ int_ intp complex64 complex128".split()
_LINALG = "norm inv det solve pinv eig eigh svd qr cholesky matrix_rank lstsq cond eigvals eigvalsh".split()
_RANDOM = "uniform normal random rand randn randint standard_normal".split()
_MATH = """acos acosh asin asinh atan atan2 atanh ceil copysign cos cosh degrees dist e erf erfc exp
expm1 fabs floor fmod frexp fsum gamma gcd hypot inf isclose isfinite isinf isnan isqrt ldexp lgamma
log log10 log1p log2 modf nan pi pow radians remainder sin sinh sqrt tan tanh tau trunc""".split()

#: keyword arguments numpy functions and array methods may receive
NP_KEYWORDS = frozenset("""dtype out where axis axes keepdims ddof order casting kind ord side num endpoint retstep
shape copy ndmin decimals initial k M N rcond full_matrices compute_uv hermitian UPLO mode deg rtol atol
equal_nan left right period prepend append n fill_value nan posinf neginf a_min a_max min max discont
edge_order tol rowvar bias x dx xp fp start stop step size low high loc scale reps repeats v return_index
hermitian upper""".split())
#: string values allowed as arguments (mode/order/kind names), at most this long
MAX_STR_ARG = 32

#: the element types arrays may have: booleans, integers, floats, complex numbers
ALLOWED_DTYPES = frozenset(np.dtype(c) for c in "?bhilqBHILQefdFD")
DEFAULT_ITEMSIZE = 8

#: ndarray methods that go through the guard (anything else public and not forbidden is read as is)
NDARRAY_METHODS = frozenset("""astype sum mean max min argmax argmin clip copy cumsum cumprod dot fill flatten item
nonzero prod put ravel repeat reshape round searchsorted sort argsort squeeze std var swapaxes take tolist
trace transpose all any choose compress conj conjugate diagonal partition argpartition""".split())
#: methods of str/list/dict/set guarded for size or cost
CONTAINER_METHODS = frozenset("""append insert join extend count index remove upper lower strip lstrip rstrip title capitalize
swapcase casefold split rsplit splitlines items union intersection difference symmetric_difference update
intersection_update difference_update symmetric_difference_update issubset issuperset isdisjoint startswith
endswith""".split())
HOOKED_ATTRIBUTES = NDARRAY_METHODS | CONTAINER_METHODS | {"type"}  # dtype.type: the scalar type, proxied
