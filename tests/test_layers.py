"""The package's layers: every import points downward (docs/extending.md has the table)."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "antagonist"

#: Rank of each layer; a module may import only from lower ranks or from its own package.
LAYERS = {
    "_version": 0,
    "errors": 0,
    "validation": 1,
    "keypaths": 1,
    "_jit": 1,
    "_borrow": 1,
    "outputs": 1,
    "model": 2,
    "inputs": 3,
    "control": 4,
    "scenario": 5,
    "engine": 6,
    "analysis": 7,
    "viz": 8,
    "interop": 8,
    "experiments": 9,
    "cli": 10,
    # the package's front: the public API and aliases of earlier import paths
    "__init__": 11,
    "__main__": 11,
    "batch": 11,
    "sweep": 11,
}


def _layer(parts: list[str]) -> str:
    return parts[0] if parts[0] in LAYERS else parts[0].removesuffix(".py")


def _imports():
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE).with_suffix("").parts
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):  # function-level (lazy) imports count too
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("antagonist"):
                names = [node.module]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names if a.name.startswith("antagonist")]
            else:
                continue
            for name in names:
                target = name.split(".")[1:]
                if target:
                    yield rel, target, node.lineno


def test_every_import_points_down_a_layer():
    wrong = []
    for rel, target, line in _imports():
        here, there = _layer(list(rel)), _layer(target)
        assert here in LAYERS, f"{'/'.join(rel)}: add its layer to LAYERS"
        assert there in LAYERS, f"{'/'.join(rel)} imports antagonist.{'.'.join(target)}: unknown layer"
        if here != there and LAYERS[there] >= LAYERS[here]:
            wrong.append(f"{'/'.join(rel)}.py:{line} ({here}) imports antagonist.{'.'.join(target)} ({there})")
    assert not wrong, "imports against the layering:\n" + "\n".join(wrong)


def test_no_module_is_longer_than_about_400_lines():
    sizes = {p.relative_to(PACKAGE): len(p.read_text(encoding="utf-8").splitlines()) for p in PACKAGE.rglob("*.py")}
    long = {str(p): n for p, n in sizes.items() if n > 400}
    assert not long, long
