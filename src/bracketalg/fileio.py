"""Atomic file output (write to a temporary file in the same folder, then rename) and the
one reader of user text files (:func:`read_text`: a located error for any bytes)."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

from bracketalg.errors import InputError, SourceLocation

__all__ = [
    "atomic_write_bytes",
    "atomic_write_json",
    "atomic_write_text",
    "byte_location",
    "read_text",
]


def byte_location(path: str | os.PathLike[str], data: bytes, offset: int) -> SourceLocation:
    r"""The 1-based line and column (in characters of the line's valid prefix) of byte
    ``offset`` of ``data``, the content of ``path``.

    >>> str(byte_location("a.geo", b"point A\npoint \xe9", 14))
    'a.geo:2:7'
    """
    start = data.rfind(b"\n", 0, offset) + 1
    prefix = data[start:offset].decode("utf-8", errors="replace")
    return SourceLocation(str(path), data.count(b"\n", 0, offset) + 1, len(prefix) + 1)


def read_text(path: str | os.PathLike[str]) -> str:
    r"""The text of a user file, which must be UTF-8 (an initial byte-order mark is dropped).

    Parameters
    ----------
    path
        The file to read.

    Returns
    -------
    str
        Its text.

    Raises
    ------
    InputError
        When the file cannot be read (missing, a folder, no permission), or when it is not
        text: a byte that is not UTF-8, or a NUL byte (a binary file), located at its line
        and column.

    Examples
    --------
    >>> import tempfile, os
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = os.path.join(d, "bad.geo")
    ...     with open(p, "wb") as f:
    ...         _ = f.write(b"point A # caf\xe9")
    ...     try:
    ...         read_text(p)
    ...     except InputError as exc:
    ...         (exc.location.line, exc.location.column, exc.message)
    (1, 14, 'not UTF-8 text (byte 0xe9); save the file as UTF-8')
    """
    try:
        data = Path(path).read_bytes()
    except IsADirectoryError:
        raise InputError(f"{path}: is a folder, not a file") from None
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror or exc}") from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(
            f"not UTF-8 text (byte 0x{data[exc.start]:02x}); save the file as UTF-8",
            byte_location(path, data, exc.start),
        ) from None
    nul = data.find(b"\0")
    if nul >= 0:
        raise InputError(
            "a binary file, not text (NUL byte)", byte_location(path, data, nul)
        )
    return text


def _umask_mode() -> int:
    """The mode an ordinary ``open(path, "w")`` would give (mkstemp's default is 0600)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def atomic_write_text(path: str | os.PathLike[str], text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` so that readers see either the old file or the whole new one."""
    return atomic_write_bytes(path, text.encode(encoding))


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to a temporary file beside ``path``, flush it to disk, then rename it."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        os.chmod(tmp, _umask_mode())
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return target


def atomic_write_json(path: str | os.PathLike[str], obj: Any) -> Path:
    """Write ``obj`` as indented JSON, atomically."""
    return atomic_write_text(path, json.dumps(obj, indent=1, sort_keys=False) + "\n")
