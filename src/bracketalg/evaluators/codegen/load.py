"""Entry points: generate, write and load evaluator modules of catalogs, and compile flint
polynomials into vectorised evaluators (in memory; C sources and the rendered modules of
catalogs in a private per-user cache keyed by content hash, so that a second process skips
planning, rendering and compiling)."""

from __future__ import annotations

import hashlib
import importlib.util
import os
import shutil
import tempfile
import threading
import types
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from bracketalg import __version__
from bracketalg.errors import InputError
from bracketalg.evaluators.codegen.plan import (
    BACKENDS,
    EvaluatorPlan,
    plan_catalog,
    plan_polynomials,
)
from bracketalg.evaluators.codegen.render import render
from bracketalg.fileio import atomic_write_bytes, atomic_write_text
from bracketalg.invariants.catalog import Catalog, read_catalog

_HERE = Path(__file__).resolve().parent


def _as_catalog(catalog_or_path: Catalog | str | os.PathLike) -> Catalog:
    if isinstance(catalog_or_path, Catalog):
        return catalog_or_path
    return read_catalog(catalog_or_path)


def _check_backend(backend: str) -> None:
    if backend not in BACKENDS:
        raise InputError(f"unknown backend {backend!r}: expected one of {', '.join(BACKENDS)}")


def generate_source(catalog: Catalog | str | os.PathLike, backend: str = "numpy",
                    ids: Sequence[str] | None = None, absolute: bool = False,
                    checked: bool = True) -> str:
    """Text of the standalone evaluator module of ``catalog`` (for ``c``, the loader; see
    :func:`generate_files`)."""
    return generate_files(catalog, backend, ids, absolute, checked)["py"]


def generate_files(catalog: Catalog | str | os.PathLike, backend: str = "numpy",
                   ids: Sequence[str] | None = None, absolute: bool = False,
                   checked: bool = True) -> dict[str, str]:
    """``{"py": module, "c": kernels (C backend only)}`` for ``catalog`` (see
    :func:`write_evaluator` for the parameters)."""
    _check_backend(backend)
    return render(plan_catalog(_as_catalog(catalog), ids, absolute), backend, checked)


def write_evaluator(catalog: Catalog | str | os.PathLike, output: str | os.PathLike,
                    backend: str = "numpy", ids: Sequence[str] | None = None,
                    absolute: bool = False, checked: bool = True) -> list[Path]:
    """Write the standalone evaluator module of a catalog (``bracketalg codegen``).

    Parameters
    ----------
    catalog : Catalog or path
        A catalog (schema ``bracketalg.catalog/1``) or its JSON file.
    output : path
        The module to write (``.py``); the C backend also writes the ``.c`` beside it and
        builds it when a compiler is present.
    backend : {"numpy", "numba", "c"}
        numpy only; numba (parallel ``prange`` kernels); or C (OpenMP, vectorised across rows).
    ids : sequence of str, optional
        Invariants to evaluate (default all).
    absolute : bool
        Include every absolute invariant of the catalog (and the invariants it needs).
    checked : bool
        ``True`` (default): ``evaluate(C)`` returns values within ``RTOL = 1e-12`` (relative)
        of the exact ones, re-evaluating cancelled entries in double-double, then exact,
        arithmetic; ``False``: the raw kernels (``codegen --unchecked``).

    Returns
    -------
    list of Path
        The files written.

    Raises
    ------
    InputError
        For a bad selection, backend or output name; nothing is written then.
    TooExpensiveError
        For the numba backend on a very large catalog (use the C backend).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from bracketalg.evaluators.recognize import CATALOG_DIR
    >>> out = Path(tempfile.mkdtemp()) / "b2_eval.py"
    >>> [p.name for p in write_evaluator(CATALOG_DIR / "binary2_projective.json", out)]
    ['b2_eval.py']
    """
    _check_backend(backend)
    return write_plan(plan_catalog(_as_catalog(catalog), ids, absolute), output, backend,
                      checked)


