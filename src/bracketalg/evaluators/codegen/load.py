"""Entry points: generate, write and load evaluator modules of catalogs, and compile flint
polynomials into vectorised evaluators (in memory, C sources in a private per-content
cache)."""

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
from pathlib import Path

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

# --- public entry points ----------------------------------------------------------------------

def _as_catalog(catalog_or_path: Catalog | str | os.PathLike) -> Catalog:
    if isinstance(catalog_or_path, Catalog):
        return catalog_or_path
    return read_catalog(catalog_or_path)


def generate_source(catalog: Catalog | str | os.PathLike, backend: str = "numpy",
                    ids: Sequence[str] | None = None, absolute: bool = False) -> str:
    """Text of the standalone evaluator module of ``catalog`` (for ``c``, the loader; see
    :func:`generate_files`)."""
    return generate_files(catalog, backend, ids, absolute)["py"]


def generate_files(catalog: Catalog | str | os.PathLike, backend: str = "numpy",
                   ids: Sequence[str] | None = None, absolute: bool = False) -> dict[str, str]:
    """``{"py": module, "c": kernels (C backend only)}`` for ``catalog``."""
    if backend not in BACKENDS:
        raise InputError(f"unknown backend {backend!r}: expected one of {', '.join(BACKENDS)}")
    return render(plan_catalog(_as_catalog(catalog), ids, absolute), backend)


def write_evaluator(catalog: Catalog | str | os.PathLike, output: str | os.PathLike,
                    backend: str = "numpy", ids: Sequence[str] | None = None,
                    absolute: bool = False) -> list[Path]:
    """Write the evaluator module of ``catalog`` to ``output`` (see :func:`write_plan`)."""
    if backend not in BACKENDS:
        raise InputError(f"unknown backend {backend!r}: expected one of {', '.join(BACKENDS)}")
    return write_plan(plan_catalog(_as_catalog(catalog), ids, absolute), output, backend)


def write_plan(plan: EvaluatorPlan, output: str | os.PathLike,
               backend: str = "numpy") -> list[Path]:
    """Write ``output`` (``.py``; the C backend also writes the ``.c`` beside it and builds it
    when a compiler is present).  Everything is generated before anything is written."""
    output = Path(output)
    if output.suffix != ".py":
        raise InputError(f"output {output} must be a .py file")
    files = render(plan, backend)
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
    """Per-user cache folder (mode 0700, owner checked) for C sources built in memory."""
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


_CACHE: dict[tuple, types.ModuleType] = {}
_CACHE_LOCK = threading.Lock()


def load_evaluator(catalog_or_path: Catalog | str | os.PathLike, backend: str = "numpy",
                   ids: Sequence[str] | None = None, absolute: bool = False) -> types.ModuleType:
    """The evaluator module of a catalog, built in memory (cached by catalog digest, backend and
    selection); same interface as the written module."""
    catalog = _as_catalog(catalog_or_path)
    key = (catalog.digest(), backend, None if ids is None else tuple(ids), bool(absolute))
    with _CACHE_LOCK:
        if key not in _CACHE:
            files = generate_files(catalog, backend, ids, absolute)
            _CACHE[key] = module_from_files(files, f"bracketalg_eval_{key[0][:12]}_{backend}")
        return _CACHE[key]


@dataclass(frozen=True, eq=False)
class CompiledPolynomials:
    """A vectorised evaluator of several polynomials: ``f(X)`` maps (N, len(variables)) float64
    rows to (N, len(names)).  ``f(X, check=True)`` also returns the cancellation mask,
    ``f(X, refine=True, rtol=...)`` recomputes flagged rows exactly, and :meth:`error_bound`
    gives the forward error bounds (see the module docstring)."""

    module: types.ModuleType
    plan: EvaluatorPlan

    @property
    def names(self) -> tuple[str, ...]:
        return self.module.INVARIANTS

    @property
    def variables(self) -> tuple[str, ...]:
        return self.module.COEFFICIENTS

    def __call__(self, X, check: bool = False, rtol: float = 1e-8, refine: bool = False):
        return self.module.evaluate(X, check=check, rtol=rtol, refine=refine)

    def error_bound(self, X):
        return self.module.error_bound(X)


def compile_polynomials(polys: Sequence | Mapping, variables: Sequence[str],
                        names: Sequence[str] | None = None,
                        backend: str = "numpy") -> Callable:
    """Compile flint polynomials (a sequence, or a mapping name → polynomial) into a vectorised
    float64 evaluator whose columns are ``variables`` (see :class:`CompiledPolynomials`)."""
    plan = plan_polynomials(polys, variables, names)
    files = render(plan, backend)
    return CompiledPolynomials(module_from_files(files, "bracketalg_compiled"), plan)



__all__ = ["CompiledPolynomials", "compile_polynomials", "generate_files", "generate_source",
           "load_evaluator", "module_from_files", "write_evaluator", "write_plan"]
