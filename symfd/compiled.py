"""Compiled numeric functions: CasADi-generated C, built once per model and cached on disk.

:func:`compiled` turns a ``casadi.Function`` into the same function loaded from a
shared library (``casadi.external``) compiled from its generated C. Libraries
are cached in ``$SYMFD_CACHE`` (default ``~/.cache/symfd``) under the name of the
function and a SHA-256 of the model hash, the CasADi version and the generated
C source, so a second run loads the library instead of compiling it, and an
entry is used only if it was built from exactly this source. A digest of the
library is stored beside it and checked before loading, and the library, its
digest and the folder must be the user's and writable by nobody else; otherwise
the library is rebuilt.

The compiler is ``$CC`` (default ``cc``). Without a working compiler, or with
``SYMFD_COMPILE=0``, :func:`compiled` returns the function itself (CasADi's
virtual machine): slower, the same results. :class:`BufferedFunction` makes
low-overhead numeric calls and switches to the compiled function when it is hot.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Any, cast

import casadi as ca
import numpy as np

from symfd.files import atomic_path, atomic_write_text

_LOADED: dict[str, ca.Function] = {}
"""Libraries loaded in this process, by file name."""
COMPILE_TIMEOUT_S = 120.0
COMPILE_AFTER = 20
"""Points evaluated by a :class:`BufferedFunction` after which it is compiled (if not cached)."""
_GENERATED_CLASSES = ("SXFunction", "MXFunction")
"""Function classes whose generated C compiles (solvers and rootfinders may not)."""


def cache_dir() -> Path:
    """The cache folder: ``$SYMFD_CACHE`` or ``~/.cache/symfd``."""
    return Path(os.environ.get("SYMFD_CACHE") or Path.home() / ".cache" / "symfd")


def compiler() -> str | None:
    """The C compiler's path (``$CC``, default ``cc``), or None if there is none or
    ``SYMFD_COMPILE=0``."""
    if os.environ.get("SYMFD_COMPILE", "1") == "0":
        return None
    return shutil.which(os.environ.get("CC") or "cc")


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


class _CompileError(Exception):
    """The compiler is missing, timed out or rejected the source."""


def _compile(cc: str, c_file: Path, out: Path) -> None:
    try:
        done = subprocess.run([cc, "-O2", "-fPIC", "-shared", str(c_file), "-o", str(out),
                               "-lm"], capture_output=True, timeout=COMPILE_TIMEOUT_S,
                              check=False)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise _CompileError(str(exc)) from exc
    if done.returncode != 0:
        raise _CompileError(done.stderr.decode(errors="replace"))


def _build(source: str, library: Path, cc: str) -> bool:
    """Compile ``source`` into ``library`` (atomically); False if that fails."""
    try:
        library.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(prefix="symfd-cc-") as tmp:
            c_file = Path(tmp) / "f.c"
            c_file.write_text(source)
            with atomic_path(library) as out:
                _compile(cc, c_file, out)
        library.chmod(0o700)  # after the rename, which keeps an earlier file's mode
        stamp = atomic_write_text(library.with_name(library.name + ".sha256"), _digest(library))
        stamp.chmod(0o600)
    except (OSError, _CompileError):
        return False
    return True


def _private(path: Path) -> bool:
    """True if ``path`` is ours and nobody else may write it (POSIX; always True elsewhere)."""
    if not hasattr(os, "getuid"):
        return True
    st = path.stat()
    return st.st_uid == os.getuid() and not st.st_mode & 0o022


def _cached_library(library: Path) -> bool:
    """True if ``library`` exists, matches its stored digest, and it, its digest and its
    folder are writable by us alone."""
    stamp = library.with_name(library.name + ".sha256")
    try:
        return (library.is_file() and all(_private(p) for p in (library.parent, library, stamp))
                and stamp.read_text().strip() == _digest(library))
    except OSError:
        return False


def compiled(fun: ca.Function, model_hash: str, build: bool = True) -> ca.Function:
    """``fun`` loaded from compiled C (cached per model on disk), or ``fun`` itself.

    Parameters
    ----------
    fun : a casadi.Function (functions that cannot be code-generated are returned as they are)
    model_hash : the hash of the model it was built from (:meth:`symfd.model.Model.hash`)
    build : compile if the cache has no entry (False: only load an existing one)

    Returns
    -------
    casadi.Function
        The external function of the same name, inputs and outputs; ``fun`` when
        no compiler is available or compilation fails.
    """
    cc = compiler()
    if cc is None or fun.class_name() not in _GENERATED_CLASSES:
        return fun
    source = ca.CodeGenerator(f"{fun.name()}.c", {"with_header": False})
    source.add(fun)
    text = source.dump()
    digest = hashlib.sha256("\n".join([model_hash, ca.CasadiMeta.version(), text]).encode())
    key = digest.hexdigest()
    library = cache_dir() / f"{fun.name()}-{key[:32]}.so"
    if str(library) in _LOADED:
        return _LOADED[str(library)]
    if not _cached_library(library) and not (build and _build(text, library, cc)):
        return fun
    loaded = ca.external(fun.name(), str(library))
    _LOADED[str(library)] = loaded
    return loaded


class BufferedFunction:
    """Low-overhead numeric calls of a casadi.Function through preallocated buffers.

    With a ``model_hash`` the function is compiled C (:func:`compiled`):
    loaded at once if the disk cache has it, else compiled after
    :data:`COMPILE_AFTER` calls, so that one-off trims do not pay the compiler.
    Not thread-safe: one per owner (a trim problem, a model), which worker processes
    rebuild.
    """

    def __init__(self, fun: ca.Function, model_hash: str | None = None) -> None:
        self.fun = fun
        self._hash = model_hash
        self._calls = 0
        self._args = [np.zeros(fun.nnz_in(i)) for i in range(fun.n_in())]
        self._res = [np.zeros(fun.nnz_out(i)) for i in range(fun.n_out())]
        self._bind(fun if model_hash is None else compiled(fun, model_hash, build=False))

    def _bind(self, fun: ca.Function) -> None:
        self.evaluated = fun
        buffer, self._evaluate = fun.buffer()
        # CasADi's stubs give set_arg/set_res a byte-size argument its SWIG binding
        # refuses; the binding takes the buffer alone.
        self._buffer = cast(Any, buffer)
        for i, a in enumerate(self._args):
            self._buffer.set_arg(i, a.data)
        for i, r in enumerate(self._res):
            self._buffer.set_res(i, r.data)

    def __call__(self, *args: np.ndarray, points: int = 1) -> list[np.ndarray]:
        """The results of one call; ``points``: how many operating points the call
        evaluates (a ``map``-ped Function's width), counted towards :data:`COMPILE_AFTER`."""
        before, self._calls = self._calls, self._calls + points
        if before < COMPILE_AFTER <= self._calls and self._hash is not None:
            self._bind(compiled(self.fun, self._hash))
        for dst, src in zip(self._args, args, strict=True):
            dst[:] = src
        self._evaluate()
        return [r.copy() for r in self._res]

    def stats(self) -> dict[str, Any]:
        """Statistics of the last call (solver iterations, status)."""
        return self._buffer.stats()
