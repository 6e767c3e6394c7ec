"""The controllers stepped from Python equal the Rust core's sequence bit
for bit, in f64 and f32: the oracle steps the core's law in a Rust loop over
the same samples."""

from __future__ import annotations

import math

import numpy as np
import pytest

import esosmc
from esosmc import _native

DT = 1e-3
STEPS = 10_000

# (class, its keyword arguments, the oracle's kind and parameters)
LAWS = [
    (
        esosmc.SlidingMode,
        dict(observer_bandwidth=15.0, eps_o=1.0, c1=5.0, k=50.0, eps_c=1.0, b0=1.0),
        "smc",
        [15.0, 1.0, 5.0, 50.0, 1.0, 1.0],
    ),
    (
        esosmc.SlidingMode,
        dict(observer_bandwidth=15.0, eps_o=1.0, c1=5.0, c2=2.5, k=50.0, eps_c=1.0, b0=1.0),
        "pidsmc",
        [15.0, 1.0, 5.0, 50.0, 1.0, 1.0, 2.5],
    ),
    (
        esosmc.Pid,
        dict(kp=40.0, ki=10.0, kd=8.0, derivative_filter_s=0.01, anti_windup_gain=1.0, output_limit=30.0),
        "pid",
        [40.0, 10.0, 8.0, 0.01, 1.0, 30.0],
    ),
    (
        esosmc.Adrc,
        dict(observer_bandwidth=40.0, controller_bandwidth=8.0, b0=1.0),
        "adrc",
        [40.0, 8.0, 1.0],
    ),
]


def close_loop(controller, steps: int = STEPS):
    """The controller on the plant x'' = 5 x' cos x + u + 0.5 sin t (forward
    Euler in Python), tracking r = sin(0.5 t): y, r and u per sample."""
    x = v = 0.0
    ys, rs, us = [], [], []
    for k in range(steps):
        t = k * DT
        r = math.sin(0.5 * t)
        u = controller.update(x, r)
        ys.append(x)
        rs.append(r)
        us.append(u)
        a = 5.0 * v * math.cos(x) + u + 0.5 * math.sin(t)
        x, v = x + DT * v, v + DT * a
    return np.array(ys), np.array(rs), np.array(us)


@pytest.mark.parametrize("precision", ["f64", "f32"])
@pytest.mark.parametrize("cls,kwargs,kind,params", LAWS, ids=[law[2] for law in LAWS])
def test_stepped_from_python_equals_the_core(cls, kwargs, kind, params, precision) -> None:
    c = cls(dt=DT, precision=precision, **kwargs)
    y, r, u = close_loop(c)
    want = _native.core_sequence(kind, params, precision, y, r, DT)
    assert np.all(np.isfinite(u))
    np.testing.assert_array_equal(u.view(np.uint64), want.view(np.uint64))
    # The loop tracks: the sequence is not trivial.
    assert np.max(np.abs(u)) > 0.1
    if precision == "f32":
        # f32 results are f32 values, and differ from the f64 ones.
        assert np.all(u.astype(np.float32).astype(np.float64) == u)
        u64 = _native.core_sequence(kind, params, "f64", y, r, DT)
        assert np.any(u64 != u)


@pytest.mark.parametrize("precision", ["f64", "f32"])
def test_update_many_equals_one_controller_per_channel(precision) -> None:
    kwargs = LAWS[1][1]
    n = 7
    many = esosmc.SlidingMode(dt=DT, channels=n, precision=precision, **kwargs)
    singles = [esosmc.SlidingMode(dt=DT, precision=precision, **kwargs) for _ in range(n)]
    rng = np.random.default_rng(1)
    for _ in range(200):
        y = rng.normal(size=n)
        r = rng.normal(size=n)
        dr = rng.normal(size=n)
        u = many.update_many(y, r, dr)
        want = [c.update(y[i], r[i], dr[i]) for i, c in enumerate(singles)]
        np.testing.assert_array_equal(u, want)
    assert many.channel_terms(3) == singles[3].terms


def test_terms_and_reset() -> None:
    c = esosmc.SlidingMode(dt=DT, **LAWS[1][1])
    assert c.terms == {}
    first = c.update(0.0, 1.0)
    assert c.terms["u"] == first
    assert set(c.terms) >= {"u", "u_bar", "s_hat", "sigma", "e_hat", "z", "xhat1", "xhat2", "xhat3"}
    second = c.update(0.0, 1.0)
    assert second != first
    c.reset()
    assert c.terms == {}
    assert c.update(0.0, 1.0) == first


def test_a_fault_leaves_the_state_as_it_was() -> None:
    a = esosmc.SlidingMode(dt=DT, **LAWS[0][1])
    b = esosmc.SlidingMode(dt=DT, **LAWS[0][1])
    a.update(0.1, 1.0)
    b.update(0.1, 1.0)
    with pytest.raises(esosmc.ControlFault, match="measurement is not finite"):
        a.update(float("nan"), 1.0)
    assert a.update(0.2, 1.0) == b.update(0.2, 1.0)
    many = esosmc.SlidingMode(dt=DT, channels=3, **LAWS[0][1])
    with pytest.raises(esosmc.ControlFault, match="channel 2"):
        many.update_many(np.array([0.0, 0.0, np.inf]), np.ones(3))
    assert many.channel_terms(0) == {}


def test_bad_configuration_raises_input_error() -> None:
    with pytest.raises(esosmc.InputError, match="must be greater than zero"):
        esosmc.SlidingMode(observer_bandwidth=-1.0, c1=5.0, k=50.0, dt=DT)
    with pytest.raises(esosmc.InputError, match="dt"):
        esosmc.Pid(kp=1.0, ki=0.0, kd=0.0, derivative_filter_s=0.01, dt=0.0)
    with pytest.raises(esosmc.InputError, match="precision"):
        esosmc.Adrc(observer_bandwidth=10.0, controller_bandwidth=2.0, dt=DT, precision="f16")
    with pytest.raises(esosmc.InputError, match="update_many"):
        esosmc.Adrc(observer_bandwidth=10.0, controller_bandwidth=2.0, dt=DT, channels=2).update(0.0, 1.0)
    with pytest.raises(esosmc.InputError, match="one value per channel"):
        esosmc.Adrc(observer_bandwidth=10.0, controller_bandwidth=2.0, dt=DT, channels=2).update_many(
            np.zeros(3), np.zeros(2)
        )
