"""Writing output files so that a file is either complete under its name or not there.

Every file the package writes goes through :func:`atomic_path` (or its helpers): the
data go to a temporary file of a unique name in the target's folder,
``.NAME.<random>.part``, which then replaces the target in one ``os.replace``. So

* a reader sees the old file or the new one, never a half-written one;
* if the write fails (a full disk, Ctrl-C, an error in the writer), the temporary file
  is removed, the exception goes on, and the target is as it was;
* two processes writing the same name at once do not collide: each has its own
  temporary file, and the last to finish wins with a complete file.

:func:`output_folder` prepares a command's output folder: it refuses what cannot be one
before any work is done, and removes the folder again if it made it and nothing was
written. This module uses only the standard library, so the command line can check its
``--out`` before loading numba or matplotlib.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

from antagonist.errors import ValidationError

# typing costs the command line's --help a tenth of its time; annotations only need it here.
TYPE_CHECKING = False
if TYPE_CHECKING:
    from typing import IO

__all__ = ["PART_SUFFIX", "atomic_open", "atomic_path", "check_folder", "output_folder", "write_bytes", "write_text"]

#: Suffix of the temporary files; none is left behind by a failed write.
PART_SUFFIX = ".part"


def _temporary(target: Path) -> Path:
    """Create an empty, uniquely named temporary file beside ``target`` and return its path.

    Made with ``O_EXCL`` (no two writers get the same name) and mode 0o666 less the
    umask, so the final file has the permissions a plain ``open`` would give it.
    """
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    for _ in range(100):
        tmp = target.with_name(f".{target.name}.{os.getpid()}-{os.urandom(4).hex()}{PART_SUFFIX}")
        try:
            fd = os.open(tmp, flags, 0o666)
        except FileExistsError:
            continue
        os.close(fd)
        return tmp
    raise FileExistsError(f"no free temporary name beside {target}")


def _fsync(path: Path):
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_BINARY", 0))
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, fsync: bool = False) -> Iterator[Path]:
    """A temporary path to write ``path``'s content to; it replaces ``path`` on success.

    For writers that take a file name (``savefig``, ``to_netcdf``)::

        with atomic_path("fig.png") as tmp:
            fig.savefig(tmp, format="png")

    On any exception in the block (``KeyboardInterrupt`` and ``OSError`` included) the
    temporary file is removed and the exception re-raised; ``path`` is left untouched.
    ``fsync=True`` forces the data to the disk before the rename.
    """
    target = Path(path)
    tmp = _temporary(target)
    try:
        yield tmp
        if fsync:
            _fsync(tmp)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


@contextlib.contextmanager
def atomic_open(
    path: str | os.PathLike, mode: str = "w", *, encoding: str | None = "utf-8", newline: str | None = "\n", fsync=False
) -> Iterator[IO]:
    """``open(path, mode)`` for writing, atomically (see :func:`atomic_path`).

    Text mode writes UTF-8 with ``\\n`` line ends by default, on every platform, so
    that the same content gives the same bytes.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_open writes a new file: mode 'w' or 'wb', got {mode!r}")
    text = {"encoding": encoding, "newline": newline} if mode == "w" else {}
    with atomic_path(path, fsync=fsync) as tmp, open(tmp, mode, **text) as fh:
        yield fh


def write_text(path: str | os.PathLike, text: str, *, encoding: str = "utf-8", fsync: bool = False) -> Path:
    """Write ``text`` to ``path`` atomically (``\\n`` line ends); returns the path."""
    with atomic_open(path, "w", encoding=encoding, newline="\n", fsync=fsync) as fh:
        fh.write(text)
    return Path(path)


def write_bytes(path: str | os.PathLike, data: bytes, *, fsync: bool = False) -> Path:
    """Write ``data`` to ``path`` atomically; returns the path."""
    with atomic_open(path, "wb", fsync=fsync) as fh:
        fh.write(data)
    return Path(path)


# ---------------------------------------------------------------------------- folders


def check_folder(path: str | os.PathLike, key: str = "--out") -> Path:
    """``path`` as an output folder's path, refused (a :class:`ValidationError` naming
    ``key``) if empty or if it exists and is not a folder. Creates nothing."""
    text = os.fspath(path)
    if not text.strip():
        raise ValidationError(key, f"must name a folder, got {text!r}")
    folder = Path(text)
    if folder.exists() and not folder.is_dir():
        raise ValidationError(key, f"must name a folder, got {text!r}, which is a file")
    return folder


def _probe(folder: Path, key: str):
    """Refuse ``folder`` unless a file can be created and removed in it."""
    try:
        tmp = _temporary(folder / "write-test")
    except OSError as err:
        raise ValidationError(key, f"cannot write in the output directory {str(folder)!r} ({_reason(err)})") from None
    with contextlib.suppress(OSError):
        tmp.unlink()


def _reason(err: OSError) -> str:
    return err.strerror or str(err)


def _remove_empty(created: list[Path]):
    """Remove the folders in ``created`` (deepest first) and any empty folders in them."""
    for top in reversed(created):
        if not top.is_dir():
            continue
        for sub in sorted((p for p in top.rglob("*") if p.is_dir()), key=lambda p: len(p.parts), reverse=True):
            with contextlib.suppress(OSError):
                sub.rmdir()  # only if empty: files written are never removed
        with contextlib.suppress(OSError):
            top.rmdir()


@contextlib.contextmanager
def output_folder(path: str | os.PathLike, key: str = "--out") -> Iterator[Path]:
    """The output folder ``path``, created with its parents if missing and checked writable.

    Refused with a :class:`ValidationError` naming ``key`` when it cannot be a folder,
    cannot be created, or a file cannot be created in it; nothing is left behind then.
    If the block fails (any exception, Ctrl-C included) and the folder was made here,
    the folders made here are removed again when nothing was written into them; complete
    files already written are kept.
    """
    folder = check_folder(path, key)
    created: list[Path] = []
    try:
        for parent in (*reversed(folder.parents), folder):
            if parent.is_dir():
                continue
            try:
                parent.mkdir()
            except FileExistsError:
                if not parent.is_dir():  # a file in the way; else made by another process just now
                    raise ValidationError(
                        key, f"cannot create the output directory {str(folder)!r}: {str(parent)!r} is a file"
                    ) from None
            except OSError as err:
                reason = _reason(err)
                raise ValidationError(key, f"cannot create the output directory {str(folder)!r} ({reason})") from None
            else:
                created.append(parent)
        _probe(folder, key)
        yield folder
    except BaseException:
        _remove_empty(created)
        raise


@contextlib.contextmanager
def staged_files(folder: Path) -> Iterator[Path]:
    """A hidden staging folder inside ``folder``: files written there are moved into
    ``folder`` (each with ``os.replace``) when the block succeeds, and all removed if it
    fails, so that a command's set of files appears whole or not at all."""
    import shutil
    import tempfile

    stage = Path(tempfile.mkdtemp(prefix=".staging-", dir=folder))
    try:
        yield stage
        for item in sorted(stage.iterdir()):
            os.replace(item, folder / item.name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
