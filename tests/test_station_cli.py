"""`iropro simulate` / `iropro snapshot`: output, files, and one-line errors (exit 2)."""

import json
import select
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest
from pydrake.systems.sensors import ImageIo

from iropro_drake.cli import main
from iropro_drake.paths import DIAGRAMS_DIR

PROCESS_TIMEOUT_S = 120  # every wait on a process is bounded


def test_simulate_prints_one_json_line():
    """The figures agree with the test's own clock: the process ran at least as long as the
    simulation it reports, so the rate is at least sim time over the process's wall time."""
    started = time.perf_counter()
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "iropro_drake.cli",
            "simulate",
            str(DIAGRAMS_DIR / "task1.yaml"),
            "--duration",
            "0.2",
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=PROCESS_TIMEOUT_S,
        check=False,
    )
    process_wall = time.perf_counter() - started
    assert result.returncode == 0, result.stderr
    (line,) = result.stdout.splitlines()
    figures = json.loads(line)
    assert figures["sim_time"] == pytest.approx(0.2)
    assert 0 < figures["wall_time"] <= process_wall
    assert figures["realtime_rate"] >= 0.99 * 0.2 / process_wall


def test_snapshot_writes_images_and_ground_truth(tmp_path):
    assert main(["snapshot", str(DIAGRAMS_DIR / "task8.yaml"), "--out", str(tmp_path)]) == 0
    rgb = ImageIo().Load(tmp_path / "rgb.png")
    depth = ImageIo().Load(tmp_path / "depth.png")
    assert (rgb.width(), rgb.height()) == (640, 480)
    depth_mm = np.asarray(depth.data)
    assert depth_mm.dtype == np.uint16 and 500 < np.median(depth_mm) < 2000
    truth = json.loads((tmp_path / "objects.json").read_text())
    assert {o["name"] for o in truth["objects"]} == {"base1", "cube1", "roof1"}
    assert truth["camera"]["intrinsics"]["width"] == 640


BAD = {
    "missing": None,
    "malformed": "objects: [\n",
    "unknown_field": "objectz: []\n",
    "unknown_model": "objects:\n- {name: a, type: pyramid}\n",
    "bad_value": "simulation_duration: soon\n",
    "two_in_one_place": "objects:\n"
    "- {name: a, type: cube, X_WO: {translation: [0.656, -0.02, 0.805]}}\n"
    "- {name: b, type: cube, X_WO: {translation: [0.66, -0.01, 0.805]}}\n",
    "off_the_table": "objects:\n- {name: a, type: cube, X_WO: {translation: [3, 3, 0.805]}}\n",
}


@pytest.mark.parametrize("case", sorted(BAD))
@pytest.mark.parametrize("command", ["simulate", "snapshot"])
def test_bad_scene_exits_2_with_one_line(tmp_path, capsys, case, command):
    path = tmp_path / "scene.yaml"
    if BAD[case] is not None:
        path.write_text(BAD[case])
    argv = [command, str(path)] + (
        ["--out", str(tmp_path / "out")] if command == "snapshot" else []
    )
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    (line,) = captured.err.splitlines()
    assert str(path) in line and "Traceback" not in line


def test_bad_scene_from_the_shell_has_no_traceback(tmp_path):
    path = tmp_path / "scene.yaml"
    path.write_text("objects:\n- {name: a, type: cube, X_WO: {translation: [1, 2]}}\n")
    result = subprocess.run(
        [sys.executable, "-m", "iropro_drake.cli", "simulate", str(path)],
        capture_output=True,
        text=True,
        timeout=PROCESS_TIMEOUT_S,
        check=False,
    )
    assert result.returncode == 2
    assert result.stderr.splitlines() == [
        f"iropro simulate: {path}: objects[0].X_WO.translation: wrong type or number of values"
    ]


def _line_within(stream, seconds: float) -> str:
    """The next line of a process's output, or '' if none comes within ``seconds``."""
    ready, _, _ = select.select([stream], [], [], seconds)
    return stream.readline() if ready else ""


@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM], ids=["ctrl_c", "sigterm"])
def test_run_serves_meshcat_on_localhost_until_stopped(stop):
    process = subprocess.Popen(
        [sys.executable, "-m", "iropro_drake.cli", "run", str(DIAGRAMS_DIR / "task1.yaml")],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        # as from a terminal: a pytest-xdist worker ignores SIGINT, and a child inherits
        # that (Python then never raises KeyboardInterrupt: Ctrl-C would not reach it)
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        line = _line_within(process.stdout, PROCESS_TIMEOUT_S)
        assert line.startswith("Meshcat: http://localhost:"), line
        process.send_signal(stop)
        assert process.wait(timeout=PROCESS_TIMEOUT_S) == 0
        assert _line_within(process.stdout, 5).strip() == "stopped"
    finally:
        if process.poll() is None:
            process.kill()
            process.wait(timeout=PROCESS_TIMEOUT_S)


def test_snapshot_overview_is_a_view_of_the_whole_station(tmp_path):
    scene = str(DIAGRAMS_DIR / "task8.yaml")
    assert main(["snapshot", scene, "--out", str(tmp_path), "--overview"]) == 0
    overview = np.asarray(ImageIo().Load(tmp_path / "overview.png").data)[:, :, :3]
    rgb = np.asarray(ImageIo().Load(tmp_path / "rgb.png").data)[:, :, :3]
    assert overview.shape[:2] == (768, 1024)
    # Baxter's red links fill part of the overview; the head camera sees only the table.
    assert _red_share(overview) > 0.02 and _red_share(rgb) < 0.001


def _red_share(image: np.ndarray) -> float:
    r, g, b = (image[:, :, k].astype(int) for k in range(3))
    return float(np.mean((r > 60) & (r > 2 * g) & (r > 2 * b)))


@pytest.mark.parametrize(
    ("port", "message"),
    [("-5", "a port is 1-65535"), ("0", "a port is 1-65535"), ("99999", "a port is 1-65535"),
     ("seven", "not a number")],
)
def test_run_refuses_a_bad_port_in_one_line(capsys, port, message):
    assert main(["run", str(DIAGRAMS_DIR / "task1.yaml"), f"--port={port}"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.splitlines() == [f"iropro run: --port {port}: {message}"]


def test_run_on_a_port_in_use_says_so_instead_of_moving(capsys):
    with socket.socket() as busy:
        busy.bind(("localhost", 0))
        busy.listen()
        port = busy.getsockname()[1]
        assert main(["run", str(DIAGRAMS_DIR / "task1.yaml"), "--port", str(port)]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith(f"iropro run: --port {port}: in use")
