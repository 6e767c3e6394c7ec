"""The ESO-SMC / PIDSMC closed loops of closed_loop.py, jitted with numba, and a
numba Dormand-Prince 5(4) loop with dense output and the tracking metric
accumulated in the loop: what a performance-minded Python user would write in an
afternoon instead of calling solve_ivp.

Right-hand sides
----------------
`problem(case, controller)` returns a `Problem`: the jitted right-hand side
`rhs(t, y, seg, out)` (writes y' into `out`, allocates nothing; `seg` is the
index of the time segment, as in closed_loop.segments: case 4 switches its
disturbance's frequency at t = 5, the arm ends its quintic references at t = 4),
the jitted reference `reference(t, j)` of the controlled position j, the indices
of the controlled positions in the state, the state dimension and the segment
ends. The arithmetic is closed_loop.py's, operation by operation (same
parameters, same saturations, same plant); the parameters are frozen into each
jitted closure as compile-time constants.

`odeint_rhs(problem, seg)` wraps one segment's right-hand side as a jitted
`f(t, y) -> new array`, the callable `scipy.integrate.odeint(..., tfirst=True)`
takes: odeint accepts any Python callable and a numba `@njit` dispatcher is one
(odeint has no LowLevelCallable interface, so `numba.cfunc` cannot be used with
it); each call still crosses from Fortran to Python to the compiled function.

The integrator
--------------
`dopri5_tracking(...)`: Dormand-Prince 5(4) (the coefficients of Hairer, Norsett
& Wanner, Solving ODEs I, and their DOPRI5 code), FSAL, with

* the error norm of DOPRI5 (RMS over the components of the embedded error
  scaled by atol + rtol * max(|y_n|, |y_n+1|));
* DOPRI5's PI step-size control (beta = 0.04, safety 0.9, factor in [0.2, 10],
  no growth right after a rejection);
* DOPRI5's initial step guess (HINIT);
* each segment integrated to its end exactly (the last step is shortened),
  the first stage of the next segment evaluated with that segment's right-hand
  side, the step size carried over;
* at each accepted step, the samples t_k = k * 0.001 inside it from DOPRI5's
  fourth-order dense output (CONTD5), for the controlled positions only, and
  |position - reference| accumulated into per-position sums, maxima and sums of
  squares (no time series is stored);
* the evaluations counted (1 per segment start, 1 extra for HINIT, 6 per step).

`run(problem, rtol, atol)` returns the metrics in degrees as closed_loop.metrics
does (the arm: each metric averaged over the two joints) and the counts.

Check:  /tmp/benchenv/bin/python bench/python/numba_dopri.py
        runs each case at rtol = 1e-12 (atol = 1e-15) against the reference in
        scipy_results.json (scipy DOP853 at rtol = atol = 1e-13) and fails
        (exit 1) if the relative difference of mean |e| exceeds 1e-9.
"""

import json
import math
import os
import sys
from collections import namedtuple

import numpy as np
from numba import njit

import closed_loop as cl

Problem = namedtuple("Problem", "case controller rhs reference pos n seg_ends")

# --------------------------------------------------------------- right-hand sides


def _channel_segment(controller, r, d_amp, d_w):
    """The single-channel loop of closed_loop.make_channel_rhs for one segment, as
    plain scalar arithmetic: returns the six derivatives."""
    l1, l2, l3, eo, K, ec, c1, c2, b0 = cl._gains(cl.CHANNEL, controller)
    k_sig = l2 + c1 * l1
    pid = controller == "pidsmc"
    has_d = d_amp != 0.0
    dr = 0.0
    ddr = 0.0

    @njit(inline="always")
    def seg_rhs(t, y, out):
        x1, x2, xh1, xh2, xh3, z = y[0], y[1], y[2], y[3], y[4], y[5]
        q = (x1 - xh1) / eo
        sigma = 1.0 if q > 1.0 else (-1.0 if q < -1.0 else q)
        e_hat = xh1 - r
        s_hat = xh2 + l1 * sigma - dr + c1 * e_hat
        if pid:
            s_hat += c2 * z
        q = s_hat / ec
        ss = 1.0 if q > 1.0 else (-1.0 if q < -1.0 else q)
        u_bar = -K * ss - k_sig * sigma + ddr - c1 * (xh2 - dr) - c2 * e_hat
        u = (u_bar - xh3) / b0
        acc = u + 5.0 * x2 * math.cos(x1)
        if has_d:
            acc += d_amp * math.sin(d_w * t)
        out[0] = x2
        out[1] = acc
        out[2] = xh2 + l1 * sigma
        out[3] = xh3 + l2 * sigma + b0 * u
        out[4] = l3 * sigma
        out[5] = e_hat if pid else 0.0

    return seg_rhs


