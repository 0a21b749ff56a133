"""Shared pieces of the robustness tests (issue 16): byte strategies and the reader property.

The property every reader of a user file must have: for ANY bytes, it returns a valid result
or raises :class:`~bracketalg.errors.InputError` (``SchemaError`` included) whose message
names the file -- never another exception.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from bracketalg.errors import InputError

REPO = Path(__file__).resolve().parent.parent
EXAMPLES = REPO / "examples"
CATALOGS = REPO / "catalogs"
PNG = b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\x00\x00\x00\x01\x00\x00\x00\x01\x08\x02\x00\x00\x00"

READER_SETTINGS = settings(
    max_examples=60, deadline=None, derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)


@st.composite
def mutated(draw, original: bytes) -> bytes:
    """``original`` after 1-4 random edits: a byte replaced, a slice deleted, duplicated or
    moved, random bytes or a structural character inserted, the end cut off."""
    data = bytearray(original)
    for _ in range(draw(st.integers(1, 4))):
        n = len(data)
        op = draw(st.sampled_from(["replace", "delete", "insert", "duplicate", "cut", "char"]))
        i = draw(st.integers(0, max(n - 1, 0)))
        j = min(n, i + draw(st.integers(1, 40)))
        if op == "replace" and n:
            data[i] = draw(st.integers(0, 255))
        elif op == "delete":
            del data[i:j]
        elif op == "insert":
            data[i:i] = draw(st.binary(min_size=1, max_size=12))
        elif op == "duplicate":
            data[i:i] = data[i:j]
        elif op == "cut":
            del data[i:]
        else:
            data[i:i] = draw(st.sampled_from(
                [b"\n", b",", b"{", b"}", b"[", b"]", b'"', b":", b"(", b")", b"-", b"1e999",
                 b"nan", b"\xe9", b"\x00", b"#", b" ", b"99999999999999999999", b"**9", b"?",
                 b";", b"="]))
    return bytes(data)


def any_bytes(*originals: bytes):
    """Random bytes, a PNG header, or a mutation of one of ``originals``."""
    return st.one_of(st.binary(max_size=200), st.just(PNG), st.just(b""),
                     *(mutated(o) for o in originals))


def check_reader(read, path: Path, data: bytes):
    """Write ``data`` to ``path``, read it with ``read``: a result, or an InputError naming
    the file.  Returns the result (``None`` after an error)."""
    path.write_bytes(data)
    try:
        return read(path)
    except InputError as exc:
        assert path.name in str(exc), f"the error does not name the file: {exc}"
        return None


def run_cli(*args: str, cwd: Path | None = None, timeout: float = 120):
    """``python -m bracketalg ARGS`` in a subprocess: (exit code, stdout, stderr)."""
    env = dict(os.environ, PYTHONPATH=str(REPO / "src"))
    proc = subprocess.run([sys.executable, "-m", "bracketalg", *args], capture_output=True,
                          text=True, cwd=cwd or REPO, env=env, timeout=timeout)
    return proc.returncode, proc.stdout, proc.stderr


def first_line(text: str) -> str:
    return text.splitlines()[0] if text else ""
