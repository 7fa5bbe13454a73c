"""The perceived landmarks drawn in Meshcat: a translucent box each, coloured by type as
the page's legend (Meshcat cannot draw text: the page's map names them)."""

from __future__ import annotations

from collections.abc import Mapping

from pydrake.geometry import Box, Meshcat, Rgba
from pydrake.math import RigidTransform

from iropro_drake.world import WorldState

PATH = "/iropro/landmarks"
UNKNOWN_COLOUR = "#757575"
PADDING_M = 0.01  # the box a little larger than the landmark, so both show


class LandmarkView:
    """Draws the landmarks of a world in ``meshcat`` (nothing without one); call it from
    the thread that made the Meshcat."""

    def __init__(self, meshcat: Meshcat | None, colours: Mapping[str, str]):
        self._meshcat = meshcat
        self._colours = dict(colours)

    def draw(self, world: WorldState) -> None:
        if self._meshcat is None:
            return
        self._meshcat.Delete(PATH)
        for lm in world.landmarks:
            colour = self._colours.get(lm.type, UNKNOWN_COLOUR)
            r, g, b = (int(colour[i : i + 2], 16) / 255 for i in (1, 3, 5))
            path = f"{PATH}/{lm.name}"
            dx, dy, dz = (max(d, 0.002) + PADDING_M for d in lm.dims)
            self._meshcat.SetObject(path, Box(dx, dy, dz), Rgba(r, g, b, 0.35))
            self._meshcat.SetTransform(path, RigidTransform(lm.pose.matrix()))