def _arm_segment(controller, ramp):
    """The arm of closed_loop.make_arm_rhs for one segment (ramp: t in [0, 4])."""
    l1a, l2a, l3a, eoa, Ka, eca, c1a, c2a, b0a = cl._gains(cl.ARM_JOINTS[0], controller)
    l1b, l2b, l3b, eob, Kb, ecb, c1b, c2b, b0b = cl._gains(cl.ARM_JOINTS[1], controller)
    ksa = l2a + c1a * l1a
    ksb = l2b + c1b * l1b
    pid = controller == "pidsmc"
    ga, gb = cl.ARM_GOALS
    inv_T = 1.0 / cl.ARM_T_RAMP
    m1, m2, L1, L2, g = (cl.ARM[k] for k in ("m1", "m2", "L1", "L2", "g"))
    lc1, lc2 = L1 / 2.0, L2 / 2.0
    I1, I2 = m1 * L1 * L1 / 12.0, m2 * L2 * L2 / 12.0
    M11c = m1 * lc1 * lc1 + I1 + m2 * (L1 * L1 + lc2 * lc2) + I2
    M11v = 2.0 * m2 * L1 * lc2
    M12c = m2 * lc2 * lc2 + I2
    M12v = m2 * L1 * lc2
    M22 = m2 * lc2 * lc2 + I2
    hc = -m2 * L1 * lc2
    G1c = (m1 * lc1 + m2 * L1) * g
    G2c = m2 * lc2 * g

    @njit(inline="always")
    def seg_rhs(t, y, out):
        q1, q2, w1, w2 = y[0], y[1], y[2], y[3]
        a1, a2, a3, za = y[4], y[5], y[6], y[7]
        b1, b2, b3, zb = y[8], y[9], y[10], y[11]
        if ramp:
            s = t * inv_T
            s2 = s * s
            s3 = s2 * s
            p = s3 * (10.0 - 15.0 * s + 6.0 * s2)
            dp = s2 * (30.0 - 60.0 * s + 30.0 * s2) * inv_T
            ddp = s * (60.0 - 180.0 * s + 120.0 * s2) * inv_T * inv_T
            ra, dra, ddra = ga * p, ga * dp, ga * ddp
            rb, drb, ddrb = gb * p, gb * dp, gb * ddp
        else:
            ra, dra, ddra = ga, 0.0, 0.0
            rb, drb, ddrb = gb, 0.0, 0.0
        q = (q1 - a1) / eoa
        sga = 1.0 if q > 1.0 else (-1.0 if q < -1.0 else q)
        ea = a1 - ra
        sh = a2 + l1a * sga - dra + c1a * ea
        if pid:
            sh += c2a * za
        q = sh / eca
        ss = 1.0 if q > 1.0 else (-1.0 if q < -1.0 else q)
        ubar = -Ka * ss - ksa * sga + ddra - c1a * (a2 - dra) - c2a * ea
        ua = (ubar - a3) / b0a
        q = (q2 - b1) / eob
        sgb = 1.0 if q > 1.0 else (-1.0 if q < -1.0 else q)
        eb = b1 - rb
        sh = b2 + l1b * sgb - drb + c1b * eb
        if pid:
            sh += c2b * zb
        q = sh / ecb
        ss = 1.0 if q > 1.0 else (-1.0 if q < -1.0 else q)
        ubar = -Kb * ss - ksb * sgb + ddrb - c1b * (b2 - drb) - c2b * eb
        ub = (ubar - b3) / b0b
        c2q = math.cos(q2)
        h = hc * math.sin(q2)
        M11 = M11c + M11v * c2q
        M12 = M12c + M12v * c2q
        c12 = math.cos(q1 + q2)
        rhs1 = ua - (h * w2 * w1 + h * (w1 + w2) * w2) - (G1c * math.cos(q1) + G2c * c12)
        rhs2 = ub - (-h * w1 * w1) - G2c * c12
        det = M11 * M22 - M12 * M12
        out[0] = w1
        out[1] = w2
        out[2] = (M22 * rhs1 - M12 * rhs2) / det
        out[3] = (M11 * rhs2 - M12 * rhs1) / det
        out[4] = a2 + l1a * sga
        out[5] = a3 + l2a * sga + b0a * ua
        out[6] = l3a * sga
        out[7] = ea if pid else 0.0
        out[8] = b2 + l1b * sgb
        out[9] = b3 + l2b * sgb + b0b * ub
        out[10] = l3b * sgb
        out[11] = eb if pid else 0.0

    return seg_rhs


