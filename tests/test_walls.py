"""The walls between the layers: planning and the perception math are plain Python.

Importing ``iropro_drake.planning`` (every submodule) or perception's math modules must
load neither Drake nor the web stack, so they stay fast to import, testable alone and
usable from a GUI process or a plain script. Checked in a fresh interpreter, module by
module, so a failure names the module that pulled the heavy package in.

Which layer may import which is checked twice: what a fresh ``import
iropro_drake.planning`` loads, and every import statement in each package's source
(those inside functions too): planning and perception import neither each other nor the
station; world knowledge imports no layer above it; the web reaches the robot through
the workcell, never the station.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from iropro_drake.paths import PROJECT_ROOT

FORBIDDEN = ("pydrake", "fastapi")
PACKAGES = ("iropro_drake.planning", "iropro_drake.perception.segmentation")
MODULES = (
    "iropro_drake.vocabulary",
    "iropro_drake.world",
    "iropro_drake.perception.geometry",
    "iropro_drake.knowledge",
    "iropro_drake.knowledge.blocks",
    "iropro_drake.knowledge.rules",
    "iropro_drake.perception.naming",
    "iropro_drake.perception.predicates",
    "iropro_drake.perception.pipeline",
    "iropro_drake.workcell.collateral",
)

PROBE = textwrap.dedent(
    """
    import importlib, json, pkgutil, sys

    forbidden, packages, modules = json.loads(sys.argv[1])
    names = list(modules)
    for package in packages:
        module = importlib.import_module(package)
        names.append(package)
        names += [info.name for info in pkgutil.walk_packages(module.__path__, package + ".")]
    report = {}
    for name in names:
        importlib.import_module(name)
        loaded = [f for f in forbidden if f in sys.modules]
        report[name] = loaded
        if loaded:
            break
    print(json.dumps(report))
    """
)


def imports_in_a_fresh_interpreter() -> dict[str, list[str]]:
    result = subprocess.run(
        [sys.executable, "-c", PROBE, json.dumps([FORBIDDEN, PACKAGES, MODULES])],
        cwd=PROJECT_ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def test_planning_and_the_perception_math_load_neither_drake_nor_fastapi():
    report = imports_in_a_fresh_interpreter()
    heavy = {name: loaded for name, loaded in report.items() if loaded}
    assert heavy == {}, f"these modules pull in {FORBIDDEN}: {heavy}"
    # the probe really walked the packages (a wall test that checks nothing would pass)
    assert "iropro_drake.planning.reach" in report
    assert "iropro_drake.planning.hints" in report
    assert sum(name.startswith("iropro_drake.perception.segmentation.") for name in report) >= 1
    assert set(MODULES) <= set(report)


def test_the_probe_sees_a_heavy_import():
    probe = subprocess.run(
        [sys.executable, "-c", PROBE, json.dumps([["json"], [], ["json"]])],
        cwd=PROJECT_ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert json.loads(probe.stdout) == {"json": ["json"]}


PACKAGE_DIR = PROJECT_ROOT / "iropro_drake"
LAYERS = ("camera", "perception", "planning", "station", "teaching", "workcell", "web")
# package -> the iropro_drake packages its modules must not import.
WALLS = {
    "knowledge": LAYERS,
    "planning": ("camera", "perception", "station", "teaching", "workcell", "web"),
    "perception": ("camera", "planning", "station", "teaching", "workcell", "web"),
    "station": ("camera", "perception", "planning", "teaching", "workcell", "web"),
    # The camera layer joins the station and perception; nothing above it is its business.
    "camera": ("planning", "teaching", "workcell", "web"),
    "web": ("station",),
}


def imported_modules(path: Path) -> set[str]:
    """Every module an ``import`` statement anywhere in the file names (``from a import
    b`` counts as ``a`` and ``a.b``; relative imports are resolved)."""
    package = ".".join(path.relative_to(PROJECT_ROOT).with_suffix("").parts[:-1])
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                base = f"{parent}.{base}".rstrip(".")
            names.add(base)
            names |= {f"{base}.{alias.name}" for alias in node.names}
    return names


def crossings(package: str) -> set[tuple[str, str]]:
    """(module file, forbidden module) for each import over ``package``'s walls."""
    banned = tuple(f"iropro_drake.{layer}" for layer in WALLS[package])
    found = set()
    for path in sorted((PACKAGE_DIR / package).rglob("*.py")):
        where = str(path.relative_to(PACKAGE_DIR))
        for name in imported_modules(path):
            if any(name == b or name.startswith(b + ".") for b in banned):
                found.add((where, name))
    return found


@pytest.mark.parametrize("package", sorted(WALLS))
def test_no_import_crosses_a_wall(package):
    crossing = sorted(crossings(package))
    assert crossing == [], f"{package} imports over its walls: {crossing}"


def test_the_wall_check_sees_a_crossing(tmp_path, monkeypatch):
    """A module of planning importing the station, inside a function, is found."""
    fake_root = tmp_path / "root"
    (fake_root / "iropro_drake" / "planning").mkdir(parents=True)
    (fake_root / "iropro_drake" / "planning" / "sneaky.py").write_text(
        "def f():\n    from ..station import kinematics\n    import iropro_drake.web.app\n"
    )
    monkeypatch.setattr(sys.modules[__name__], "PROJECT_ROOT", fake_root)
    monkeypatch.setattr(sys.modules[__name__], "PACKAGE_DIR", fake_root / "iropro_drake")
    assert crossings("planning") == {
        ("planning/sneaky.py", "iropro_drake.station"),
        ("planning/sneaky.py", "iropro_drake.station.kinematics"),
        ("planning/sneaky.py", "iropro_drake.web.app"),
    }


LOAD_ALL_OF_PLANNING = """
import importlib, pkgutil, sys
import iropro_drake.planning as planning
for info in pkgutil.walk_packages(planning.__path__, "iropro_drake.planning."):
    importlib.import_module(info.name)
print(" ".join(sys.modules))
"""


def test_importing_planning_loads_no_perception_and_no_station():
    """``import iropro_drake.planning`` and then every module of it, in a fresh interpreter."""
    loaded = subprocess.run(
        [sys.executable, "-c", LOAD_ALL_OF_PLANNING],
        cwd=PROJECT_ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert loaded.returncode == 0, loaded.stderr
    modules = loaded.stdout.split()
    # it loaded all of planning, and the world knowledge planning reads
    assert {"iropro_drake.planning.study", "iropro_drake.knowledge.rules"} <= set(modules)
    above = [m for m in modules if m.startswith(("iropro_drake.perception",
                                                 "iropro_drake.station"))]
    assert above == []
