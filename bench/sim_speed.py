"""Station speed: real-time rate while both arms follow a joint trajectory and the head
camera renders once a second; and the cost of one render (colour + depth).

``realtime_rate`` is sim time / wall time; ``realtime_rate_cpu`` divides by this process's
CPU time instead, which is what matters when other jobs share the two cores (the load
average is printed too).

Prints one JSON line. Usage: python bench/sim_speed.py [--duration S] [--scene FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import numpy as np
from pydrake.systems.analysis import Simulator

from iropro_drake.paths import DIAGRAMS_DIR
from iropro_drake.station.scenario import load_scenario
from iropro_drake.station.station import fix_default_inputs, make_station

TICK = 0.02  # s between joint-target updates


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--scene", default=str(DIAGRAMS_DIR / "task8.yaml"))
    args = parser.parse_args()

    scenario = load_scenario(args.scene)
    station = make_station(scenario=scenario)
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    fix_default_inputs(station, context, scenario)
    simulator.Initialize()
    arms = scenario.robot.arm_names()
    q0 = {arm: np.array(scenario.initial_arm_positions[arm]) for arm in arms}
    amplitude = np.array([0.3, 0.2, 0.3, 0.3, 0.4, 0.4, 0.5])
    render_times, next_render = [], 0.0
    rgb = station.GetOutputPort("camera.rgb_image")
    depth = station.GetOutputPort("camera.depth_image")
    render_wall = 0.0
    start, cpu_start = time.perf_counter(), time.process_time()
    while context.get_time() < args.duration - 1e-9:
        phase = np.sin(2 * np.pi * context.get_time() / 4.0)
        for index, arm in enumerate(arms):  # arms swing in turn one way, then the other
            sign = 1.0 if index % 2 == 0 else -1.0
            station.GetInputPort(f"{arm}_arm.position").FixValue(
                context, q0[arm] + sign * phase * amplitude
            )
        if context.get_time() >= next_render - 1e-9:
            t = time.perf_counter()
            rgb.Eval(context)
            depth.Eval(context)
            render_times.append(time.perf_counter() - t)
            render_wall += render_times[-1]
            next_render += 1.0
        simulator.AdvanceTo(context.get_time() + TICK)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu_start
    sim_time = context.get_time()
    steady = render_times[1:] or render_times
    print(
        json.dumps(
            {
                "bench": "sim_speed",
                "scene": args.scene.rsplit("/", 1)[-1],
                "sim_time": round(sim_time, 3),
                "wall_time": round(wall, 3),
                "realtime_rate": round(sim_time / wall, 3),
                "realtime_rate_cpu": round(sim_time / cpu, 3),
                "realtime_rate_without_renders": round(sim_time / (wall - render_wall), 3),
                "renders": len(render_times),
                "first_render_s": round(render_times[0], 4),
                "render_s_median": round(float(np.median(steady)), 4),
                "time_step": scenario.plant_config.time_step,
                "machine": f"{platform.machine()}, {os.cpu_count()} cores",
                "load_average_1min": round(os.getloadavg()[0], 2),
            }
        )
    )


if __name__ == "__main__":
    main()
