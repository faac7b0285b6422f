"""NumPy reference of the counter-steering signatures (docs/metrics.rst), read
off whole histories: the window the path defines and the largest out-of-turn
steer angle, outward excursion and steer torque in it."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = ["counter_steer_window", "counter_steering"]

#: Fraction of the path's largest |curvature| beyond which it turns.
TURN_SIGNIFICANCE = 0.1
#: Fraction of the first turn's steady lean that ends the window.
TURN_IN_FRACTION = 0.5


def counter_steer_window(
    segments: Sequence[tuple[str, float, float, float]],
    speed: float,
    preview_time: float,
    gravity: float,
) -> tuple[float, float, float, float]:
    """(d, start [s], end [s], roll_in [rad]) of a path given as segments
    (kind, length, start curvature, end curvature), curvature linear on each.

    The first turn is where |curvature| first exceeds ``TURN_SIGNIFICANCE`` of
    its largest value on the path (d its sign), until d curvature falls back to
    that threshold; the rider sees it ``preview_time`` early; the window closes
    when the roll is half the lean of a steady turn on the first turn's
    sharpest curvature."""
    pieces = [(length, k0, k1) for _, length, k0, k1 in segments if length > 0.0]
    largest = max((max(abs(k0), abs(k1)) for _, k0, k1 in pieces), default=0.0)
    if largest == 0.0:
        return 0.0, math.inf, math.inf, math.inf
    threshold = TURN_SIGNIFICANCE * largest
    s = 0.0
    d = 0.0
    begin = end = math.inf
    sharpest = 0.0
    for length, k0, k1 in pieces:
        if d == 0.0 and max(abs(k0), abs(k1)) > threshold:
            d = math.copysign(1.0, k0 if abs(k0) > threshold else k1)
            # Where |k| passes the threshold on this linear piece.
            begin = (
                s
                if abs(k0) > threshold
                else s + length * (threshold - abs(k0)) / (abs(k1) - abs(k0))
            )
        if d != 0.0:
            a, b = d * k0, d * k1
            if a <= threshold and b <= threshold and s > begin:
                end = s
                break
            sharpest = max(sharpest, a, b)
            if a > threshold >= b:
                end = s + length * (a - threshold) / (a - b)
                break
        s += length
    roll_in = TURN_IN_FRACTION * math.atan(speed**2 * sharpest / gravity)
    return d, max(0.0, begin / speed - preview_time), end / speed, roll_in


def counter_steering(
    time: np.ndarray,
    steer: np.ndarray,
    roll: np.ndarray,
    lateral_deviation: np.ndarray,
    steer_torque: np.ndarray | None,
    window: tuple[float, float, float, float],
) -> dict[str, float | bool | None]:
    """counter_steer_angle, outward_excursion and counter_steer over the window
    [start, first time d roll >= roll_in or time > end)."""
    d, start, end, roll_in = window
    if d == 0.0:
        return {"counter_steer_angle": 0.0, "outward_excursion": 0.0, "counter_steer": None}
    after = time >= start
    closed = after & ((d * roll >= roll_in) | (time > end))
    stop = int(np.argmax(closed)) if closed.any() else time.size
    inside = after & (np.arange(time.size) < stop)

    def most(signal: np.ndarray) -> float:
        return float(np.max(-d * signal[inside], initial=0.0))

    angle, excursion = most(steer), most(lateral_deviation)
    torque = most(steer_torque) if steer_torque is not None else 0.0
    return {
        "counter_steer_angle": angle,
        "outward_excursion": excursion,
        "counter_steer": steer_torque is not None and angle > 0 and excursion > 0 and torque > 0,
    }
