"""ESO-based SMC / PIDSMC closed loop (Abbasi & Lee 2023) as scipy.integrate.solve_ivp
right-hand sides, for benchmarking against the Rust implementation.

Cases
-----
case1 : single channel, r = 1 (dr = ddr = 0), d = 0,                T = 10 s
case4 : single channel, r = 0, d = 50 sin(9 t) (t < 5), 50 sin(24 t) (t >= 5), T = 10 s
arm   : planar RR arm in a vertical plane, one ESO + sliding law per joint,
        quintic references 0 -> (pi/2, pi/3) over 0..4 s then held,     T = 10 s

Single channel plant: x1' = x2, x2' = b u + 5 x2 cos(x1) + d(t), b = 1.
Controller (per channel), with l1 = 3 a eps_o, l2 = 3 a^2 eps_o, l3 = a^3 eps_o:
    sigma = sat(y - xh1, eps_o),  e_hat = xh1 - r
    s_hat = xh2 + l1 sigma - dr + c1 e_hat + c2 z
    u_bar = -K sat(s_hat, eps_c) - (l2 + c1 l1) sigma + ddr - c1 (xh2 - dr) - c2 e_hat
    u     = (u_bar - xh3) / b0
    xh1' = xh2 + l1 sigma, xh2' = xh3 + l2 sigma + b0 u, xh3' = l3 sigma, z' = e_hat (PID)
For SMC c2 = 0 and z is held at 0 (its derivative is 0 and it is not used).

Segments (so that no solver step straddles a discontinuity of the RHS in t):
  case1: [0, 10] in one segment.
  case4: [0, 5] and [5, 10] (the disturbance switches frequency at t = 5).
  arm  : [0, 4] and [4, 10]. The quintic reference is C2 at t = 4 (r, dr, ddr are
         continuous), but the control law uses ddr, whose derivative (the jerk of the
         reference) jumps from 60*goal/64 to 0 there, so the RHS is only C0 in t at
         t = 4. Splitting costs one extra initial step and keeps the high-order methods
         from losing accuracy on that kink, so we split.
Each segment's RHS is specialised (no branching on t inside the RHS).

Output samples: t_k = k * 0.001, k = 0..N (N = T / 0.001), dense output of the
solver (t_eval). Metric: mean / max / rms over samples of |x1(t_k) - r(t_k)| in degrees.

RHS code is plain Python on floats (math, not numpy) for speed: y.tolist() is
unpacked into Python floats and a list is returned.

CLI:  python closed_loop.py [case] [controller] [method] [rtol] [atol]
      e.g. python closed_loop.py case4 pidsmc DOP853 1e-10 1e-13
"""

import json
import math
import sys

import numpy as np
from scipy.integrate import solve_ivp

SAMPLE_DT = 0.001
T_END = 10.0
TO_DEG = 180.0 / math.pi

# ---------------------------------------------------------------- parameters

# Table 1, single channel
CHANNEL = dict(a=15.0, K=50.0, eps_o=1.0, eps_c=1.0, c1=5.0, b0=1.0)
C2_PIDSMC = 2.5

# two-link arm, per joint
ARM_JOINTS = (
    dict(a=20.0, K=100.0, eps_o=1.0, eps_c=1.0, c1=10.0, b0=1.0),
    dict(a=18.0, K=88.0, eps_o=1.0, eps_c=1.0, c1=5.0, b0=1.0),
)
ARM_GOALS = (math.pi / 2.0, math.pi / 3.0)
ARM_T_RAMP = 4.0
ARM = dict(m1=2.0, m2=1.5, L1=0.5, L2=0.4, g=9.81)

CONTROLLERS = ("pidsmc", "smc")


def _gains(p, controller):
    a, eo = p["a"], p["eps_o"]
    l1 = 3.0 * a * eo
    l2 = 3.0 * a * a * eo
    l3 = a * a * a * eo
    c2 = C2_PIDSMC if controller == "pidsmc" else 0.0
    return l1, l2, l3, eo, p["K"], p["eps_c"], p["c1"], c2, p["b0"]


