"""Many scans at once: each file read and analysed by :func:`~bracketalg.scan.pipeline.analyze`
as one job on an executor (a survey's scans are independent; a scan's own stages are
vectorized and would cost more to ship than to compute).

Jobs carry file names, not point arrays: the workers read the files, so a multi-machine
cluster needs them on a file system every worker sees.  Each job's time budget starts when
the job does, on the worker's clock.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence

from bracketalg.deadline import NEVER, Deadline
from bracketalg.parallel import map_unordered
from bracketalg.scan.io import read_scan
from bracketalg.scan.model import ScanScene
from bracketalg.scan.pipeline import ScanParams, analyze

__all__ = ["analyze_files"]


def _analyze_file(shared: tuple[ScanParams, float | None], path: str) -> ScanScene:
    params, seconds = shared
    deadline = Deadline(seconds) if seconds else NEVER
    return analyze(read_scan(path), params, None, deadline)


def analyze_files(
    paths: Sequence[str | os.PathLike[str]],
    params: ScanParams | None = None,
    executor=None,
    *,
    seconds: float | None = None,
    on_scene: Callable[[int, ScanScene], None] | None = None,
) -> list[ScanScene]:
    """The scene of every scan file, in the order of ``paths``.

    Parameters
    ----------
    paths : sequence of path
        Scan files (:func:`~bracketalg.scan.io.read_scan`).
    params : ScanParams, optional
        The thresholds, the same for every scan (default ``ScanParams()``).
    executor : optional
        Where the scans are analysed (:func:`bracketalg.parallel.map_unordered`).
    seconds : float, optional
        Time budget of each scan's analysis.
    on_scene : callable, optional
        ``on_scene(index, scene)`` as each scan finishes (to write its outputs).

    Returns
    -------
    list of ScanScene

    Raises
    ------
    InputError
        A file that cannot be read as a scan (located), or a scan with too few returns.
    TooExpensiveError
        A scan ran past ``seconds``.

    Examples
    --------
    >>> import os, tempfile
    >>> from bracketalg.scan.simulate import parse_polyhedra, write_simulation
    >>> s = parse_polyhedra({"schema": "bracketalg.polyhedra/1",
    ...     "grid": {"elevation": [-12, 12, 60], "azimuth": [-12, 12, 60]},
    ...     "objects": [{"parts": [{"box": {"center": [4, 0, 0], "size": [1, 1, 1], "yaw": 30}}]}]})
    >>> path, _ = write_simulation(s, os.path.join(tempfile.mkdtemp(), "box.npz"))
    >>> [len(scene.planes) for scene in analyze_files([path, path])]
    [2, 2]
    """
    params = params if params is not None else ScanParams()
    out: dict[int, ScanScene] = {}
    jobs = [os.fspath(p) for p in paths]
    for i, scene in map_unordered(_analyze_file, jobs, executor, shared=(params, seconds)):
        out[i] = scene
        if on_scene is not None:
            on_scene(i, scene)
    return [out[i] for i in range(len(jobs))]
