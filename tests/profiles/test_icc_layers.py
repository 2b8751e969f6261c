"""The ICC writer's layers import downwards only: no tag-type module imports the build layer.

Two checks: no import statement anywhere in a tag-layer module (a deferred
import inside a function too) names the build layer or the package that
re-exports it; and each module imported in a fresh interpreter, with the
``profiles.icc`` package registered but its ``__init__`` not run, leaves
``profiles.icc.build`` out of ``sys.modules``.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

#: Everything below :mod:`profiles.icc.build`, lowest first.
TAG_LAYER_MODULES = (
    "profiles.icc.binary",
    "profiles.icc.curves",
    "profiles.icc.clut",
    "profiles.icc.lut",
    "profiles.icc.text_types",
    "profiles.icc.types",
    "profiles.icc.tags",
    "profiles.icc.header",
    "profiles.icc.profile",
)

_PROBE = """
import importlib, importlib.util, sys
spec = importlib.util.find_spec("profiles.icc")
sys.modules["profiles.icc"] = importlib.util.module_from_spec(spec)
importlib.import_module(sys.argv[1])
print(" ".join(sorted(name for name in sys.modules if name.startswith("profiles.icc."))))
"""


def _imported_names(tree: ast.Module) -> set[str]:
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module is not None:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


@pytest.mark.parametrize("module", TAG_LAYER_MODULES)
def test_tag_layer_source_names_no_build_import(module):
    path = ROOT.joinpath(*module.split(".")).with_suffix(".py")
    names = _imported_names(ast.parse(path.read_text(encoding="utf-8")))
    assert "profiles.icc.build" not in names, f"{module} imports profiles.icc.build"
    assert "profiles.icc" not in names, f"{module} imports the profiles.icc package (re-exports)"


@pytest.mark.parametrize("module", TAG_LAYER_MODULES)
def test_tag_layer_import_leaves_build_out(module):
    result = subprocess.run(
        [sys.executable, "-c", _PROBE, module],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    )
    imported = set(result.stdout.split())
    assert module in imported
    assert "profiles.icc.build" not in imported, f"{module} imports the build layer"


def test_package_reexports_both_builders():
    import profiles.icc
    from profiles.icc.build import build_display_profile, build_lut_display_profile

    assert profiles.icc.build_display_profile is build_display_profile
    assert profiles.icc.build_lut_display_profile is build_lut_display_profile
