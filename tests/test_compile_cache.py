"""The on-disk cache of compiled kernels: never stale, shared between processes, optional.

The subprocess tests run a copy of the package (PYTHONPATH = the copy) with their own
NUMBA_CACHE_DIR. They share one module fixture that compiles two copies at once, the
package as it is and one with an edited muscle kernel (together ~35 s on two cores); every
later run loads from that cache.
"""

import dataclasses
import os
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numba
import pytest

import antagonist as ag
from antagonist._jit import KEEP_FOLDERS, CompileCacheWarning, cache_root, package_digest, source_digest, usable_folder

PACKAGE = Path(ag.__file__).parent
MUSCLE = Path("model", "muscle.py")
# The active force-length curve and its slope, 1 - x² -> 1 - 0.9 x²: used by the stiffness
# kernel of model/joint.py and the stepping loop of engine/fixed_step.py, other files than
# the one edited, which numba's own cache does not look at.
EDITS = {"return 1.0 - x * x": "return 1.0 - 0.9 * x * x", "return -2.0 * delta_l": "return -1.8 * delta_l"}
SCRIPT = textwrap.dedent("""
    import sys
    import antagonist as ag
    print(ag.__file__)
    print(repr(float(ag.joint_stiffness(ag.preset("paper"), 0.3, 0.0, 0.5, 0.5))))
    if len(sys.argv) > 1:
        print(repr(float(ag.simulate(ag.load_scenario(sys.argv[1])).alpha[-1])))
""")
WARNING_LINE = re.compile(
    r".*_jit\.py:0: CompileCacheWarning: cannot write compiled code to (\S+) \(.*\); compiling in memory"
)


@dataclasses.dataclass
class Run:
    numbers: tuple  # repr of the stiffness [, of the final angle]
    cache_log: list  # NUMBA_DEBUG_CACHE lines
    stderr: str

    def saved(self):
        return [line for line in self.cache_log if "saved" in line]

    def data(self, verb):
        """The compiled-code files this run has ``verb`` ("saved", "loaded")."""
        return {line.split("'")[1] for line in self.cache_log if f"data {verb}" in line}


def copy_package(dest):
    """A copy of the package at ``dest/antagonist``, without compiled files."""
    shutil.copytree(PACKAGE, dest / "antagonist", ignore=shutil.ignore_patterns("__pycache__"))
    return dest / "antagonist"


def start(pkg, cache_dir, *, simulate=True, **env):
    """Run SCRIPT on the copy ``pkg`` in a fresh interpreter; ``cache_dir`` None: unset."""
    environ = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    environ.update(PYTHONPATH=str(pkg.parent), PYTHONDONTWRITEBYTECODE="1", NUMBA_DEBUG_CACHE="1", **env)
    if cache_dir is not None:
        environ["NUMBA_CACHE_DIR"] = str(cache_dir)
    args = [sys.executable, "-c", SCRIPT]
    if simulate:
        args.append(str(pkg / "scenarios" / "fig3-high.toml"))
    return subprocess.Popen(args, env=environ, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True), pkg


def finish(started):
    proc, pkg = started
    out, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    lines = out.splitlines()
    printed = [line for line in lines if not line.startswith("[cache]")]
    assert Path(printed[0]).parent == pkg  # the copy was imported, not the installed package
    return Run(tuple(printed[1:]), [line for line in lines if line.startswith("[cache]")], err)


def edit(text):
    for old, new in EDITS.items():
        assert text.count(old) == 1
        text = text.replace(old, new)
    return text


def in_process_stiffness():
    return repr(float(ag.joint_stiffness(ag.preset("paper"), 0.3, 0.0, 0.5, 0.5)))


@dataclasses.dataclass
class Warm:
    cache: Path  # the NUMBA_CACHE_DIR of both copies
    pkg: Path  # the package as it is
    edited_pkg: Path  # with the force-length curve edited
    original: Run
    edited: Run


@pytest.fixture(scope="module")
def warm(tmp_path_factory):
    base = tmp_path_factory.mktemp("compile-cache")
    pkg, edited_pkg = copy_package(base / "a"), copy_package(base / "b")
    (edited_pkg / MUSCLE).write_text(edit((edited_pkg / MUSCLE).read_text()))
    cache = base / "numba"
    runs = [start(pkg, cache), start(edited_pkg, cache)]  # compile both at once
    original, edited = (finish(r) for r in runs)
    for run in (original, edited):
        assert run.saved()
        assert run.stderr == ""
    return Warm(cache, pkg, edited_pkg, original, edited)


def test_an_edited_low_level_kernel_reaches_its_cached_callers(warm):
    # Same copy, same cache dir, so numba's own cache would serve the old code here.
    muscle = warm.pkg / MUSCLE
    text = muscle.read_text()
    muscle.write_text(edit(text))
    try:
        edited = finish(start(warm.pkg, warm.cache))
    finally:
        muscle.write_text(text)
    reverted = finish(start(warm.pkg, warm.cache))

    (k0, alpha0), (k1, alpha1) = warm.original.numbers, edited.numbers
    assert k1 != k0  # model/joint.py's stiffness kernel
    assert alpha1 != alpha0  # engine/fixed_step.py's loop
    # The same sources as the edited copy: its compiled code, loaded, and the same bits.
    assert edited.numbers == warm.edited.numbers
    assert edited.data("loaded") <= warm.edited.data("saved")
    assert edited.saved() == []
    # Undoing the edit finds the first compiled code again.
    assert reverted.numbers == warm.original.numbers
    assert reverted.saved() == []


