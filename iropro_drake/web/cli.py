"""``iropro gui``: the web GUI (FastAPI + uvicorn) over one simulated workcell."""

from __future__ import annotations

import ipaddress
import signal
import sys
from pathlib import Path

LOOPBACK = ("127.0.0.1", "localhost", "::1")


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "gui", help="start the web GUI: teach, edit, plan and execute in the browser"
    )
    parser.add_argument("--scene", default="task1", help="scene name or YAML file (default task1)")
    parser.add_argument("--port", type=int, default=8000, help="HTTP port (default 8000)")
    parser.add_argument(
        "--data",
        type=Path,
        default=None,
        help="data folder for the SQLite file (default ~/.local/share/iropro-drake)",
    )
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on (loopback)")
    parser.add_argument(
        "--allow-remote",
        action="append",
        default=[],
        metavar="NAME",
        help="a host name or address browsers use to reach this server (repeatable); needed "
        "for a --host other than loopback: anyone who reaches it can drive the robot",
    )
    parser.add_argument(
        "--no-meshcat",
        action="store_true",
        help="no 3D view (saves the browser's software WebGL; the map still shows the table)",
    )
    from iropro_drake.robots import add_robot_argument

    add_robot_argument(parser)
    parser.set_defaults(handler=run_gui)


def is_loopback(host: str) -> bool:
    if host in LOOPBACK:
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def workcell_factory(scene: str, meshcat: bool = True, robot: str | None = None):
    """A function building the workcell in the simulation thread (Meshcat on localhost)."""

    def build():
        from pydrake.geometry import Meshcat, MeshcatParams

        from iropro_drake.web.views import TYPE_COLOURS
        from iropro_drake.workcell import Workcell

        view = Meshcat(MeshcatParams(host="localhost")) if meshcat else None
        # the landmarks perceived are drawn in the 3D view in the page's legend colours
        return Workcell(scene, robot=robot, meshcat=view, landmark_colours=TYPE_COLOURS)

    return build


def run_gui(args) -> int:
    return serve(workcell_factory(args.scene, not args.no_meshcat, args.robot), args)


def serve(factory, args) -> int:
    """Serve the GUI over the workcell ``factory()`` builds, with ``gui``'s arguments."""
    from iropro_drake.errors import UserInputError

    if not is_loopback(args.host):
        if not args.allow_remote:
            raise UserInputError(
                f"--host {args.host}: not a loopback address; add --allow-remote NAME (the name "
                "browsers will use for this server) to listen there"
            )
        print(
            f"WARNING: listening on {args.host}: anyone who reaches it can drive the robot",
            file=sys.stderr,
        )
    import uvicorn

    from iropro_drake.web.app import create_app
    from iropro_drake.web.store import Store, default_data_dir

    store = Store(args.data or default_data_dir())

    def announce(app):
        meshcat = app.state.sim.snapshot().meshcat_url
        print(f"iRoPro GUI: http://{_url_host(args.host)}:{args.port}", flush=True)
        print(f"Meshcat 3D view: {meshcat or 'none (--no-meshcat)'}", flush=True)
        print(f"Data: {store.path}", flush=True)

    app = create_app(factory, store, settings=settings_of(args), on_ready=announce)
    config = uvicorn.Config(
        app, host=args.host, port=args.port, log_level="warning", timeout_graceful_shutdown=2
    )
    server = uvicorn.Server(config)
    # uvicorn shuts down gracefully on SIGTERM/SIGINT, then re-raises the signal to the
    # handler that was there before: make that one a no-op so the exit status is 0.
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: None)
    server.run()
    store.close()
    print("iRoPro GUI stopped", flush=True)
    return 0


def settings_of(args):
    """The names the server answers to: loopback, the names given with --allow-remote,
    and the --host address itself when it is one machine's (not 0.0.0.0 or ::)."""
    from iropro_drake.web.guard import WebSettings

    names = list(args.allow_remote)
    if not is_loopback(args.host) and args.host not in ("0.0.0.0", "::"):
        names.append(args.host)
    return WebSettings(remote_names=tuple(names))


def _url_host(host: str) -> str:
    return f"[{host}]" if ":" in host else host
