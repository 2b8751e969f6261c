"""The house rules of the layout: small modules, short functions, one-way imports.

No module of calib/, drivers/ or profiles/ is over :data:`MAX_MODULE_LINES` lines, no
function (counted from its ``def`` to its last line, docstring included) over
:data:`MAX_FUNCTION_LINES` except the declarative lists in :data:`LONG_FUNCTIONS_ALLOWED`,
and drivers/ and profiles/ never import calib (architecture.md: dependency direction).
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("calib", "drivers", "profiles")
MAX_MODULE_LINES = 500
MAX_FUNCTION_LINES = 80

#: ``"module:qualified name"`` -> why it may be longer: declarative lists only.
LONG_FUNCTIONS_ALLOWED: dict[str, str] = {
    "calib.commands.options:_device_decorators": (
        "the click options of the device group, one declaration per option"
    ),
}


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules(*packages: str) -> list[Path]:
    return [path for package in packages for path in sorted((ROOT / package).rglob("*.py"))]


def parse(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


def functions(node: ast.AST, prefix: str = "") -> Iterator[tuple[str, int]]:
    """Yield ``(qualified name, lines from def to end)`` of every function under ``node``."""
    for child in ast.iter_child_nodes(node):
        if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
            assert child.end_lineno is not None
            yield prefix + child.name, child.end_lineno - child.lineno + 1
            yield from functions(child, f"{prefix}{child.name}.")
        elif isinstance(child, ast.ClassDef):
            yield from functions(child, f"{prefix}{child.name}.")
        else:
            yield from functions(child, prefix)


def imported_modules(tree: ast.Module) -> Iterator[str]:
    """Yield every module an import statement anywhere in ``tree`` names (absolute imports)."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            yield node.module


def ids(paths: list[Path]) -> list[str]:
    return [module_name(path) for path in paths]


ALL_MODULES = modules(*PACKAGES)


@pytest.mark.parametrize("path", ALL_MODULES, ids=ids(ALL_MODULES))
def test_module_is_small(path: Path) -> None:
    lines = len(path.read_text(encoding="utf-8").splitlines())
    assert lines <= MAX_MODULE_LINES, f"{module_name(path)} has {lines} lines"


@pytest.mark.parametrize("path", ALL_MODULES, ids=ids(ALL_MODULES))
def test_functions_are_short(path: Path) -> None:
    module = module_name(path)
    long = [
        f"{name} ({lines} lines)"
        for name, lines in functions(parse(path))
        if lines > MAX_FUNCTION_LINES and f"{module}:{name}" not in LONG_FUNCTIONS_ALLOWED
    ]
    assert not long, f"{module}: functions over {MAX_FUNCTION_LINES} lines: {', '.join(long)}"


def test_allowed_long_functions_exist() -> None:
    found = {
        f"{module_name(path)}:{name}" for path in ALL_MODULES for name, _ in functions(parse(path))
    }
    assert set(LONG_FUNCTIONS_ALLOWED) <= found, "an allowed long function is gone: drop it"


LOWER_MODULES = modules("drivers", "profiles")


@pytest.mark.parametrize("path", LOWER_MODULES, ids=ids(LOWER_MODULES))
def test_drivers_and_profiles_do_not_import_calib(path: Path) -> None:
    names = sorted(
        name for name in imported_modules(parse(path)) if name.partition(".")[0] == "calib"
    )
    assert not names, f"{module_name(path)} imports {', '.join(names)}"


def test_the_import_check_sees_deferred_imports() -> None:
    tree = ast.parse("def f():\n    from calib.model import fit_display_model\n")
    assert list(imported_modules(tree)) == ["calib.model"]