def test_a_second_process_compiles_nothing(warm):
    again = finish(start(warm.pkg, warm.cache))
    assert again.numbers == warm.original.numbers
    # The entry points come from the cache (with the kernels they call linked in: those
    # are not loaded separately), and nothing is compiled or saved.
    loaded = again.data("loaded")
    assert loaded <= warm.original.data("saved")
    assert {Path(f).name.split("-")[0] for f in loaded} >= {"joint._evaluate", "fixed_step.run_fixed_step_kernel"}
    assert again.saved() == []
    assert again.stderr == ""


def test_numba_cache_dir_is_the_root_of_the_per_hash_folders(warm):
    digest = source_digest(warm.pkg)
    assert digest == package_digest()  # same text, another place: same digest
    edited_digest = source_digest(warm.edited_pkg)
    assert edited_digest != digest
    assert sorted(p.name for p in warm.cache.iterdir()) == sorted([digest[:16], edited_digest[:16]])
    for folder in (warm.cache / digest[:16], warm.cache / edited_digest[:16]):
        assert (folder / "CACHEDIR.TAG").is_file()
        assert list(folder.glob("antagonist.engine.fixed_step/*.nbi"))
        assert list(folder.glob("antagonist.model.joint/*.nbc"))
    # Nothing is written next to the sources.
    assert not list(warm.pkg.parent.rglob("*.nb[ic]"))


def unwritable_run(pkg, cache_dir, **env):
    run = finish(start(pkg, cache_dir, simulate=False, **env))
    assert run.numbers == (in_process_stiffness(),)
    assert run.saved() == []
    [line] = run.stderr.splitlines()  # one warning, on one line
    return Path(WARNING_LINE.match(line).group(1))


def test_an_unwritable_cache_dir_compiles_in_memory_with_one_warning(tmp_path):
    pkg = copy_package(tmp_path)
    blocker = tmp_path / "afile"  # a file: no folder can be made below it, even by root
    blocker.write_text("")
    folder = unwritable_run(pkg, blocker / "cache")
    assert folder.parent == blocker / "cache"


def test_a_read_only_install_without_a_cache_dir_runs_with_one_warning(tmp_path):
    # No __pycache__ can be made next to the sources (a file holds each name) and the user
    # cache folder is below a file: numba's own cache has "no locator available" here.
    pkg = copy_package(tmp_path)
    for folder in [pkg, *(p for p in pkg.rglob("*") if p.is_dir())]:
        (folder / "__pycache__").write_text("")
    blocker = tmp_path / "afile"
    blocker.write_text("")
    folder = unwritable_run(pkg, None, HOME=str(blocker), XDG_CACHE_HOME=str(blocker / "cache"))
    assert folder.parent == blocker / "cache" / "antagonist" / "numba"


# ----------------------------------------------------------------------------- in-process


def test_the_digest_follows_the_text_of_the_python_files_only(tmp_path):
    root = tmp_path / "pkg"
    (root / "sub").mkdir(parents=True)
    (root / "a.py").write_text("x = 1\n")
    (root / "sub" / "b.py").write_text("y = 2\n")
    (root / "data.toml").write_text("z = 3\n")
    d0 = source_digest(root)
    moved = tmp_path / "elsewhere"
    shutil.copytree(root, moved)
    assert source_digest(moved) == d0

    (root / "sub" / "b.py").write_text("y = 3\n")
    assert source_digest(root) != d0
    (root / "sub" / "b.py").write_text("y = 2\n")
    assert source_digest(root) == d0

    (root / "data.toml").write_text("z = 4\n")
    (root / "__pycache__").mkdir()
    (root / "__pycache__" / "c.py").write_text("")
    assert source_digest(root) == d0

    assert source_digest(root, version="0.0.0") != d0
    (root / "a.py").rename(root / "c.py")
    assert source_digest(root) != d0


def test_cache_root_is_numba_cache_dir_else_the_user_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    assert cache_root() == tmp_path / "mine"
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    monkeypatch.setattr(numba.config, "CACHE_DIR", "")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    if sys.platform.startswith("linux"):
        assert cache_root() == tmp_path / "xdg" / "antagonist" / "numba"


def test_an_unwritable_folder_gives_none_and_a_warning(tmp_path):
    (tmp_path / "afile").write_text("")
    with pytest.warns(CompileCacheWarning, match="compiling in memory"):
        assert usable_folder(tmp_path / "afile" / "cache", "0" * 64) is None


def test_a_new_folder_prunes_all_but_the_most_recently_used(tmp_path):
    tagged = []
    for i in range(KEEP_FOLDERS + 3):
        folder = tmp_path / f"{i:016x}"
        folder.mkdir()
        (folder / "CACHEDIR.TAG").write_text("")
        os.utime(folder, (1e9 + i, 1e9 + i))
        tagged.append(folder)
    untagged, other = tmp_path / ("e" * 16), tmp_path / "model_0123"
    for folder in (untagged, other):
        folder.mkdir()
        os.utime(folder, (1.0, 1.0))

    oldest = tagged[0]
    assert usable_folder(tmp_path, oldest.name + "0" * 48) == oldest  # reused: renewed, no pruning
    assert all(f.is_dir() for f in tagged)

    new = usable_folder(tmp_path, "f" * 64)
    assert new == tmp_path / ("f" * 16)
    assert (new / "CACHEDIR.TAG").is_file()
    kept = [oldest, *tagged[-(KEEP_FOLDERS - 2) :]]  # the renewed one and the newest
    assert sorted(p for p in tmp_path.iterdir()) == sorted([*kept, new, untagged, other])
