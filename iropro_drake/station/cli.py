"""Station subcommands: ``iropro run``, ``iropro simulate``, ``iropro snapshot``.

Drake is imported inside the handlers so that ``iropro --help`` stays fast.
"""

from __future__ import annotations

import argparse
import json
import signal
import time
from pathlib import Path

from iropro_drake.errors import UserInputError
from iropro_drake.paths import DIAGRAMS_DIR
from iropro_drake.robots import add_robot_argument

DEFAULT_SCENE = DIAGRAMS_DIR / "task8.yaml"
# Meshcat's opening view: in front of the robot and to its right, looking at the table.
VIEW_EYE_W, VIEW_TARGET_W = (2.2, -1.6, 1.9), (0.5, 0.0, 0.8)


def register(subparsers) -> None:
    run = subparsers.add_parser(
        "run", help="the station in Meshcat (localhost), left arm relaxed, until Ctrl-C or SIGTERM"
    )
    run.add_argument("scene", nargs="?", type=Path, default=DEFAULT_SCENE)
    run.add_argument(
        "--port", default=None, help="Meshcat port, 1-65535 (default: the first free from 7000)"
    )
    add_robot_argument(run)
    run.set_defaults(handler=run_handler)

    simulate = subparsers.add_parser("simulate", help="simulate a scene headless, time it")
    simulate.add_argument("scene", type=Path)
    simulate.add_argument("--duration", type=_positive_float, default=None, help="seconds")
    simulate.add_argument("--json", action="store_true", help="print one JSON line")
    add_robot_argument(simulate)
    simulate.set_defaults(handler=simulate_handler)

    snapshot = subparsers.add_parser(
        "snapshot", help="write the head camera's rgb.png, depth.png and objects.json"
    )
    snapshot.add_argument("scene", type=Path)
    snapshot.add_argument("--out", type=Path, required=True, help="output folder")
    snapshot.add_argument(
        "--overview", action="store_true", help="also overview.png, a view of the station"
    )
    add_robot_argument(snapshot)
    snapshot.set_defaults(handler=snapshot_handler)


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be > 0: {text!r}")
    return value


def simulate_handler(args) -> int:
    from pydrake.systems.analysis import Simulator

    from iropro_drake.station.scenario import load_scenario
    from iropro_drake.station.station import fix_default_inputs, make_station

    scenario = load_scenario(args.scene, args.robot)
    duration = args.duration or scenario.simulation_duration
    station = make_station(scenario=scenario)
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    fix_default_inputs(station, context, scenario)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(duration)
    wall = time.perf_counter() - start
    sim_time = context.get_time()
    result = {
        "sim_time": round(sim_time, 6),
        "wall_time": round(wall, 4),
        "realtime_rate": round(sim_time / wall, 3),
    }
    if args.json:
        print(json.dumps(result))
    else:
        print(
            f"simulated {result['sim_time']} s in {result['wall_time']} s "
            f"({result['realtime_rate']}x real time)"
        )
    return 0


def snapshot_handler(args) -> int:
    from iropro_drake.station.scenario import load_scenario
    from iropro_drake.station.snapshot import write_snapshot

    scenario = load_scenario(args.scene, args.robot)
    try:
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise UserInputError(f"--out {args.out}: {error.strerror}") from error
    for path in write_snapshot(scenario, args.out, overview=args.overview):
        print(path)
    return 0


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def meshcat_port(text: str | None) -> int | None:
    """The ``--port`` value as a port number (None: let Meshcat choose)."""
    if text is None:
        return None
    try:
        port = int(text)
    except ValueError:
        raise UserInputError(f"--port {text}: not a number") from None
    if not 1 <= port <= 65535:
        raise UserInputError(f"--port {text}: a port is 1-65535")
    return port


def run_handler(args) -> int:
    import numpy as np
    from pydrake.geometry import Meshcat, MeshcatParams
    from pydrake.systems.analysis import Simulator

    from iropro_drake.station.drivers import ArmMode
    from iropro_drake.station.scenario import load_scenario
    from iropro_drake.station.station import fix_default_inputs, make_station

    port = meshcat_port(args.port)
    scenario = load_scenario(args.scene, args.robot)
    params = MeshcatParams(host="localhost", port=port)
    try:
        meshcat = Meshcat(params)
    except RuntimeError as error:  # Drake: "Meshcat failed to open a websocket port."
        if port is None:
            raise
        raise UserInputError(f"--port {port}: in use or not available; choose another, "
                             "or leave --port out to take a free one") from error
    station = make_station(scenario=scenario, meshcat=meshcat)
    meshcat.SetCameraPose(np.array(VIEW_EYE_W), np.array(VIEW_TARGET_W))
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    first_arm = scenario.robot.arms[0].name  # relaxed: drag it with the mouse
    station.GetInputPort(f"{first_arm}_arm.mode").FixValue(context, [float(ArmMode.RELAXED)])
    fix_default_inputs(station, context, scenario)
    simulator.set_target_realtime_rate(1.0)
    simulator.Initialize()
    signal.signal(signal.SIGTERM, _interrupt)  # `kill` stops it as cleanly as Ctrl-C
    try:  # Ctrl-C is the normal way out, from the moment the URL is shown
        print(
            f"Meshcat: {meshcat.web_url()}  (left arm relaxed: ctrl-drag it; Ctrl-C to stop)",
            flush=True,
        )
        while True:
            simulator.AdvanceTo(context.get_time() + 1.0)
    except KeyboardInterrupt:
        print("stopped")
    return 0