def _two_segments(first, second):
    @njit
    def rhs(t, y, seg, out):
        if seg == 0:
            first(t, y, out)
        else:
            second(t, y, out)

    return rhs


def _one_segment(only):
    @njit
    def rhs(t, y, seg, out):
        only(t, y, out)

    return rhs


@njit
def _reference_case1(t, j):
    return 1.0


@njit
def _reference_zero(t, j):
    return 0.0


_GA, _GB = cl.ARM_GOALS
_T_RAMP = cl.ARM_T_RAMP


@njit
def _reference_arm(t, j):
    goal = _GA if j == 0 else _GB
    if t >= _T_RAMP:
        return goal
    s = t / _T_RAMP
    return goal * s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


def problem(case, controller="pidsmc"):
    """The jitted closed loop of one case (see the module docstring)."""
    if case == "case1":
        rhs = _one_segment(_channel_segment(controller, 1.0, 0.0, 0.0))
        return Problem(case, controller, rhs, _reference_case1, np.array([0]), 6,
                       np.array([cl.T_END]))
    if case == "case4":
        rhs = _two_segments(_channel_segment(controller, 0.0, 50.0, 9.0),
                            _channel_segment(controller, 0.0, 50.0, 24.0))
        return Problem(case, controller, rhs, _reference_zero, np.array([0]), 6,
                       np.array([5.0, cl.T_END]))
    if case == "arm":
        rhs = _two_segments(_arm_segment(controller, True), _arm_segment(controller, False))
        return Problem(case, controller, rhs, _reference_arm, np.array([0, 1]), 12,
                       np.array([cl.ARM_T_RAMP, cl.T_END]))
    raise ValueError(case)


def odeint_rhs(prob, seg):
    """Segment `seg` of the problem as `f(t, y) -> y'` (a new array), for
    scipy.integrate.odeint(..., tfirst=True)."""
    rhs, n = prob.rhs, prob.n

    @njit
    def f(t, y):
        out = np.empty(n)
        rhs(t, y, seg, out)
        return out

    return f


# ------------------------------------------------------------------ integrator

# Dormand-Prince 5(4): nodes, stages, 5th-order weights (= row 7), error weights
C2, C3, C4, C5 = 0.2, 0.3, 0.8, 8.0 / 9.0
A21 = 0.2
A31, A32 = 3.0 / 40.0, 9.0 / 40.0
A41, A42, A43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
A51, A52, A53, A54 = 19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0
A61, A62, A63, A64, A65 = (9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0,
                           -5103.0 / 18656.0)
A71, A73, A74, A75, A76 = (35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0,
                           11.0 / 84.0)
E1, E3, E4, E5, E6, E7 = (71.0 / 57600.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0,
                          22.0 / 525.0, -1.0 / 40.0)
# dense output (DOPRI5's CONTD5)
D1, D3, D4, D5, D6, D7 = (-12715105075.0 / 11282082432.0, 87487479700.0 / 32700410799.0,
                          -10690763975.0 / 1880347072.0, 701980252875.0 / 199316789632.0,
                          -1453857185.0 / 822651844.0, 69997945.0 / 29380423.0)
