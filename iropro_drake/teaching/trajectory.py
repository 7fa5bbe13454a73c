"""Joint-space trajectories through keyframes, within velocity and acceleration limits.

A trajectory is a sequence of segments that each start and end at rest: a path q(s),
s in [0, 1] (a straight joint-space line, or a spline through IK solutions along a
straight Cartesian line), timed by the quintic (minimum-jerk) scaling s(t). Each
segment's duration is the shortest for which every joint stays within its velocity and
acceleration limits; gripper steps are dwells with a gripper command. Plain numpy.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicSpline

# Peak values of the quintic s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 and its derivatives.
_PEAK_DS = 1.875
_PEAK_DDS = 10.0 / np.sqrt(3.0)
_SAMPLES = 64


@dataclass(frozen=True)
class Limits:
    """Joint velocity limits (rad/s, scaled by ``velocity_scale``), acceleration (rad/s²)."""

    velocity: np.ndarray
    acceleration: np.ndarray
    velocity_scale: float = 0.9
    cartesian_speed: float = 0.3  # m/s along straight approach / retreat lines
    min_duration: float = 0.25

    def max_velocity(self) -> np.ndarray:
        return self.velocity_scale * np.asarray(self.velocity, dtype=float)


def quintic(tau: float) -> tuple[float, float, float]:
    """s, ds/dtau, d²s/dtau² of the minimum-jerk scaling at tau in [0, 1]."""
    tau = min(max(tau, 0.0), 1.0)
    s = tau**3 * (10 - 15 * tau + 6 * tau**2)
    ds = 30 * tau**2 * (1 - tau) ** 2
    dds = 60 * tau * (1 - tau) * (1 - 2 * tau)
    return s, ds, dds


class JointPath:
    """q(s) for s in [0, 1]: linear between two configurations, or a spline through many."""

    def __init__(self, waypoints: np.ndarray):
        waypoints = np.atleast_2d(np.asarray(waypoints, dtype=float))
        if len(waypoints) < 2:
            waypoints = np.vstack([waypoints, waypoints])
        self.waypoints = waypoints
        breaks = np.linspace(0.0, 1.0, len(waypoints))
        self._spline = None if len(waypoints) == 2 else CubicSpline(breaks, waypoints, axis=0)

    @property
    def start(self) -> np.ndarray:
        return self.waypoints[0]

    @property
    def end(self) -> np.ndarray:
        return self.waypoints[-1]

    def value(self, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, dq/ds, d²q/ds² at s."""
        if self._spline is None:
            d = self.end - self.start
            return self.start + s * d, d, np.zeros_like(d)
        return self._spline(s), self._spline(s, 1), self._spline(s, 2)

    def derivative_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Per joint max |dq/ds| and max |d²q/ds²| over the path (sampled)."""
        samples = [self.value(s) for s in np.linspace(0.0, 1.0, _SAMPLES)]
        return (
            np.max([np.abs(d1) for _, d1, _ in samples], axis=0),
            np.max([np.abs(d2) for _, _, d2 in samples], axis=0),
        )


def segment_duration(path: JointPath, limits: Limits, cartesian_length: float = 0.0) -> float:
    """Shortest quintic duration keeping every joint within its limits."""
    d1, d2 = path.derivative_bounds()
    v_max, a_max = limits.max_velocity(), np.asarray(limits.acceleration, dtype=float)
    t_velocity = float(np.max(_PEAK_DS * d1 / v_max))
    t_acceleration = float(np.sqrt(np.max((_PEAK_DDS * d1 + _PEAK_DS**2 * d2) / a_max)))
    t_cartesian = _PEAK_DS * cartesian_length / limits.cartesian_speed
    return max(t_velocity, t_acceleration, t_cartesian, limits.min_duration)


@dataclass(frozen=True)
class Segment:
    """One piece of a trajectory: a timed path (``path``), a gripper command and its dwell
    (``gripper``), or a pause (neither).

    ``step_index`` is the program step this segment carries out.
    """

    start_time: float
    duration: float
    step_index: int
    path: JointPath | None = None
    gripper: float | None = None

    @property
    def end_time(self) -> float:
        return self.start_time + self.duration


@dataclass
class Trajectory:
    """Segments back to back from ``start_time``; holds the last configuration after."""

    start_time: float
    q_start: np.ndarray
    gripper_start: float
    segments: list[Segment] = field(default_factory=list)

    @property
    def end_time(self) -> float:
        return self.segments[-1].end_time if self.segments else self.start_time

    def append_path(self, path: JointPath, duration: float, step_index: int) -> None:
        self.segments.append(Segment(self.end_time, duration, step_index, path=path))

    def append_pause(self, seconds: float, step_index: int) -> None:
        self.segments.append(Segment(self.end_time, seconds, step_index))

    def append_gripper(self, command: float, dwell: float, step_index: int) -> None:
        self.segments.append(Segment(self.end_time, dwell, step_index, gripper=command))

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Desired joint positions and velocities at time t."""
        q = self.q_start
        for segment in self.segments:
            if segment.path is None:
                continue
            if t < segment.start_time:
                return q, np.zeros_like(q)
            if t < segment.end_time:
                s, ds, _ = quintic((t - segment.start_time) / segment.duration)
                q, dq_ds, _ = segment.path.value(s)
                return q, dq_ds * ds / segment.duration
            q = segment.path.end
        return q, np.zeros_like(q)

    def gripper(self, t: float) -> float:
        command = self.gripper_start
        for segment in self.segments:
            if segment.start_time > t:
                break
            if segment.gripper is not None:
                command = segment.gripper
        return command

    def active_step(self, t: float) -> int | None:
        for segment in self.segments:
            if t < segment.end_time:
                return segment.step_index
        return None
