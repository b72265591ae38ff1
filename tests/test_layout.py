"""Import direction (DESIGN section 1): systems/ and diagrams/ never import torch (nor training),
and the numpy runtime of snmode_drake leaves torch out of sys.modules."""

import ast
import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FORBIDDEN = {"torch", "training"}


def imported_top_level_modules(source: str) -> set[str]:
    """Top-level names of every module that ``source`` imports, statically.

    Covers ``import a.b``, ``from a.b import c`` (absolute only) and calls
    ``importlib.import_module("a.b")`` / ``__import__("a.b")`` with a literal name.
    """
    found: set[str] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.add(node.module.split(".")[0])
        elif isinstance(node, ast.Call) and node.args:
            func = node.func
            name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
            arg = node.args[0]
            if (
                name in {"import_module", "__import__"}
                and isinstance(arg, ast.Constant)
                and isinstance(arg.value, str)
            ):
                found.add(arg.value.split(".")[0])
    return found


def test_checker_sees_every_import_form():
    src = (
        "import os, torch.nn as nn\n"
        "from training.stages import fit\n"
        "from . import sibling\n"
        "def f():\n"
        "    import importlib\n"
        "    importlib.import_module('torch')\n"
        "    __import__('numpy')\n"
    )
    assert imported_top_level_modules(src) == {"os", "torch", "training", "importlib", "numpy"}


def _py_files(*packages: str) -> list[Path]:
    return sorted(p for pkg in packages for p in (ROOT / pkg).rglob("*.py"))


def test_layout_packages_exist():
    for pkg in ("snmode_drake", "systems", "diagrams", "training"):
        assert (ROOT / pkg / "__init__.py").is_file(), pkg


@pytest.mark.parametrize(
    "path", _py_files("systems", "diagrams"), ids=lambda p: str(p.relative_to(ROOT))
)
def test_systems_and_diagrams_never_import_torch(path):
    bad = imported_top_level_modules(path.read_text(encoding="utf-8")) & FORBIDDEN
    assert not bad, f"{path.relative_to(ROOT)} imports {sorted(bad)}"


def test_runtime_import_leaves_torch_out():
    modules = ["snmode_drake", "snmode_drake.manifolds", "snmode_drake.solvers"]
    modules += ["snmode_drake.scripting", "snmode_drake.cli"]  # what every script imports
    missing = [m for m in modules if importlib.util.find_spec(m) is None]
    if missing:
        pytest.skip(f"not written yet: {missing}")
    code = f"import sys; import {', '.join(modules)}; print('torch' in sys.modules)"
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "False", "importing the runtime or the CLI pulled in torch"


#: modules a dependency imports when they are installed (numba: ``coverage``), which
#: `importlib.util.find_spec` cannot see where they are not
OPTIONAL_IMPORTS = {"coverage", "tqdm", "yaml", "matplotlib", "pandas", "scipy", "IPython"}


def test_script_folders_shadow_no_installed_module():
    """``python experiments/lasa.py`` puts ``experiments/`` first on ``sys.path``, so a file
    there named like an installed module replaces it for every import in that process (an
    ``experiments/coverage.py`` once broke numba's ``import coverage`` mid-run)."""
    import importlib.util

    clashes = []
    for folder in ("experiments", "benchmarks"):
        for f in sorted((ROOT / folder).glob("*.py")):
            if f.stem == "__init__":
                continue
            if f.stem in OPTIONAL_IMPORTS:
                clashes.append(f"{folder}/{f.name} (a dependency imports {f.stem} if present)")
                continue
            spec = importlib.util.find_spec(f.stem)
            if spec is not None and Path(spec.origin or "").resolve() != f.resolve():
                clashes.append(f"{folder}/{f.name} ({spec.origin})")
    assert not clashes, f"rename these, they shadow installed modules: {clashes}"