# ------------------------------------------------------------ single channel


def make_channel_rhs(controller, r=0.0, dr=0.0, ddr=0.0, d_amp=0.0, d_w=0.0):
    """RHS for state [x1, x2, xh1, xh2, xh3, z] with a constant reference
    (r, dr, ddr) and disturbance d(t) = d_amp sin(d_w t)."""
    l1, l2, l3, eo, K, ec, c1, c2, b0 = _gains(CHANNEL, controller)
    k_sig = l2 + c1 * l1
    pid = controller == "pidsmc"
    sin, cos = math.sin, math.cos
    has_d = d_amp != 0.0

    def rhs(t, y):
        x1, x2, xh1, xh2, xh3, z = y.tolist()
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
        acc = u + 5.0 * x2 * cos(x1)
        if has_d:
            acc += d_amp * sin(d_w * t)
        return [
            x2,
            acc,
            xh2 + l1 * sigma,
            xh3 + l2 * sigma + b0 * u,
            l3 * sigma,
            e_hat if pid else 0.0,
        ]

    return rhs


# -------------------------------------------------------------- two-link arm


def make_arm_rhs(controller, ramp):
    """RHS for the arm, state
    [q1, q2, dq1, dq2, xh1_1, xh2_1, xh3_1, z_1, xh1_2, xh2_2, xh3_2, z_2].
    ramp=True: quintic reference segment (t in [0, 4]); False: held at the goals."""
    l1a, l2a, l3a, eoa, Ka, eca, c1a, c2a, b0a = _gains(ARM_JOINTS[0], controller)
    l1b, l2b, l3b, eob, Kb, ecb, c1b, c2b, b0b = _gains(ARM_JOINTS[1], controller)
    ksa = l2a + c1a * l1a
    ksb = l2b + c1b * l1b
    pid = controller == "pidsmc"
    ga, gb = ARM_GOALS
    Tr = ARM_T_RAMP
    inv_T = 1.0 / Tr
    m1, m2, L1, L2, g = ARM["m1"], ARM["m2"], ARM["L1"], ARM["L2"], ARM["g"]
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
    sin, cos = math.sin, math.cos

    def rhs(t, y):
        (q1, q2, w1, w2, a1, a2, a3, za, b1, b2, b3, zb) = y.tolist()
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
        # joint 1 controller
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
        # joint 2 controller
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
        # arm dynamics, q'' = M^-1 (tau - C q' - G)
        c2q = cos(q2)
        h = hc * sin(q2)
        M11 = M11c + M11v * c2q
        M12 = M12c + M12v * c2q
        c12 = cos(q1 + q2)
        rhs1 = ua - (h * w2 * w1 + h * (w1 + w2) * w2) - (G1c * cos(q1) + G2c * c12)
        rhs2 = ub - (-h * w1 * w1) - G2c * c12
        det = M11 * M22 - M12 * M12
        dd1 = (M22 * rhs1 - M12 * rhs2) / det
        dd2 = (M11 * rhs2 - M12 * rhs1) / det
        return [
            w1, w2, dd1, dd2,
            a2 + l1a * sga, a3 + l2a * sga + b0a * ua, l3a * sga, ea if pid else 0.0,
            b2 + l1b * sgb, b3 + l2b * sgb + b0b * ub, l3b * sgb, eb if pid else 0.0,
        ]

    return rhs


def arm_reference(t):
    """Reference angles (rad) at the sample times t (numpy array), shape (2, n)."""
    s = np.minimum(t / ARM_T_RAMP, 1.0)
    p = s**3 * (10.0 - 15.0 * s + 6.0 * s * s)
    p = np.where(t < ARM_T_RAMP, p, 1.0)
    return np.vstack([ARM_GOALS[0] * p, ARM_GOALS[1] * p])


