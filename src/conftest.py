"""Doctest collection over ``src/`` (``--doctest-modules``, pyproject): a module that imports
an optional dependency at import time is skipped when that dependency is absent."""

from __future__ import annotations

import importlib.util

# module (relative to this directory) -> the optional dependency it imports at load time
_OPTIONAL = {
    "bracketalg/evaluators/_recognize_kernels.py": "numba",
}

collect_ignore = [path for path, dep in _OPTIONAL.items() if importlib.util.find_spec(dep) is None]
