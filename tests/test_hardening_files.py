"""Hostile scenario and sweep files: each is refused in one line naming the file or key, exit 2,
before anything is computed or written (no output folder), without a traceback or a hang."""

import os
import time

import pytest

from antagonist.cli import main
from antagonist.errors import ValidationError
from antagonist.keypaths import MAX_DEPTH, check_tree, flatten_keys, parse_path, with_changes
from antagonist.scenario.tables import MAX_FILE_BYTES, read_toml
from antagonist.scenario.toml import read_scenario_file, scenario_from_dict
from conftest import fail_if_blocked

OPEN_LOOP = "duration = 0.5\n[activation]\na1 = 0.2\na2 = 0.2\n"
SWEEP = """
[sweep]
name = "files"
base = "fig3-high"
chunk_size = 1
metrics = ["k_min_reachable"]

[set]
"activation.a2" = 0.5

[[axes]]
name = "alpha_star"
path = "activation.alpha_star"
values = [-0.4, 0.0]
"""


@pytest.fixture
def no_hang():
    """Fail (instead of hanging the suite) if a test blocks for more than 20 s."""
    with fail_if_blocked(20):
        yield


def refused(capsys, argv, fragment, out):
    """Run the command line; assert exit 2, one line on stderr holding ``fragment``, no output folder."""
    started = time.perf_counter()
    code = main([*argv, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert fragment in err, err
    assert len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err
    assert not out.exists()
    assert time.perf_counter() - started < 15
    return err


def write(tmp_path, text, name="f.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def deep(kind: str, n: int) -> str:
    """TOML text nesting ``n`` levels of ``kind``."""
    if kind == "arrays":
        return "x = " + "[" * n + "]" * n + "\n"
    if kind == "inline tables":
        return "x = " + "{ a = " * n + "1" + " }" * n + "\n"
    if kind == "table header":
        return "[" + ".".join(["a"] * n) + "]\nb = 1\n"
    if kind == "array-of-tables header":
        return "[[" + ".".join(["a"] * n) + "]]\nb = 1\n"
    if kind == "dotted key":
        return ".".join(["a"] * n) + " = 1\n"
    raise AssertionError(kind)


KINDS = ["arrays", "inline tables", "table header", "array-of-tables header", "dotted key"]


# ---------------------------------------------------------------------------- the reported defects


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("command", ["run", "sweep"])
def test_nesting_thousands_deep_is_refused_quickly(tmp_path, capsys, kind, command):
    # RecursionError tracebacks before; a dotted key of 300,000 parts exhausted the memory
    # inside tomllib and a header of as many took 80 s.
    n = 3000 if kind in ("arrays", "inline tables") else 300_000
    path = write(tmp_path, (OPEN_LOOP if command == "run" else "") + deep(kind, n))
    refused(capsys, [command, str(path)], f"{path}, line", tmp_path / "out")


def test_params_overrides_nested_500_deep(tmp_path, capsys):
    text = OPEN_LOOP + "[params.overrides]\nextensor = " + "{ a = " * 500 + "1" + " }" * 500 + "\n"
    err = refused(capsys, ["run", str(write(tmp_path, text))], "nested deeper than 32 levels", tmp_path / "out")
    assert "line 6" in err


@pytest.mark.parametrize("command", ["run", "sweep"])
def test_a_fifo_is_refused_without_blocking(tmp_path, capsys, no_hang, command):
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    refused(capsys, [command, str(fifo)], "is a FIFO, not a regular file", tmp_path / "out")


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom"])
@pytest.mark.parametrize("command", ["run", "sweep"])
def test_endless_devices_are_refused(tmp_path, capsys, no_hang, device, command):
    refused(capsys, [command, device], "is a character device, not a regular file", tmp_path / "out")
    link = tmp_path / "innocent.toml"  # a symlink is followed, then refused the same way
    link.symlink_to(device)
    refused(capsys, [command, str(link)], "is a character device", tmp_path / "out")


# ---------------------------------------------------------------------------- more bad files

BAD_FILES = [
    ("over 1 MB", "# padding\n" * (MAX_FILE_BYTES // 10 + 1), "is larger than 1,000,000 bytes, the limit"),
    ("not UTF-8", b"duration = 1.0\n# \xff\xfe\n", "not UTF-8"),
    ("an integer of 5000 digits", "duration = " + "9" * 5000 + "\n", "invalid TOML: an integer of thousands of digits"),
    ("an integer beyond 64 bits", OPEN_LOOP.replace("0.5", str(2**64)), "duration: is an integer outside the 64-bit"),
    ("a key with a newline", OPEN_LOOP + '"a\\nb" = 1\n', "has a key with a control character: 'a\\nb'"),
    ("a key of 600 characters", OPEN_LOOP + "k" * 600 + " = 1\n", "has a key longer than 500 characters"),
    ("a NUL in a key", OPEN_LOOP + '"a\\u0000" = 1\n', "has a key with a control character"),
    ("33 nested arrays", "x = " + "[" * 33 + "]" * 33 + "\n", "line 1: keys, arrays or inline tables nested deeper"),
    (
        "a header and a dotted key, 20 parts each",
        OPEN_LOOP + "[params.overrides." + ".".join(["b"] * 20) + "]\n" + ".".join(["c"] * 20) + " = 1\n",
        "params.overrides.b.b.b.b",
    ),
    ("an unterminated string of 900 kB", 'x = """' + "a" * 900_000, "invalid TOML"),
    (
        "a quoted key set twice",
        OPEN_LOOP + '[params.overrides]\n"joint.mass" = 1.0\n[params.overrides.joint]\nmass = 2.0\n',
        "params.overrides.joint.mass: is set twice",
    ),
]


@pytest.mark.parametrize(("label", "content", "fragment"), BAD_FILES, ids=[b[0] for b in BAD_FILES])
def test_bad_scenario_files(tmp_path, capsys, label, content, fragment):
    path = tmp_path / "bad.toml"
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    refused(capsys, ["run", str(path)], fragment, tmp_path / "out")


def test_a_directory_is_not_a_scenario(tmp_path, capsys):
    (tmp_path / "d.toml").mkdir()
    refused(capsys, ["run", str(tmp_path / "d.toml")], "is a directory, not a regular file", tmp_path / "out")


def test_what_only_looks_deep_is_read(tmp_path):
    # Brackets and dots inside strings and comments, floats, quoted dotted keys, a BOM and
    # 32 levels exactly are all fine.
    text = (
        "\ufeff"
        + "a = [\"[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[\", '{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{']"
        + "  # [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[\n"
        + 'b = """\n[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[\n\\"""\n"""\n'
        + "c = ["
        + ", ".join(["1.5"] * 1000)
        + "]\n"
        + '"'
        + ".".join(["q"] * 100)
        + '" = 1\n'
        + "d = "
        + "[" * 31
        + "]" * 31
        + "\n"
    )
    data = read_toml(write(tmp_path, text), "scenario")
    assert data["a"][0].startswith("[[[")
    assert len(data["c"]) == 1000
    assert ".".join(["q"] * 100) in data


def test_check_tree_and_flatten_keys_do_not_recurse():
    node = root = {}
    for _ in range(5000):
        node["a"] = {}
        node = node["a"]
    for call in (lambda: check_tree(root), lambda: flatten_keys(root), lambda: scenario_from_dict(root)):
        with pytest.raises(ValidationError, match=f"nested deeper than {MAX_DEPTH}"):
            call()
    lists = []
    for _ in range(5000):
        lists = [lists]
    with pytest.raises(ValidationError, match=r"x\[0\]\[0\]\[0\]"):
        check_tree({"x": lists})


BAD_PATHS = [
    ("a" * 501, "is longer than 500 characters"),
    (".".join(["a"] * 33), "has 33 parts; a key path has at most 32"),
    ("loads[0]." + "[0]" * 40, "is not a key path"),
    ("a\0b", "is not a key path"),
    ("loads[-1]", "is not a key path"),
]


@pytest.mark.parametrize(("path", "fragment"), BAD_PATHS, ids=["long", "parts", "indices", "nul", "negative"])
def test_bad_key_paths(path, fragment):
    with pytest.raises(ValidationError, match=fragment):
        parse_path(path)
    with pytest.raises(ValidationError):
        with_changes({}, {path: 1})


def test_unreadable_paths_in_python(tmp_path):
    with pytest.raises(ValidationError, match="cannot be read"):
        read_scenario_file(tmp_path / ("x" * 300 + ".toml"))  # a name too long for the file system
    with pytest.raises(ValidationError, match="cannot be read"):
        read_scenario_file("a\0b.toml")


# ---------------------------------------------------------------------------- sweep files and their base

BAD_BASES = [
    ("a NUL in base", 'base = "fig3-high\\u0000"', "sweep.base: must be a scenario name or path"),
    ("base of 5000 characters", 'base = "' + "x" * 5000 + '"', "sweep.base: must be a scenario name or path"),
    ("base is a directory", 'base = "."', "is a directory, not a regular file (a scenario file)"),
    ("base is /dev/zero", 'base = "/dev/zero"', "is a character device"),
    ("base of 300 characters", 'base = "' + "y" * 300 + '.toml"', "cannot be read (File name too long)"),
]


@pytest.mark.parametrize(("label", "line", "fragment"), BAD_BASES, ids=[b[0] for b in BAD_BASES])
def test_bad_sweep_bases(tmp_path, capsys, label, line, fragment):
    path = write(tmp_path, SWEEP.replace('base = "fig3-high"', line))
    refused(capsys, ["sweep", str(path)], fragment, tmp_path / "out")


def test_a_fifo_as_the_base_scenario(tmp_path, capsys, no_hang):
    os.mkfifo(tmp_path / "base.toml")
    path = write(tmp_path, SWEEP.replace('base = "fig3-high"', 'base = "base.toml"'))
    refused(capsys, ["sweep", str(path)], "is a FIFO", tmp_path / "out")


def test_set_with_a_key_set_twice(tmp_path, capsys):
    text = SWEEP.replace('"activation.a2" = 0.5', '"activation.a2" = 0.5\n[set.activation]\na2 = 0.6')
    refused(capsys, ["sweep", str(write(tmp_path, text))], "set: activation.a2: is set twice", tmp_path / "out")
