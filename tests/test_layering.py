"""The code's layering and size rules (docs/ARCHITECTURE.md), read from the sources themselves.

- ``vehicles/`` and ``sim_bridge/`` never import ``mission`` (dependencies point one way);
- no module imports a ``_private`` name from another package's module;
- no file in ``mission/``, ``vehicles/``, ``sim_bridge/`` over 450 lines and no function over 80,
  except those in :data:`LONG_FILES` and :data:`LONG_FUNCTIONS`, each with its reason.

Imports are read with :mod:`ast`, so one inside a function counts as much as one at the top.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("mission", "vehicles", "sim_bridge")
MAX_FILE_LINES = 450
MAX_FUNCTION_LINES = 80

# path -> why it may be longer than MAX_FILE_LINES
LONG_FILES = {
    "mission/bus/session.py": "not split yet: the bus session grew the signed presence claims and the event key "
    "this round; its presence tracking is the part to move out",
    "mission/agent/startup.py": "not split yet (458 lines): the start-up's steps, grown by the free-space check "
    "and the GUIDED target",
}
# (path, qualified function name) -> why it may be longer than MAX_FUNCTION_LINES
LONG_FUNCTIONS = {
    ("vehicles/endpoint/core.py", "VehicleEndpoint.__init__"): "not split yet: the endpoint's state, set up in "
    "one place so every module of vehicles/endpoint/ finds it",
    ("mission/cli/swarm.py", "add_parser"): "not split yet: `mission swarm`'s flags, one add_argument each",
    ("mission/cli/swarm.py", "run"): "not split yet: `mission swarm`'s checks, start and summary",
    ("mission/preflight/gather.py", "gather_vehicle"): "not split yet: one aircraft's go/no-go facts, read in turn",
    ("mission/sim/numba_engine.py", "_integrate_tile"): "a numba kernel: one compiled loop over a tile of "
    "scenarios; calls out of it would cost a frame per vehicle per step",
    ("mission/sim/numba_wind.py", "_wind_tile"): "a numba kernel: the wind engine's compiled loop over a tile, "
    "for the same reason as _integrate_tile",
    ("mission/sim/lanes_wind.py", "_wind_tile"): "a numba kernel: the lanes engine's loop over a tile in wind, "
    "for the same reason as _integrate_tile",
    ("sim_bridge/tick.py", "FusedTick.__call__"): "the fused inner loops, one call per physics step: inline for "
    "speed, pinned to autopilot_step by tests/sim_bridge/test_tick.py",
    ("sim_bridge/backend.py", "JSBSimBackend.__init__"): "not split yet: the JSBSim model's initial conditions, "
    "trim and loops, set up in order",
}


@dataclass(frozen=True)
class Source:
    path: str  # relative to the repository, with "/"
    module: str  # dotted module name
    package: str  # the package the module is in (itself for an __init__)
    tree: ast.Module
    lines: int


@cache
def sources() -> tuple[Source, ...]:
    out = []
    for top in PACKAGES:
        for file in sorted((ROOT / top).rglob("*.py")):
            parts = list(file.relative_to(ROOT).with_suffix("").parts)
            is_package = parts[-1] == "__init__"
            if is_package:
                parts.pop()
            module = ".".join(parts)
            text = file.read_text(encoding="utf-8")
            out.append(
                Source(
                    file.relative_to(ROOT).as_posix(),
                    module,
                    module if is_package else module.rpartition(".")[0],
                    ast.parse(text, filename=str(file)),
                    len(text.splitlines()),
                )
            )
    return tuple(out)


def imports(src: Source):
    """(line, module imported from, names) for every import in ``src``, relative ones resolved."""
    for node in ast.walk(src.tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name, ()
        elif isinstance(node, ast.ImportFrom):
            module = node.module or ""
            if node.level:
                base = src.package.split(".")[: len(src.package.split(".")) - (node.level - 1)]
                module = ".".join([*base, *([module] if module else [])])
            yield node.lineno, module, tuple(alias.name for alias in node.names)


def package_of(module: str) -> str:
    """The package ``module`` is in: itself when it is a package (a folder with __init__.py)."""
    if (ROOT / module.replace(".", "/") / "__init__.py").is_file():
        return module
    return module.rpartition(".")[0]


def is_private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def functions(tree: ast.AST, prefix: str = ""):
    """(qualified name, length in lines) of every function and method, nested ones too."""
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            name = f"{prefix}{node.name}"
            yield name, node.end_lineno - node.lineno + 1
            yield from functions(node, f"{name}.")
        elif isinstance(node, ast.ClassDef):
            yield from functions(node, f"{prefix}{node.name}.")


def test_the_three_packages_are_read():
    found = {s.module.split(".")[0] for s in sources()}
    assert found == set(PACKAGES)
    assert len(sources()) > 100


def mission_imports(srcs, top: str) -> list[str]:
    return [
        f"{s.path}:{line} imports {module}"
        for s in srcs
        if s.module.split(".")[0] == top
        for line, module, _ in imports(s)
        if module == "mission" or module.startswith("mission.")
    ]


def private_imports(srcs) -> list[str]:
    bad = []
    for s in srcs:
        for line, module, names in imports(s):
            private = [n for n in names if is_private(n)]
            if private and package_of(module) != s.package:
                bad.append(f"{s.path}:{line} imports {', '.join(private)} from {module}")
    return bad


def long_files(srcs, allowed) -> list[str]:
    return [f"{s.path}: {s.lines} lines" for s in srcs if s.lines > MAX_FILE_LINES and s.path not in allowed]


def long_functions(srcs, allowed) -> list[str]:
    return [
        f"{s.path}: {name} is {length} lines"
        for s in srcs
        for name, length in functions(s.tree)
        if length > MAX_FUNCTION_LINES and (s.path, name) not in allowed
    ]


@pytest.mark.parametrize("top", ["vehicles", "sim_bridge"])
def test_the_vehicle_side_never_imports_mission(top):
    bad = mission_imports(sources(), top)
    assert not bad, "vehicles/ and sim_bridge/ must not depend on mission/:\n" + "\n".join(bad)


def test_no_module_imports_a_private_name_from_another_package():
    bad = private_imports(sources())
    assert not bad, "make the name public where it belongs, or import it from its own package:\n" + "\n".join(bad)


def test_no_file_is_over_450_lines_unless_allowed():
    bad = long_files(sources(), LONG_FILES)
    assert not bad, f"files over {MAX_FILE_LINES} lines (split them, or allow one with its reason):\n" + "\n".join(bad)


def test_no_function_is_over_80_lines_unless_allowed():
    bad = long_functions(sources(), LONG_FUNCTIONS)
    assert not bad, f"functions over {MAX_FUNCTION_LINES} lines:\n" + "\n".join(bad)


def test_every_exception_says_why():
    for where, why in [*LONG_FILES.items(), *LONG_FUNCTIONS.items()]:
        assert why.strip(), where


def test_the_rules_see_what_they_forbid():
    """Each check finds its offence in a made-up module: a private name from another package
    (a sibling module's is fine), an import of mission on the vehicle side, a long file and a
    long method."""
    text = (
        "from mission.report.summary import _smooth\nfrom ._near import _helper\n"
        "def f():\n" + "    pass\n" * 90 + "class C:\n    def g(self):\n        from mission import sim\n"
    )
    made_up = Source("vehicles/x/y.py", "vehicles.x.y", "vehicles.x", ast.parse(text), 500)
    assert private_imports([made_up]) == ["vehicles/x/y.py:1 imports _smooth from mission.report.summary"]
    assert mission_imports([made_up], "vehicles") == [
        "vehicles/x/y.py:1 imports mission.report.summary",
        "vehicles/x/y.py:96 imports mission",
    ]
    assert long_files([made_up], {}) == ["vehicles/x/y.py: 500 lines"]
    assert long_files([made_up], {"vehicles/x/y.py": "why"}) == []
    assert long_functions([made_up], {}) == ["vehicles/x/y.py: f is 91 lines"]
    assert dict(functions(made_up.tree)) == {"f": 91, "C.g": 2}