# ------------------------------------------------------------------- driver


def segments(case, controller):
    """List of (t0, t1, rhs) and the state dimension."""
    if case == "case1":
        return [(0.0, T_END, make_channel_rhs(controller, r=1.0))], 6
    if case == "case4":
        return [
            (0.0, 5.0, make_channel_rhs(controller, d_amp=50.0, d_w=9.0)),
            (5.0, T_END, make_channel_rhs(controller, d_amp=50.0, d_w=24.0)),
        ], 6
    if case == "arm":
        return [
            (0.0, ARM_T_RAMP, make_arm_rhs(controller, ramp=True)),
            (ARM_T_RAMP, T_END, make_arm_rhs(controller, ramp=False)),
        ], 12
    raise ValueError(case)


def simulate(case, controller="pidsmc", method="DOP853", rtol=1e-10, atol=1e-13):
    """Integrate one case; returns (t_samples, y_samples (n_state, n), nfev)."""
    n = int(round(T_END / SAMPLE_DT))
    t_all = np.arange(n + 1) * SAMPLE_DT  # t_k = k * 0.001
    segs, nx = segments(case, controller)
    y0 = np.zeros(nx)
    ys = []
    nfev = 0
    k0 = 0
    for i, (ta, tb, fun) in enumerate(segs):
        last = i == len(segs) - 1
        # samples with ta <= t_k <= tb (the boundary sample belongs to the earlier segment)
        k1 = n + 1 if last else int(round(tb / SAMPLE_DT)) + 1
        te = t_all[k0:k1].copy()
        te[-1] = min(te[-1], tb)  # guard against k*0.001 exceeding tb by an ulp
        sol = solve_ivp(fun, (ta, tb), y0, method=method, rtol=rtol, atol=atol,
                        t_eval=te, dense_output=not last)
        if sol.status != 0:
            raise RuntimeError(f"{case} {controller} {method} rtol={rtol}: {sol.message}")
        nfev += sol.nfev
        ys.append(sol.y)
        if not last:
            y0 = sol.sol(tb)  # state at the segment end
        k0 = k1
    return t_all, np.hstack(ys), nfev


def metrics(case, t, y):
    """Error metrics in degrees. For the arm, mean/max/rms are averages of the
    per-joint values (per-joint values under 'joints')."""
    if case == "arm":
        r = arm_reference(t)
        joints = []
        for j in range(2):
            e = np.abs(y[j] - r[j]) * TO_DEG
            joints.append(dict(mean_abs_error_deg=float(e.mean()),
                               max_abs_error_deg=float(e.max()),
                               rms_error_deg=float(np.sqrt(np.mean(e * e)))))
        out = {k: 0.5 * (joints[0][k] + joints[1][k]) for k in joints[0]}
        out["joints"] = joints
        out["samples"] = int(t.size)
        return out
    r = 1.0 if case == "case1" else 0.0
    e = np.abs(y[0] - r) * TO_DEG
    return dict(mean_abs_error_deg=float(e.mean()), max_abs_error_deg=float(e.max()),
                rms_error_deg=float(np.sqrt(np.mean(e * e))), samples=int(t.size))


def main(argv):
    case = argv[1] if len(argv) > 1 else "case1"
    controller = argv[2] if len(argv) > 2 else "pidsmc"
    method = argv[3] if len(argv) > 3 else "DOP853"
    rtol = float(argv[4]) if len(argv) > 4 else 1e-10
    atol = float(argv[5]) if len(argv) > 5 else rtol * 1e-3
    import time
    t0 = time.perf_counter()
    t, y, nfev = simulate(case, controller, method, rtol, atol)
    wall = time.perf_counter() - t0
    m = metrics(case, t, y)
    m.update(case=case, controller=controller, method=method, rtol=rtol, atol=atol,
             nfev=nfev, wall_s=wall)
    print(json.dumps(m))


if __name__ == "__main__":
    main(sys.argv)
