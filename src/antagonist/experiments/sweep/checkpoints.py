"""Checkpoints of a sweep: one JSON file per finished task, so an interrupted run resumes."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

from antagonist.errors import ValidationError
from antagonist.experiments.sweep.spec import SweepSpec

__all__ = ["Checkpoints", "atomic_write"]


class Checkpoints:
    """One JSON file per finished task, written atomically, plus a manifest naming the sweep."""

    def __init__(self, folder: Path, spec: SweepSpec, resume: bool, restart: bool):
        self.folder = folder
        manifest = folder / "manifest.json"
        fingerprint = spec.fingerprint()
        if folder.exists() and restart:
            shutil.rmtree(folder)
        if folder.exists() and not resume:
            finished = len(list(folder.glob("task-*.json")))
            raise ValidationError(
                "--resume",
                f"{folder} holds {finished} finished task(s) of an interrupted run: continue it with "
                "--resume, or discard them with --restart",
            )
        if folder.exists():
            try:
                found = json.loads(manifest.read_text()).get("fingerprint")
            except (OSError, ValueError):
                found = None
            if found != fingerprint:
                raise ValidationError(
                    "--resume",
                    f"the checkpoints in {folder} belong to another sweep (or another "
                    "version); discard them with --restart",
                )
        folder.mkdir(parents=True, exist_ok=True)
        atomic_write(manifest, json.dumps({"sweep": spec.name, "fingerprint": fingerprint, "tasks": len(spec.tasks())}))

    def path(self, index: int) -> Path:
        return self.folder / f"task-{index:06d}.json"

    def done(self) -> set[int]:
        out = set()
        for p in self.folder.glob("task-*.json"):
            try:
                json.loads(p.read_text())
                out.add(int(p.stem.split("-")[1]))
            except (OSError, ValueError):
                p.unlink(missing_ok=True)  # a torn write cannot happen (atomic), but be safe
        return out

    def save(self, result: dict):
        atomic_write(self.path(result["index"]), json.dumps(result))

    def load(self, index: int) -> dict:
        return json.loads(self.path(index).read_text())


def atomic_write(path: Path, text: str):
    tmp = path.with_name(f"{path.name}.{os.getpid()}.part")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)
