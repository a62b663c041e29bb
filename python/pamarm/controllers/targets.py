"""Moving tip targets for tracking controllers: positions as functions of time, known ahead,
so that a predictive controller sees the target over its whole horizon."""

from dataclasses import dataclass

import numpy as np

from ..errors import InputError, require_finite, require_nonnegative, require_positive


@dataclass(frozen=True)
class CircleTarget:
    """A point running round a circle in the horizontal plane z = centre[2] (the arm's base
    frame: gravity along +z, so the plane is normal to gravity), counter-clockwise seen from
    -z, one lap per `period` (s), starting at angle `phase` (rad) at time 0:
    r(t) = centre + radius (cos(w t + phase), sin(w t + phase), 0), w = 2 pi / period.
    A radius of 0 is a fixed target."""

    centre: tuple
    radius: float
    period: float
    phase: float = 0.0

    def __post_init__(self):
        centre = np.ravel(np.asarray(self.centre, dtype=object))
        if centre.size != 3:
            raise InputError("centre", list(centre), "3 coordinates (m)")
        object.__setattr__(self, "centre", tuple(require_finite(f"centre[{k}]", c)
                                                 for k, c in enumerate(centre)))
        object.__setattr__(self, "radius", require_nonnegative("radius", self.radius))
        object.__setattr__(self, "period", require_positive("period", self.period))
        object.__setattr__(self, "phase", require_finite("phase", self.phase))

    def positions(self, times) -> np.ndarray:
        """Target positions (len(times), 3) in m at the given times (s)."""
        angle = 2.0 * np.pi * np.asarray(times, dtype=float) / self.period + self.phase
        circle = np.stack([np.cos(angle), np.sin(angle), np.zeros_like(angle)], axis=-1)
        return np.asarray(self.centre) + self.radius * circle

    def position(self, time: float) -> np.ndarray:
        """The target (3,) in m at one time (s)."""
        return self.positions([time])[0]


class PlannedPath:
    """The tip path of a plan (an optimal reach, pamarm.optimize): the planned tip positions
    at the plan's node times, linear between nodes, held before the first node and after the
    last one (the plan ends at rest)."""

    def __init__(self, times, tips):
        times = np.asarray(times, dtype=float)
        tips = np.asarray(tips, dtype=float)
        if times.ndim != 1 or times.size < 2 or not np.all(np.isfinite(times)) \
                or np.any(np.diff(times) <= 0.0):
            raise InputError("times", np.round(times, 6).tolist()[:5],
                             "at least two finite node times, increasing (s)")
        if tips.shape != (times.size, 3) or not np.all(np.isfinite(tips)):
            raise InputError("tips", list(tips.shape), f"({times.size}, 3) finite positions (m)")
        self.times, self.tips = times, tips

    @classmethod
    def from_frame(cls, frame) -> "PlannedPath":
        """The path of a plan frame (OptimalTrajectory.to_frame, optimize.concatenate, or
        the plan CSV a scenario's optimization writes): columns time, tip.x, tip.y, tip.z."""
        columns = ["time", "tip.x", "tip.y", "tip.z"]
        missing = [c for c in columns if c not in frame.columns]
        if missing:
            raise InputError("plan", missing[0], f"a plan with the columns {columns}")
        return cls(frame["time"].to_numpy(dtype=float), frame[columns[1:]].to_numpy(dtype=float))

    def positions(self, times) -> np.ndarray:
        """Planned tip positions (len(times), 3) in m at the given times (s)."""
        times = np.asarray(times, dtype=float)
        return np.column_stack([np.interp(times, self.times, self.tips[:, k]) for k in range(3)])

    def position(self, time: float) -> np.ndarray:
        """The planned tip (3,) in m at one time (s)."""
        return self.positions([time])[0]
