"""The ESO-based PIDSMC law of esosmc in a loop written in Python.

The plant is a python-control `nlsys`, the paper's case 2 system
x'' = 5 x' cos(x) + u + d with the disturbance d = 0.5 sin(t), integrated between
samples with RK4 while the input is held (a zero-order hold); `esosmc.SlidingMode`
steps once per 1 ms sample, in f64 or f32. Run it from the repository root:

    python examples/python/closed_loop_nlsys.py [--f32]

It prints the tracking error and exits non-zero when the loop does not track.
"""

from __future__ import annotations

import argparse
import math
import sys

import control as ct
import numpy as np

import esosmc


def plant_dynamics(t: float, x: np.ndarray, u: np.ndarray, params: dict) -> np.ndarray:
    """x = (position, velocity); u = (control input, disturbance)."""
    return np.array([x[1], 5.0 * x[1] * math.cos(x[0]) + u[0] + u[1]])


PLANT = ct.nlsys(
    plant_dynamics,
    lambda t, x, u, params: x[0],
    states=["x", "v"],
    inputs=["u", "d"],
    outputs=["y"],
    name="second-order",
)


def hold(x: np.ndarray, t: float, u: float, dt: float, substeps: int = 4) -> np.ndarray:
    """The plant over one sample period with the input `u` held (RK4)."""
    h = dt / substeps
    for i in range(substeps):
        s = t + i * h
        f = lambda tt, xx: PLANT.updfcn(tt, xx, np.array([u, 0.5 * math.sin(tt)]), {})  # noqa: E731
        k1 = f(s, x)
        k2 = f(s + h / 2, x + h / 2 * k1)
        k3 = f(s + h / 2, x + h / 2 * k2)
        k4 = f(s + h, x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--f32", action="store_true", help="run the law in single precision")
    parser.add_argument("--duration", type=float, default=10.0, help="seconds (default 10)")
    args = parser.parse_args()
    dt = 1e-3
    law = esosmc.SlidingMode(
        observer_bandwidth=15.0, c1=5.0, c2=2.5, k=50.0, eps_c=1.0, dt=dt,
        precision="f32" if args.f32 else "f64",
    )
    x = np.zeros(2)
    errors = []
    for k in range(int(round(args.duration / dt))):
        t = k * dt
        r, dr, ddr = math.sin(t), math.cos(t), -math.sin(t)
        y = float(PLANT.outfcn(t, x, np.zeros(2), {}))
        u = law.update(y, r, dr, ddr)
        errors.append(y - r)
        x = hold(x, t, u, dt)
    e = np.abs(np.array(errors))
    late = e[len(e) // 2:]
    print(f"{law.precision}: mean |e| = {np.degrees(e.mean()):.4f} deg, "
          f"max |e| over the second half = {np.degrees(late.max()):.4f} deg, "
          f"last x_hat3 = {law.terms['xhat3']:.4f}")
    return 0 if np.degrees(late.max()) < 1.0 else 1


if __name__ == "__main__":
    sys.exit(main())
