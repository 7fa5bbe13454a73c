"""``iropro gui``'s server over the symbolic workcell of ``web_fake`` (the browser and
served-API tests): ``python tests/web_fake_server.py`` with ``iropro gui``'s arguments.

Without ``--no-meshcat`` the symbolic workcell has a 3D view too: a Meshcat on localhost
that shows the table's blocks and positions as boxes (what perception reports; there is
no robot), so the browser tests can check the 3D view on every page cheaply."""

from __future__ import annotations

import argparse
import os
import sys

from web_fake import SymbolicWorkcell

from iropro_drake.web.cli import register, serve


class ViewedSymbolicWorkcell(SymbolicWorkcell):
    """The symbolic workcell drawing what it perceives in its own Meshcat."""

    def __init__(self, scene):
        from pydrake.geometry import Meshcat, MeshcatParams

        from iropro_drake.web.views import TYPE_COLOURS
        from iropro_drake.workcell.landmark_view import LandmarkView

        self._meshcat = Meshcat(MeshcatParams(host="localhost"))
        self._view = LandmarkView(self._meshcat, TYPE_COLOURS)
        super().__init__(scene)
        self.meshcat_url = self._meshcat.web_url()

    def perceive(self):
        world = super().perceive()
        self._view.draw(world)
        return world


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="web_fake_server")
    register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["gui", *argv])
    workcell = SymbolicWorkcell if args.no_meshcat else ViewedSymbolicWorkcell
    return serve(lambda: workcell(args.scene), args)


if __name__ == "__main__":
    code = main(sys.argv[1:])
    # A Meshcat may only be destroyed by the thread that made it (the simulation's, gone
    # by now): end without finalizing it (Drake aborts otherwise).
    sys.stdout.flush()
    os._exit(code)
