"""The layering rules of the project, checked on the source: no decision on message text,
no import cycle (nor a function-level import that closes one), geometry never imports the
AlphaGeometry package, no oversized module, and every public module declares ``__all__``
(with every public definition in it)."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import networkx as nx
import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = SRC / "bracketalg"
MAX_LINES = 1200


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(SRC).with_suffix("")
        parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _resolve(name: str) -> str | None:
    """The project module an import names (``a.b.c`` may name ``a.b`` plus an attribute)."""
    while name:
        if name in MODULES:
            return name
        name = name.rpartition(".")[0]
    return None


def _imports(path: Path) -> tuple[set[str], set[str]]:
    """(module-level imports, imports inside functions) of project modules; imports under
    ``if TYPE_CHECKING:`` are annotations only and not counted."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    top, inner = set(), set()

    def names(node) -> list[str]:
        if isinstance(node, ast.Import):
            return [a.name for a in node.names]
        base = node.module or ""
        return [f"{base}.{a.name}" for a in node.names] + [base]

    def visit(node, in_function: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                continue
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                for n in names(child):
                    m = _resolve(n)
                    if m is not None:
                        (inner if in_function else top).add(m)
            visit(child, in_function or isinstance(child, (ast.FunctionDef,
                                                          ast.AsyncFunctionDef)))

    visit(tree, False)
    return top, inner


IMPORTS = {m: _imports(p) for m, p in MODULES.items()}


def _graph() -> nx.DiGraph:
    g = nx.DiGraph()
    for m, (top, _) in IMPORTS.items():
        g.add_node(m)
        for n in top:
            if n != m and not m.startswith(n + "."):  # a package's own __init__ is no edge
                g.add_edge(m, n)
    return g


def test_no_import_cycle():
    cycles = list(nx.simple_cycles(_graph()))
    assert not cycles, f"import cycles: {cycles[:5]}"


def test_no_function_level_import_closes_a_cycle():
    g = _graph()
    dodges = [
        f"{m} imports {n} inside a function, and {n} imports {m}"
        for m, (_, inner) in IMPORTS.items()
        for n in inner
        if n != m and n in g and m in nx.descendants(g, n)
    ]
    assert not dodges, dodges


def test_geometry_never_imports_alphageometry():
    bad = [m for m, (top, inner) in IMPORTS.items() if m.startswith("bracketalg.geometry")
           and any(n.startswith("bracketalg.alphageometry") for n in top | inner)]
    assert not bad, bad


def _message_decisions(path: Path, root: Path = SRC) -> list[str]:
    """``x in str(exc)``, ``... in r.note`` / ``.detail`` / ``.message``, and
    ``.startswith`` / ``.endswith`` on them: decisions taken on the text of a message."""
    text_attrs = {"note", "detail", "message", "reason"}
    tree = ast.parse(path.read_text(encoding="utf-8"))

    def is_text(node) -> bool:
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            return node.func.id == "str"
        return isinstance(node, ast.Attribute) and node.attr in text_attrs

    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare) and any(isinstance(o, (ast.In, ast.NotIn))
                                                 for o in node.ops):
            if any(is_text(c) for c in node.comparators):
                out.append(f"{path.relative_to(root)}:{node.lineno}: {ast.unparse(node)}")
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                and node.func.attr in ("startswith", "endswith") and is_text(node.func.value)):
            out.append(f"{path.relative_to(root)}:{node.lineno}: {ast.unparse(node)}")
    return out


def test_no_decision_on_message_text():
    found = [x for p in MODULES.values() for x in _message_decisions(p)]
    assert not found, "decisions on message text (use an exception class or a typed field):\n" \
        + "\n".join(found)


def test_the_message_check_catches_the_old_patterns(tmp_path):
    sample = tmp_path / "sample.py"
    sample.write_text("def f(exc, r, v):\n    if NO_POINT in str(exc): pass\n"
                      "    if _CUT in r.note: pass\n    return v.detail.startswith('x')\n")
    assert len(_message_decisions(sample, tmp_path)) == 3


def test_no_module_is_oversized():
    big = {str(p.relative_to(SRC)): n for p in MODULES.values()
           if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES}
    assert not big, f"modules over {MAX_LINES} lines (split them by job): {big}"


PUBLIC = sorted(m for m in MODULES if not any(p.startswith("_") for p in m.split(".")[1:]))


@pytest.mark.parametrize("module", PUBLIC)
def test_public_module_declares_all(module: str) -> None:
    tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
    public_defs = {
        node.name
        for node in tree.body
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)) and not node.name.startswith("_")
    }
    declared = any(
        isinstance(node, ast.Assign)
        and any(isinstance(t, ast.Name) and t.id == "__all__" for t in node.targets)
        for node in tree.body
    )
    if not public_defs and not declared:
        pytest.skip(f"{module} defines no public function or class")
    assert declared, f"{MODULES[module]}: public module without __all__"
    mod = importlib.import_module(module)
    missing = [name for name in mod.__all__ if not hasattr(mod, name)]
    assert not missing, f"{module}.__all__ names what the module lacks: {missing}"
    undeclared = sorted(public_defs - set(mod.__all__))
    assert not undeclared, (
        f"{module}: public definitions missing from __all__ (add them, or make them private "
        f"with a leading underscore): {undeclared}"
    )