SAFE, BETA, FAC_MIN, FAC_MAX = 0.9, 0.04, 0.2, 10.0
EXPO1 = 0.2 - BETA * 0.75


@njit
def _hinit(rhs, t, y, f0, seg, rtol, atol, hmax, y1, f1):
    """DOPRI5's initial step guess (one extra evaluation)."""
    n = y.size
    dnf = 0.0
    dny = 0.0
    for i in range(n):
        sk = atol + rtol * abs(y[i])
        dnf += (f0[i] / sk) ** 2
        dny += (y[i] / sk) ** 2
    if dnf <= 1e-10 or dny <= 1e-10:
        h = 1e-6
    else:
        h = math.sqrt(dny / dnf) * 0.01
    h = min(h, hmax)
    for i in range(n):
        y1[i] = y[i] + h * f0[i]
    rhs(t + h, y1, seg, f1)
    der2 = 0.0
    for i in range(n):
        sk = atol + rtol * abs(y[i])
        der2 += ((f1[i] - f0[i]) / sk) ** 2
    der2 = math.sqrt(der2) / h
    der12 = max(abs(der2), math.sqrt(dnf))
    if der12 <= 1e-15:
        h1 = max(1e-6, abs(h) * 1e-3)
    else:
        h1 = (0.01 / der12) ** 0.2
    return min(100.0 * h, h1, hmax)


@njit
def dopri5_tracking(rhs, reference, pos, y0, seg_ends, rtol, atol, sample_dt, n_samples):
    """Integrate over the segments, accumulating |position - reference| at the
    samples t_k = k * sample_dt, k = 0 .. n_samples - 1.

    Returns (sum_abs, max_abs, sum_sq) per controlled position (radians) and
    (evaluations, accepted steps, rejected steps)."""
    n = y0.size
    npos = pos.size
    y = y0.copy()
    ynew = np.empty(n)
    yt = np.empty(n)
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    k5 = np.empty(n)
    k6 = np.empty(n)
    k7 = np.empty(n)
    sum_abs = np.zeros(npos)
    max_abs = np.zeros(npos)
    sum_sq = np.zeros(npos)
    rc1 = np.empty(npos)
    rc2 = np.empty(npos)
    rc3 = np.empty(npos)
    rc4 = np.empty(npos)
    rc5 = np.empty(npos)
    nfev = 0
    steps = 0
    rejected = 0
    t = 0.0
    h = 0.0
    facold = 1e-4
    # the sample at t = 0 is the initial state
    for j in range(npos):
        e = abs(y[pos[j]] - reference(0.0, j))
        sum_abs[j] += e
        max_abs[j] = max(max_abs[j], e)
        sum_sq[j] += e * e
    k = 1
    nseg = seg_ends.size
    for s in range(nseg):
        tb = seg_ends[s]
        k_end = n_samples - 1 if s == nseg - 1 else int(round(tb / sample_dt))
        hmax = tb - t
        rhs(t, y, s, k1)
        nfev += 1
        if s == 0:
            h = _hinit(rhs, t, y, k1, s, rtol, atol, hmax, yt, k2)
            nfev += 1
        reject = False
        last = False
        while not last:
            if t + 1.01 * h >= tb:
                h = tb - t
                last = True
            for i in range(n):
                yt[i] = y[i] + h * A21 * k1[i]
            rhs(t + C2 * h, yt, s, k2)
            for i in range(n):
                yt[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i])
            rhs(t + C3 * h, yt, s, k3)
            for i in range(n):
                yt[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i])
            rhs(t + C4 * h, yt, s, k4)
            for i in range(n):
                yt[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
            rhs(t + C5 * h, yt, s, k5)
            for i in range(n):
                yt[i] = y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i]
                                    + A65 * k5[i])
            tn = tb if last else t + h
            rhs(tn, yt, s, k6)
            for i in range(n):
                ynew[i] = y[i] + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i]
                                      + A76 * k6[i])
            rhs(tn, ynew, s, k7)
            nfev += 6
            err = 0.0
            for i in range(n):
                sk = atol + rtol * max(abs(y[i]), abs(ynew[i]))
                ei = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i]
                          + E7 * k7[i])
                err += (ei / sk) ** 2
            err = math.sqrt(err / n)
            fac11 = err ** EXPO1
            fac = fac11 / facold ** BETA
            fac = max(1.0 / FAC_MAX, min(1.0 / FAC_MIN, fac / SAFE))
            hnew = h / fac
            if err <= 1.0:
                facold = max(err, 1e-4)
                steps += 1
                # samples in (t, tn]; at the segment's end, every sample up to k_end
                if k <= k_end and (k * sample_dt <= tn or last):
                    # DOPRI5's CONTD5 coefficients, once per step, positions only
                    for j in range(npos):
                        i = pos[j]
                        ydiff = ynew[i] - y[i]
                        bspl = h * k1[i] - ydiff
                        rc1[j] = y[i]
                        rc2[j] = ydiff
                        rc3[j] = bspl
                        rc4[j] = ydiff - h * k7[i] - bspl
                        rc5[j] = h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i]
                                      + D6 * k6[i] + D7 * k7[i])
                    inv_h = 1.0 / h
                    while k <= k_end and (k * sample_dt <= tn or last):
                        tk = k * sample_dt
                        theta = (tk - t) * inv_h
                        if theta > 1.0:
                            theta = 1.0
                        theta1 = 1.0 - theta
                        for j in range(npos):
                            yk = rc1[j] + theta * (rc2[j] + theta1 * (
                                rc3[j] + theta * (rc4[j] + theta1 * rc5[j])))
                            e = abs(yk - reference(tk, j))
                            sum_abs[j] += e
                            if e > max_abs[j]:
                                max_abs[j] = e
                            sum_sq[j] += e * e
                        k += 1
                for i in range(n):
                    y[i] = ynew[i]
                    k1[i] = k7[i]
                t = tn
                if hnew > hmax:
                    hnew = hmax
                if reject:
                    hnew = min(hnew, h)
                reject = False
            else:
                hnew = h / min(1.0 / FAC_MIN, fac11 / SAFE)
                reject = True
                rejected += 1
                last = False
                if not math.isfinite(hnew) or hnew <= 1e-14 * max(1.0, abs(t)):
                    return sum_abs, max_abs, sum_sq, -1, steps, rejected
            h = hnew
    return sum_abs, max_abs, sum_sq, nfev, steps, rejected


