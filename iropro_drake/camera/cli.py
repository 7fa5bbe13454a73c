"""Perception subcommand: ``iropro perceive SCENE [--json] [--noise] [--sensor KIND]``.

Drake is imported inside the handler so that ``iropro --help`` stays fast.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

NOISE_SEED = 0


def register(subparsers) -> None:
    perceive = subparsers.add_parser(
        "perceive", help="render a scene once, print the landmarks and the state seen"
    )
    perceive.add_argument("scene", type=Path, help="scene file (diagrams/*.yaml)")
    perceive.add_argument("--json", action="store_true", help="print one JSON object")
    perceive.add_argument(
        "--noise", action="store_true", help="add depth noise (σ 2 mm, 1%% dropped pixels)"
    )
    perceive.add_argument(
        "--sensor", choices=("ideal", "kinect"), default="ideal",
        help="the camera's errors: ideal (as rendered) or kinect (Kinect v1-like: depth "
             "noise growing with distance, quantisation, edge dropout, flying pixels; "
             "see iropro_drake/perception/sensor.py)",
    )
    perceive.set_defaults(handler=perceive_handler)


def perceive_handler(args) -> int:
    import numpy as np

    from iropro_drake.camera.scene import perception_for, render_frame
    from iropro_drake.perception.pipeline import add_depth_noise
    from iropro_drake.station.scenario import load_scenario

    scenario = load_scenario(args.scene)
    frame = render_frame(scenario, sensor=args.sensor, seed=NOISE_SEED)
    depth = frame.depth
    if args.noise:
        depth = add_depth_noise(depth, np.random.default_rng(NOISE_SEED))
    perception = perception_for(scenario)
    start = time.perf_counter()
    state = perception.perceive(depth, frame.X_WC)
    latency_ms = (time.perf_counter() - start) * 1000.0
    objects = [lm for lm in state.landmarks if lm.type != "position"]
    if args.json:
        print(json.dumps({
            "scene": str(args.scene),
            "noise": bool(args.noise),
            "sensor": args.sensor,
            "latency_ms": round(latency_ms, 2),
            "landmarks": [lm.model_dump(mode="json") for lm in state.landmarks],
            "atoms": [atom.to_pddl() for atom in state.atoms],
        }))
        return 0
    positions = [lm for lm in state.landmarks if lm.type == "position"]
    print(f"{len(objects)} object(s) and {len(positions)} position(s) seen in {args.scene} "
          f"({latency_ms:.1f} ms)")
    for line in landmark_table(state.landmarks):
        print(line)
    print(f"{len(state.atoms)} atom(s) true:")
    print(state.to_pddl())
    return 0


def landmark_table(landmarks) -> list[str]:
    """A header and one row per landmark, every column left-aligned under its title and
    as wide as its longest entry (metres, degrees, millimetres)."""
    import numpy as np

    header = ("name", "type", "conf", "x", "y", "z", "yaw", "dims (mm)")
    rows = []
    for lm in landmarks:
        x, y, z = lm.pose.xyz
        row = (
            lm.name,
            "OBJECT" if lm.type == "obj" else lm.type,
            f"{lm.type_confidence:.2f}",
            f"{x:.3f}",
            f"{y:.3f}",
            f"{z:.3f}",
            f"{np.degrees(lm.pose.yaw()):.1f}",
            " x ".join(f"{1000 * d:.0f}" for d in lm.dims),
        )
        note = "  partly out of view" if lm.partly_out_of_view else ""
        rows.append((row, note + (f"  ({lm.reason})" if lm.reason else "")))
    widths = [max(len(r[k]) for r in (header, *(row for row, _ in rows))) for k in range(8)]

    def line(cells) -> str:
        return "  " + "  ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True))

    return [line(header).rstrip()] + [(line(row).rstrip() + note) for row, note in rows]
