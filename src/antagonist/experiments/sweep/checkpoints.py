"""Checkpoints of a sweep: one JSON file per finished task, so an interrupted run resumes.

``OUT/NAME.checkpoints/`` holds ``manifest.json`` (written when the first task finishes,
never before: a run that stops earlier leaves nothing behind) and one
``task-NNNNNN.json`` per finished task, each written atomically (a temporary file, synced,
then renamed: a file is complete or absent; a failed write leaves no partial file).

Format 2 (:data:`FORMAT`). A task file is one JSON object::

    {"format": 2, "sweep": NAME, "fingerprint": ..., "task": 12, "points": ...,
     "values": [[...], ...], "errors": ["", ...], "sha256": ...}

``fingerprint`` is :meth:`SweepSpec.fingerprint` (the whole sweep and the version),
``points`` a hash of the task's own points, ``sha256`` the SHA-256 of the object without it
(compact JSON, sorted keys). On ``--resume`` each file is verified (a regular file of
plausible size, valid JSON, the checksum, the sweep, the task, the points, the shape of
the values); one that fails is reported by name on stderr and run again, never merged.
The checksum detects damage and edits, not a forger (who can recompute it): the folder
must be as trusted as the results. Checkpoints of format 1 (antagonist before this
format) carry no checksum: they are refused (``--restart`` discards them).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import shutil
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

from antagonist.errors import AntagonistError, ValidationError
from antagonist.experiments.sweep.spec import SweepSpec
from antagonist.keypaths import brief
from antagonist.scenario.tables import read_bytes

__all__ = ["FORMAT", "Checkpoints", "atomic_write", "missing_folders", "tidy_interrupted"]

#: The checkpoint format this version writes and reads.
FORMAT = 2
MANIFEST = "manifest.json"
_TASK = re.compile(r"task-(\d{6,})\.json")
_KEYS = {"format", "sweep", "fingerprint", "task", "points", "values", "errors", "sha256"}


def _to_stderr(message: str):
    print(message, file=sys.stderr, flush=True)


class Checkpoints:
    """The checkpoint folder of one sweep.

    Creating it only looks: it refuses (:class:`ValidationError`) a folder it must not use
    (not a directory, checkpoints without ``resume``, a malformed or foreign manifest) and,
    with ``resume``, verifies the task files, reporting each bad one through ``report``.
    :meth:`prepare` then removes what the run replaces, :meth:`save` checkpoints a task.
    """

    def __init__(
        self, folder: Path, spec: SweepSpec, resume: bool, restart: bool, report: Callable[[str], None] | None = None
    ):
        self.folder = Path(folder)
        self.spec = spec
        self.fingerprint = spec.fingerprint()
        self.report = report or _to_stderr
        self.results: dict[int, dict] = {}
        self._stale: list[Path] = []  # bad task files and torn writes, removed by prepare()
        self._discard = False  # remove the whole folder in prepare()
        self._started = False  # the manifest is written (by this run or the interrupted one)
        # a task file holds at most chunk_size points of a few numbers and one message each
        self._limit = 65_536 + spec.chunk_size * (32 * len(spec.metrics) + 4096)
        self._inspect(resume, restart)

    def _show(self, path: Path) -> str:
        return f"{self.folder.name}/{path.name}"

    def _inspect(self, resume: bool, restart: bool):
        folder = self.folder
        if not os.path.lexists(folder):
            return
        if folder.is_symlink() or not folder.is_dir():
            raise ValidationError(str(folder), "is in the way of the sweep's checkpoints: not a directory; move it")
        if restart:
            self._discard = True
            return
        entries = sorted(folder.iterdir())
        tasks = [p for p in entries if p.name.startswith("task-") and p.name.endswith(".json")]
        if not tasks:  # nothing finished: at most a manifest and torn writes
            self._discard = True
            return
        if not resume:
            raise ValidationError(
                "--resume",
                f"{folder} holds {len(tasks)} finished task(s) of an interrupted run: continue it with "
                "--resume, or discard them with --restart",
            )
        self._check_manifest()
        self._started = True
        for path in tasks:
            reason, result = self._verify(path)
            if result is not None:
                self.results[result["index"]] = result
            else:
                self.report(f"checkpoint {self._show(path)}: {reason}")
                self._stale.append(path)
        self._stale += [p for p in entries if p.name.endswith(".part")]

    def _check_manifest(self):
        path = self.folder / MANIFEST
        try:
            data = json.loads(read_bytes(path, 65_536))
            problem = None
        except FileNotFoundError:
            problem = "is missing"
        except (ValueError, RecursionError) as err:
            problem = f"is not valid JSON ({brief(str(err))})"
        if problem is None and not isinstance(data, dict):
            problem = "is not a JSON object"
        elif problem is None and data.get("format") != FORMAT:
            found = data.get("format", 1)
            problem = f"is of checkpoint format {brief(repr(found))}; this version reads format {FORMAT} only"
        if problem is not None:
            raise ValidationError(
                f"checkpoint manifest {self._show(path)}", f"{problem}; discard the checkpoints with --restart"
            )
        if data.get("fingerprint") != self.fingerprint or data.get("sweep") != self.spec.name:
            raise ValidationError(
                "--resume",
                f"the checkpoints in {self.folder} belong to another sweep (or another version); "
                "discard them with --restart",
            )

    def _verify(self, path: Path) -> tuple[str, dict | None]:
        """``(why it is refused, None)`` or ``("", the task's result)``."""
        m = _TASK.fullmatch(path.name)
        if m is None or int(m.group(1)) >= self.spec.n_tasks or self.path(int(m.group(1))) != path:
            return f"is not a task of this sweep (it has {self.spec.n_tasks}); removing it", None
        index = int(m.group(1))
        rerun = "; re-running it"
        try:
            raw = read_bytes(path, self._limit)
        except FileNotFoundError:
            return "vanished" + rerun, None
        except ValueError as err:  # not a regular file, too large, unreadable
            return str(err) + rerun, None
        try:
            body = json.loads(raw)
        except (ValueError, RecursionError):
            return "is not valid JSON (truncated or garbled)" + rerun, None
        if not isinstance(body, dict) or body.get("format") != FORMAT or body.keys() != _KEYS:
            return f"is not a checkpoint of format {FORMAT}" + rerun, None
        if body["sha256"] != _checksum(body):
            return "checksum mismatch" + rerun, None
        if body["sweep"] != self.spec.name or body["fingerprint"] != self.fingerprint:
            return "belongs to another sweep" + rerun, None
        if body["task"] != index or body["points"] != _digest(self.spec.task(index)):
            return f"holds another task than task {index}" + rerun, None
        problem = self._shape_problem(index, body["values"], body["errors"])
        if problem:
            return problem + rerun, None
        return "", {"index": index, "values": np.asarray(body["values"], dtype=float), "errors": body["errors"]}

    def _shape_problem(self, index: int, values, errors) -> str:
        n, m = len(self.spec.task(index)), len(self.spec.metrics)
        ok = isinstance(values, list) and isinstance(errors, list) and len(values) == len(errors) == n
        ok = ok and all(isinstance(row, list) and len(row) == m for row in values)
        ok = ok and all(type(v) is float or v is None for row in values for v in row)
        ok = ok and all(isinstance(e, str) for e in errors)
        return "" if ok else f"has the wrong shape (expected {n} point(s) x {m} metric(s) and {n} messages)"

    def done(self) -> set[int]:
        """The tasks finished and verified."""
        return set(self.results)

    def prepare(self):
        """Remove what this run replaces: the whole folder (``restart``, or nothing finished
        in it), or the bad task files and torn writes."""
        if self._discard and self.folder.exists():
            shutil.rmtree(self.folder)
        for path in self._stale:
            if path.is_dir() and not path.is_symlink():
                shutil.rmtree(path)
            else:
                path.unlink(missing_ok=True)

    def path(self, index: int) -> Path:
        return self.folder / f"task-{index:06d}.json"

    def save(self, result: dict):
        """Checkpoint a finished task (the manifest first, for the first task of a run)."""
        index, values, errors = self._check_result(result)
        body = {"format": FORMAT, "sweep": self.spec.name, "fingerprint": self.fingerprint, "task": index}
        body.update(points=_digest(self.spec.task(index)), values=values, errors=errors)
        body["sha256"] = _checksum(body)
        path = self.path(index)
        try:
            if not self._started:
                self.folder.mkdir(parents=True, exist_ok=True)
                manifest = {"format": FORMAT, "sweep": self.spec.name, "fingerprint": self.fingerprint}
                manifest.update(tasks=self.spec.n_tasks, points=self.spec.n_points)
                atomic_write(self.folder / MANIFEST, json.dumps(manifest))
                self._started = True
            atomic_write(path, json.dumps(body))
        except OSError as err:
            raise AntagonistError(
                f"checkpoint {self._show(path)}: cannot write it ({err.strerror or err}); the tasks "
                "checkpointed before are kept: continue with --resume"
            ) from None
        self.results[index] = {"index": index, "values": np.asarray(values, dtype=float), "errors": errors}

    def _check_result(self, result) -> tuple[int, list, list]:
        index = result.get("index") if isinstance(result, dict) else None
        if type(index) is not int or not 0 <= index < self.spec.n_tasks:
            raise AntagonistError(f"a worker returned something that is not a task's result: {brief(repr(result))}")
        try:
            values = np.asarray(result.get("values"), dtype=float).tolist()
        except (TypeError, ValueError, OverflowError):
            values = None
        problem = self._shape_problem(index, values, result.get("errors"))
        if problem:
            raise AntagonistError(f"the result of task {index} {problem}")
        return index, values, list(result["errors"])

    def load(self, index: int) -> dict:
        return self.results[index]

    def remove(self):
        """Delete the folder (once the dataset holds every point)."""
        shutil.rmtree(self.folder, ignore_errors=True)


def missing_folders(out) -> list[Path]:
    """The folders of ``out`` (its parents first) that do not exist yet: what a run would create."""
    out = Path(out)
    return [p for p in (*reversed(out.parents), out) if not os.path.lexists(p)]


def tidy_interrupted(out, name: str, created: list[Path]) -> int:
    """After an interrupted run of the sweep ``name`` into ``out``: the number of finished
    tasks checkpointed in ``out/NAME.checkpoints``. When there is none, the checkpoint
    folder is removed if it holds no file, and so are the folders of ``created`` (from
    :func:`missing_folders` before the run) that are left empty: a run stopped before its
    first task leaves nothing behind. A file is never removed."""
    folder = Path(out) / f"{name}.checkpoints"
    with contextlib.suppress(OSError):
        tasks = [p for p in folder.iterdir() if _TASK.fullmatch(p.name)]
        if tasks:
            return len(tasks)
    with contextlib.suppress(OSError):
        folder.rmdir()  # only if empty
    for path in reversed(created):  # deepest first
        with contextlib.suppress(OSError):
            path.rmdir()
    return 0


def _checksum(body: dict) -> str:
    text = json.dumps({k: v for k, v in body.items() if k != "sha256"}, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def _digest(points: list[dict]) -> str:
    return hashlib.sha256(json.dumps(points, sort_keys=True, default=str).encode()).hexdigest()[:16]


def atomic_write(path: Path, text: str):
    """Write ``text`` to ``path`` so that it is complete or absent: a temporary file in the
    same folder, synced, then renamed over ``path``; on any error the temporary file is
    removed and the error raised."""
    path = Path(path)
    tmp = path.with_name(f"{path.name}.{os.getpid()}.part")
    try:
        data = text.encode("utf-8")
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | getattr(os, "O_CLOEXEC", 0), 0o644)
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view) :]
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
