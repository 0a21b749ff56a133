"""The house rules that a reader of ``src/`` relies on, checked on every module.

* every public module declares ``__all__``, and every name in it exists;
* no module passes ~1,200 lines (split it by job);
* the package imports without cycles closed by function-level imports (checked by importing
  every module on its own, in a fresh interpreter, in one subprocess).
"""

from __future__ import annotations

import ast
import importlib
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

import bracketalg

SRC = Path(bracketalg.__file__).resolve().parent
MAX_LINES = 1200


def _modules() -> list[str]:
    names = ["bracketalg"]
    for info in pkgutil.walk_packages([str(SRC)], prefix="bracketalg."):
        if not info.name.endswith("__main__"):  # running it is its job
            names.append(info.name)
    return sorted(names)


def _is_public(name: str) -> bool:
    return not any(part.startswith("_") for part in name.split(".")[1:])


MODULES = _modules()
PUBLIC = [m for m in MODULES if _is_public(m)]


def _path(module: str) -> Path:
    parts = module.split(".")[1:]
    base = SRC.joinpath(*parts)
    return base / "__init__.py" if base.is_dir() else base.with_suffix(".py")


@pytest.mark.parametrize("module", PUBLIC)
def test_public_module_declares_all(module: str) -> None:
    path = _path(module)
    tree = ast.parse(path.read_text(encoding="utf-8"))
    defines_something = any(
        isinstance(node, (ast.FunctionDef, ast.ClassDef)) and not node.name.startswith("_")
        for node in tree.body
    )
    declared = [
        node
        for node in tree.body
        if isinstance(node, ast.Assign)
        and any(isinstance(t, ast.Name) and t.id == "__all__" for t in node.targets)
    ]
    if not defines_something and not declared:
        pytest.skip(f"{module} defines no public function or class")
    assert declared, f"{path}: public module without __all__"
    mod = importlib.import_module(module)
    missing = [name for name in mod.__all__ if not hasattr(mod, name)]
    assert not missing, f"{module}.__all__ names what the module lacks: {missing}"
    public_defs = {
        node.name
        for node in tree.body
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)) and not node.name.startswith("_")
    }
    undeclared = sorted(public_defs - set(mod.__all__))
    assert not undeclared, (
        f"{module}: public definitions missing from __all__ (add them, or make them private "
        f"with a leading underscore): {undeclared}"
    )


def test_no_module_too_long() -> None:
    long = {
        str(p.relative_to(SRC)): n
        for p in SRC.rglob("*.py")
        if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES
    }
    assert not long, f"modules over {MAX_LINES} lines (split them by job): {long}"


def test_every_module_imports_on_its_own() -> None:
    # One fresh interpreter per module would cost seconds each; one interpreter that imports
    # each module first in a clean ``sys.modules`` state is enough to reveal an import cycle
    # (a cycle shows as ImportError: partially initialised module).
    code = (
        "import importlib, sys\n"
        "bad = []\n"
        f"for name in {MODULES!r}:\n"
        "    for m in [k for k in sys.modules if k.startswith('bracketalg')]:\n"
        "        del sys.modules[m]\n"
        "    try:\n"
        "        importlib.import_module(name)\n"
        "    except ImportError as exc:\n"
        "        bad.append(f'{name}: {exc}')\n"
        "print('\\n'.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "", f"modules that fail to import on their own:\n{out.stdout}"


def test_no_project_import_inside_a_function() -> None:
    # A function-level ``from bracketalg... import`` is how a cycle gets dodged; fix the layering
    # instead.  (Optional third-party dependencies may be imported lazily.)
    found = []
    for path in sorted(SRC.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for func in ast.walk(tree):
            if not isinstance(func, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            for node in ast.walk(func):
                if isinstance(node, ast.ImportFrom) and (
                    node.level > 0 or (node.module or "").split(".")[0] == "bracketalg"
                ):
                    found.append(f"{path.relative_to(SRC)}:{node.lineno}")
                elif isinstance(node, ast.Import) and any(
                    a.name.split(".")[0] == "bracketalg" for a in node.names
                ):
                    found.append(f"{path.relative_to(SRC)}:{node.lineno}")
    assert not found, f"project imports inside functions: {found}"
