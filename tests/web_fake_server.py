"""``iropro gui``'s server over the symbolic workcell of ``web_fake`` (the browser and
served-API tests): ``python tests/web_fake_server.py`` with ``iropro gui``'s arguments."""

from __future__ import annotations

import argparse
import sys

from web_fake import SymbolicWorkcell

from iropro_drake.web.cli import register, serve


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="web_fake_server")
    register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["gui", *argv])
    return serve(lambda: SymbolicWorkcell(args.scene), args)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