def run(prob, rtol, atol):
    """One run; the metrics in degrees (the arm: averaged over the joints)."""
    n_samples = int(round(cl.T_END / cl.SAMPLE_DT)) + 1
    sa, mx, sq, nfev, steps, rejected = dopri5_tracking(
        prob.rhs, prob.reference, prob.pos, np.zeros(prob.n), prob.seg_ends, rtol, atol,
        cl.SAMPLE_DT, n_samples)
    if nfev < 0:
        raise RuntimeError(f"{prob.case} rtol={rtol}: step size underflow")
    mean = sa / n_samples * cl.TO_DEG
    rms = np.sqrt(sq / n_samples) * cl.TO_DEG
    mx = mx * cl.TO_DEG
    return dict(mean_abs_error_deg=float(mean.mean()), max_abs_error_deg=float(mx.mean()),
                rms_error_deg=float(rms.mean()), samples=n_samples, nfev=int(nfev),
                steps=int(steps), rejected=int(rejected))


def main():
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "scipy_results.json")
    with open(path) as f:
        scipy = json.load(f)
    worst = 0.0
    for case in ("case1", "case4", "arm"):
        for controller in cl.CONTROLLERS:
            ref = scipy[case]["reference"][controller]["mean_abs_error_deg"]
            m = run(problem(case, controller), 1e-12, 1e-15)
            d = abs(m["mean_abs_error_deg"] - ref) / abs(ref)
            worst = max(worst, d)
            print(f"{case} {controller}: numba dopri5 rtol 1e-12 mean|e| = "
                  f"{m['mean_abs_error_deg']!r} deg, reference {ref!r}, relative difference "
                  f"{d:.2e}, {m['nfev']} evaluations, {m['steps']} steps, "
                  f"{m['rejected']} rejected")
    ok = worst <= 1e-9
    print(f"largest relative difference {worst:.2e} ({'OK' if ok else 'FAILED'}: must be <= 1e-9)")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