def write_plan(plan: EvaluatorPlan, output: str | os.PathLike, backend: str = "numpy",
               checked: bool = True) -> list[Path]:
    """Write ``output`` (``.py``; the C backend also writes the ``.c`` beside it and builds it
    when a compiler is present).  Everything is generated before anything is written."""
    output = Path(output)
    if output.suffix != ".py":
        raise InputError(f"output {output} must be a .py file")
    files = render(plan, backend, checked)
    written = []
    if "c" in files:
        written.append(atomic_write_text(output.with_suffix(".c"), files["c"]))
    written.append(atomic_write_text(output, files["py"]))
    if "c" in files and shutil.which(os.environ.get("CC", "cc")):
        _import_file(output)  # builds the main shared library next to the module
    return written


def _import_file(path: Path) -> types.ModuleType:
    spec = importlib.util.spec_from_file_location("_bracketalg_written_evaluator", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _cache_dir() -> Path:
    """Per-user cache folder (mode 0700, owner checked) for generated files."""
    d = Path(tempfile.gettempdir()) / f"bracketalg-codegen-{os.getuid()}"
    d.mkdir(mode=0o700, exist_ok=True)
    st = d.stat()
    if st.st_uid != os.getuid() or st.st_mode & 0o077:
        raise OSError(f"{d} is not private to this user: remove it")
    return d


def module_from_files(files: Mapping[str, str],
                      name: str = "bracketalg_evaluator") -> types.ModuleType:
    """Execute generated files as an in-memory module.  The C backend needs its ``.c`` on disk
    to compile: it goes to a per-content cache folder in the temporary directory."""
    module = types.ModuleType(name)
    if "c" in files:
        key = hashlib.sha256(files["c"].encode()).hexdigest()[:20]
        cpath = _cache_dir() / f"{key}.c"
        if not cpath.exists():
            atomic_write_bytes(cpath, files["c"].encode())
        module.__file__ = str(cpath.with_suffix(".py"))
    else:
        module.__file__ = f"<{name}>"
    code = compile(files["py"], module.__file__, "exec")
    exec(code, module.__dict__)  # our own generated text, built from validated values only
    return module


@lru_cache(maxsize=1)
def _generator_digest() -> str:
    """Digest of the generator's own source (a cached rendering is stale once it changes)."""
    h = hashlib.sha256(__version__.encode())
    for path in sorted(_HERE.glob("*.py")) + [_HERE.parent / "optimize.py"]:
        h.update(path.read_bytes())
    return h.hexdigest()


def _cached_files(catalog: Catalog, backend: str, ids: Sequence[str] | None, absolute: bool,
                  checked: bool) -> dict[str, str]:
    """The rendered files of a catalog selection, from the per-user cache when present (keyed
    by the catalog digest, the selection and the generator's digest), else rendered and
    stored there."""
    key = hashlib.sha256(repr((catalog.digest(), backend, None if ids is None else tuple(ids),
                               bool(absolute), bool(checked), _generator_digest())).encode())
    stem = _cache_dir() / f"render-{key.hexdigest()[:24]}"
    suffixes = ("py", "c") if backend == "c" else ("py",)
    try:
        return {s: stem.with_suffix(f".{s}").read_text() for s in suffixes}
    except OSError:
        pass
    files = generate_files(catalog, backend, ids, absolute, checked)
    for s in reversed(suffixes):  # the .py last: it marks a complete entry
        atomic_write_text(stem.with_suffix(f".{s}"), files[s])
    return files


_CACHE: dict[tuple, types.ModuleType] = {}
_CACHE_LOCK = threading.Lock()


def load_evaluator(catalog_or_path: Catalog | str | os.PathLike, backend: str = "numpy",
                   ids: Sequence[str] | None = None, absolute: bool = False,
                   checked: bool = True) -> types.ModuleType:
    """The evaluator module of a catalog, built in memory; same interface as the written
    module (:func:`write_evaluator` for the parameters).

    Modules are cached in the process by catalog digest, backend and selection, and their
    rendered files (and the C libraries) on disk, so a later process skips planning.

    Examples
    --------
    >>> import numpy as np
    >>> from bracketalg.evaluators.recognize import CATALOG_DIR
    >>> m = load_evaluator(CATALOG_DIR / "binary2_projective.json")
    >>> m.INVARIANTS[0], float(m.evaluate(np.array([[1.0, 0.0, -1.0]]))[0, 0])  # a1^2 - 4 a0 a2
    ('I2_1', 4.0)
    """
    _check_backend(backend)
    catalog = _as_catalog(catalog_or_path)
    key = (catalog.digest(), backend, None if ids is None else tuple(ids), bool(absolute),
           bool(checked))
    with _CACHE_LOCK:
        if key not in _CACHE:
            files = _cached_files(catalog, backend, ids, absolute, checked)
            _CACHE[key] = module_from_files(files, f"bracketalg_eval_{key[0][:12]}_{backend}")
        return _CACHE[key]


@dataclass(frozen=True, eq=False)
class CompiledPolynomials:
    """A vectorised evaluator of several polynomials: ``f(X)`` maps (N, len(variables)) float64
    rows to (N, len(names)), within ``rtol`` of the exact values when compiled checked (see
    the generated module's ``evaluate`` for ``refine``, ``threads`` and the reason mask), and
    :meth:`error_bound` gives the forward error bounds of the float64 kernel."""

    module: types.ModuleType
    plan: EvaluatorPlan

    @property
    def names(self) -> tuple[str, ...]:
        return self.module.INVARIANTS

    @property
    def variables(self) -> tuple[str, ...]:
        return self.module.COEFFICIENTS

    @property
    def checked(self) -> bool:
        return self.module.CHECKED

    def __call__(self, X, check: bool = False, rtol: float | None = None,
                 refine: bool | None = None, threads: int | None = None):
        rtol = self.module.RTOL if rtol is None else rtol
        if refine is None:
            refine = self.module.CHECKED
        if self.module.CHECKED:
            return self.module.evaluate(X, rtol=rtol, refine=refine, threads=threads,
                                        check=check)
        return self.module.evaluate(X, check=check, rtol=rtol, refine=refine, threads=threads)

    def error_bound(self, X):
        return self.module.error_bound(X)


def compile_polynomials(polys: Sequence | Mapping, variables: Sequence[str],
                        names: Sequence[str] | None = None, backend: str = "numpy",
                        checked: bool = True) -> Callable:
    """Compile flint polynomials into a vectorised float64 evaluator.

    Parameters
    ----------
    polys : sequence or mapping
        ``fmpz_mpoly``/``fmpq_mpoly`` polynomials (a mapping gives their names).
    variables : sequence of str
        The input columns, in order (names of the polynomials' ring).
    names : sequence of str, optional
        Output names (default ``p0, p1, ...``).
    backend : {"numpy", "numba", "c"}
        As for :func:`write_evaluator`.
    checked : bool
        ``True`` (default): values within ``RTOL`` of the exact ones (see
        :class:`CompiledPolynomials`); ``False``: the raw kernel.

    Returns
    -------
    CompiledPolynomials

    Raises
    ------
    InputError
        For bad names, variables or coefficients.

    Examples
    --------
    >>> import flint, numpy as np
    >>> x, y = flint.fmpz_mpoly_ctx.get(("x", "y"), "lex").gens()
    >>> f = compile_polynomials([(x - y) * (x + y)], ("x", "y"))
    >>> a = 1e8 + 1.0
    >>> float(f(np.array([[a, 1e8]]))[0, 0]) == 2e8 + 1  # x^2 - y^2 cancels 16 digits
    True
    """
    _check_backend(backend)
    plan = plan_polynomials(polys, variables, names)
    files = render(plan, backend, checked)
    return CompiledPolynomials(module_from_files(files, "bracketalg_compiled"), plan)


__all__ = ["CompiledPolynomials", "compile_polynomials", "generate_files", "generate_source",
           "load_evaluator", "module_from_files", "write_evaluator", "write_plan"]
