"""The marked positions as the station's scene file defines them (no Drake).

``diagrams/_station.yaml`` is the one source: the symbolic study tasks, planning's
problems and the station all read the positions from it.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import yaml

from iropro_drake.paths import DIAGRAMS_DIR
from iropro_drake.vocabulary import position_landmark

STATION_FILE = DIAGRAMS_DIR / "_station.yaml"


@dataclass(frozen=True)
class MarkedPosition:
    name: str  # as the scene calls it: A, B, C, M
    landmark: str  # as perception and PDDL call it: posa ...
    xy: tuple[float, float]


class _TagIgnoringLoader(yaml.SafeLoader):
    """Reads Drake's typed YAML (``!Rpy``, ``!FocalLength`` ...) as plain data."""


def _untagged(loader, _suffix, node):
    if isinstance(node, yaml.MappingNode):
        return loader.construct_mapping(node, deep=True)
    if isinstance(node, yaml.SequenceNode):
        return loader.construct_sequence(node, deep=True)
    return loader.construct_scalar(node)


_TagIgnoringLoader.add_multi_constructor("!", _untagged)


def load_plain_yaml(path):
    """A Drake scenario file as plain data (its ``!Tags`` read as plain maps and lists)."""
    return yaml.load(path.read_text(), Loader=_TagIgnoringLoader)


@cache
def marked_positions() -> tuple[MarkedPosition, ...]:
    document = load_plain_yaml(STATION_FILE)
    return tuple(
        MarkedPosition(p["name"], position_landmark(p["name"]), tuple(p["xy"]))
        for p in document["positions"]
    )


def position_names() -> tuple[str, ...]:
    """Landmark names of the marked positions (posa posb posc posm)."""
    return tuple(p.landmark for p in marked_positions())
