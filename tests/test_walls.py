"""The walls between the layers: planning and the perception math are plain Python.

Importing ``iropro_drake.planning`` (every submodule) or perception's math modules must
load neither Drake nor the web stack, so they stay fast to import, testable alone and
usable from a GUI process or a plain script. Checked in a fresh interpreter, module by
module, so a failure names the module that pulled the heavy package in.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

from iropro_drake.paths import PROJECT_ROOT

FORBIDDEN = ("pydrake", "fastapi")
PACKAGES = ("iropro_drake.planning", "iropro_drake.perception.segmentation")
MODULES = (
    "iropro_drake.vocabulary",
    "iropro_drake.world",
    "iropro_drake.perception.geometry",
    "iropro_drake.knowledge.rules",
    "iropro_drake.perception.naming",
    "iropro_drake.perception.predicates",
    "iropro_drake.perception.pipeline",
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
