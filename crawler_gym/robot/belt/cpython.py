"""Calling CPython C-API functions from numba-compiled code: how the belt kernel calls PyBullet.

Why: the belt model's compiled pass (``kernel.py``) spends well under a microsecond on its
arithmetic, while handing PyBullet's results to it from Python cost more than the rest of the
model: unpacking 7 contact tuples and 5 link states into arrays took 6-7 us a substep, and turning
the forces back into tuples for ``applyExternalForce`` another 1.5 us (the traction guide, "Cost").
So the pass calls PyBullet itself and reads its result tuples in place, as a C extension would.

``c_function(name, result, *params)`` makes one C-API function callable from compiled code (and
from plain Python). A Python object is passed as its address (an int, ``id(obj)``): numba's
nopython mode has no object type. The rules are any C extension's:

* the GIL must be held: the functions that use these are compiled without ``nogil``;
* borrowed and new references as the C API documents each function; the caller gives back what
  it owns (``Py_DecRef``) and keeps every object it passes by address alive;
* a failed call returns NULL (0) or -1 with the exception set; the caller checks and clears it.

Compiled, each is one call of the C function, declared by name: the JIT links it from the running
interpreter, as numba's own wrappers are linked, so a cached compile works in the next process.
In plain Python (``NUMBA_DISABLE_JIT=1``, to step through the pass in a debugger) the same
functions are called through ``ctypes.pythonapi``, where a failed call raises its exception.

``cached_njit`` compiles with numba's cache, or without it where no cache folder is writable.
numba's cache is keyed by the source file of the cached function alone: after changing this
module, delete the callers' caches (``__pycache__/*.nbi``, ``*.nbc`` beside ``kernel.py``).
"""

from __future__ import annotations

import ctypes
import warnings

from llvmlite import ir
from numba import config, njit, types
from numba.core import cgutils
from numba.extending import intrinsic

_OBJECT = ir.IntType(8).as_pointer()
# per C type: the LLVM type, the numba type the compiled code sees, the ctypes type
_C_TYPES = {
    "object": (_OBJECT, types.intp, ctypes.c_void_p),  # PyObject *, seen as its address
    "ssize": (ir.IntType(64), types.intp, ctypes.c_ssize_t),
    "longlong": (ir.IntType(64), types.int64, ctypes.c_longlong),
    "double": (ir.DoubleType(), types.float64, ctypes.c_double),
    "int": (ir.IntType(32), types.int32, ctypes.c_int),
    "void": (ir.VoidType(), types.none, None),
}


def c_function(name: str, result: str, *params: str):
    """The C-API function ``name``, returning ``result`` and taking ``params`` (C type names: the
    keys of ``_C_TYPES``): a numba intrinsic, or with the JIT disabled its ctypes twin."""
    if config.DISABLE_JIT:
        return _through_ctypes(name, result, params)
    fn_type = ir.FunctionType(_C_TYPES[result][0], [_C_TYPES[p][0] for p in params])
    signature = _C_TYPES[result][1](*(_C_TYPES[p][1] for p in params))

    def codegen(context, builder, sig, args):
        fn = cgutils.get_or_insert_function(builder.module, fn_type, name)
        values = [builder.inttoptr(a, _OBJECT) if p == "object" else a for a, p in zip(args, params)]
        out = builder.call(fn, values)
        if result == "object":
            return builder.ptrtoint(out, ir.IntType(64))
        return context.get_dummy_value() if result == "void" else out

    # numba binds an intrinsic's arguments by its typing function's parameters: one an arity
    typings = {
        0: lambda typingctx: (signature, codegen),
        1: lambda typingctx, a: (signature, codegen),
        2: lambda typingctx, a, b: (signature, codegen),
        3: lambda typingctx, a, b, c: (signature, codegen),
    }
    typing = typings[len(params)]
    typing.__name__ = name
    return intrinsic(typing)


def _through_ctypes(name: str, result: str, params: tuple[str, ...]):
    function = getattr(ctypes.pythonapi, name)
    function.restype = _C_TYPES[result][2]
    function.argtypes = [_C_TYPES[p][2] for p in params]
    # ctypes takes Python numbers only (not numpy's, which the plain-Python pass reads from arrays)
    as_number = [float if p == "double" else int for p in params]

    def python(*args):
        out = function(*(convert(a) for convert, a in zip(as_number, args)))
        return 0 if out is None and result == "object" else out  # ctypes gives NULL back as None

    python.__name__ = name
    return python


def cached_njit(function):
    """``njit(cache=True)``: compiled once, then loaded from numba's cache (``__pycache__`` beside
    the function's file, or the user's cache folder where that one is read-only); compiled in every
    process where neither can be written (numba refuses to cache there at all)."""
    try:
        return njit(cache=True)(function)
    except RuntimeError as error:  # numba: "cannot cache function ...: no locator available"
        if "no locator" not in str(error):
            raise
        if not _UNCACHED:
            warnings.warn(
                f"{function.__module__} compiles in every process (some seconds): numba has no writable "
                "cache folder for it; set NUMBA_CACHE_DIR to one",
                stacklevel=2,
            )
        _UNCACHED.append(function.__name__)
        return njit(function)


_UNCACHED: list[str] = []  # the functions compiled without a cache (see cached_njit)
