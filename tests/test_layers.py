"""The layers of docs/architecture.md, read from the source's imports: scene imports nothing of Copper's other
packages, sdf (the numpy twin) nothing but scene, so that neither knows of the GPU or the GUI; gpu nothing but
those two (not the GUI, the mesher or the benchmark)."""

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
ALLOWED = {"scene": {"scene"}, "sdf": {"scene", "sdf"}, "gpu": {"scene", "sdf", "gpu"}}


def copper_imports(source: str, package: list[str]) -> set[str]:
    """The copper packages (the second name: scene, gpu, ...) that ``source``, a module of ``package``
    (["copper", "sdf"]), imports, relative imports resolved."""
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names = [a.name.split(".") for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            names = ([base + node.module.split(".")] if node.module else
                     [base + [a.name] for a in node.names])  # from .. import x: x is a module there
        else:
            continue
        found |= {n[1] for n in names if len(n) > 1 and n[0] == "copper"}
    return found


def test_scene_sdf_and_gpu_import_no_layer_above():
    bad = []
    for layer, allowed in ALLOWED.items():
        for path in sorted((SRC / "copper" / layer).rglob("*.py")):
            package = list(path.relative_to(SRC).parts[:-1])
            bad += [f"{path.relative_to(SRC)} imports copper.{p}"
                    for p in copper_imports(path.read_text(), package) - allowed]
    assert not bad, bad


def test_relative_and_lazy_imports_are_seen():
    source = "from . import bounds\ndef f():\n    from ..gpu import mesh_build\n    import copper.app.panels\n"
    assert copper_imports(source, ["copper", "sdf"]) == {"sdf", "gpu", "app"}
    assert copper_imports("from .. import meshing\n", ["copper", "sdf"]) == {"meshing"}
