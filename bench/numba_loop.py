"""The fixed-gain closed loop on the circle, as a Numba user writes it (make bench-batch).

Kanayama's law with the speed and acceleration limits, the wheel PD with the
filtered derivative and curvature-keeping saturation, the plant by RK4 (10
substeps a period) on the closed-form reduced dynamics of docs/theory.md (section 3.3):

    M_v v' = (tau_R + tau_L)/R + m_c d w^2 - friction,   M_w w' = L (tau_R - tau_L)/R - m_c d w v - friction

One robot after another, scalar code in one @njit function. Returns, per
robot, the final pose and the position IAE, which bench/batch_bench.py
compares with backstep.simulate.
"""
import math

import numba
import numpy as np


@numba.njit(cache=True)
def _wrap(a):
    if -math.pi < a <= math.pi:
        return a
    a = np.fmod(a + math.pi, 2 * math.pi)  # numba has no math.fmod
    if a <= 0:
        a += 2 * math.pi
    return a - math.pi


@numba.njit(cache=True)
def run(initial, periods, T, substeps, circle, gains, limits, pd, plant):
    """initial: (robots, 5) [x, y, theta, v, omega]; circle: [cx, cy, r, speed, phi0, dir];
    gains: [kx, ky, kth]; limits: [v_max, w_max, a_max, alpha_max]; pd: [kp, kd, Tf, tau_max, keep];
    plant: [R, L, Mv, Mw, mcd, b_v, b_w] (b_*: friction terms). Returns (robots, 4): x, y, theta, IAE."""
    cx, cy, rad, speed, phi0, d = circle
    kx, ky, kth = gains
    kp, kd, tf, tau_max, keep = pd
    R, L, Mv, Mw, mcd, bv, bw = plant
    h = T / substeps
    out = np.empty((initial.shape[0], 4))
    for r in range(initial.shape[0]):
        x, y, th, v, w = initial[r]
        last_v, last_w = v, w
        rate0 = rate1 = last_e0 = last_e1 = 0.0
        iae = 0.0
        for k in range(periods):
            t = k * T
            phi = phi0 + d * speed / rad * t
            xr, yr, thr = cx + rad * math.cos(phi), cy + rad * math.sin(phi), _wrap(phi + d * math.pi / 2)
            c, s = math.cos(th), math.sin(th)
            ex, ey = c * (xr - x) + s * (yr - y), -s * (xr - x) + c * (yr - y)
            eth = _wrap(thr - th)
            iae += math.hypot(ex, ey) * T
            vc = speed * math.cos(eth) + kx * ex
            wc = d * speed / rad + speed * (ky * ey + kth * math.sin(eth))
            vc = min(max(vc, max(-limits[0], last_v - limits[2] * T)), min(limits[0], last_v + limits[2] * T))
            wc = min(max(wc, max(-limits[1], last_w - limits[3] * T)), min(limits[1], last_w + limits[3] * T))
            last_v, last_w = vc, wc
            e0 = (vc + L * wc) / R - (v + L * w) / R
            e1 = (vc - L * wc) / R - (v - L * w) / R
            if k > 0:
                rate0 = (tf * rate0 + (e0 - last_e0)) / (tf + T)
                rate1 = (tf * rate1 + (e1 - last_e1)) / (tf + T)
            last_e0, last_e1 = e0, e1
            t0, t1 = kp * e0 + kd * rate0, kp * e1 + kd * rate1
            peak = max(abs(t0), abs(t1))
            if peak > tau_max:
                if keep:
                    t0, t1 = t0 * tau_max / peak, t1 * tau_max / peak
                else:
                    t0, t1 = min(max(t0, -tau_max), tau_max), min(max(t1, -tau_max), tau_max)
            fv, fw = (t0 + t1) / R, L * (t0 - t1) / R
            for _ in range(substeps):
                # RK4 on [x, y, theta, v, w]
                k1 = (v * math.cos(th), v * math.sin(th), w, (fv + mcd * w * w - bv * v) / Mv, (fw - mcd * w * v - bw * w) / Mw)
                v2, w2, th2 = v + h / 2 * k1[3], w + h / 2 * k1[4], th + h / 2 * k1[2]
                k2 = (v2 * math.cos(th2), v2 * math.sin(th2), w2, (fv + mcd * w2 * w2 - bv * v2) / Mv, (fw - mcd * w2 * v2 - bw * w2) / Mw)
                v3, w3, th3 = v + h / 2 * k2[3], w + h / 2 * k2[4], th + h / 2 * k2[2]
                k3 = (v3 * math.cos(th3), v3 * math.sin(th3), w3, (fv + mcd * w3 * w3 - bv * v3) / Mv, (fw - mcd * w3 * v3 - bw * w3) / Mw)
                v4, w4, th4 = v + h * k3[3], w + h * k3[4], th + h * k3[2]
                k4 = (v4 * math.cos(th4), v4 * math.sin(th4), w4, (fv + mcd * w4 * w4 - bv * v4) / Mv, (fw - mcd * w4 * v4 - bw * w4) / Mw)
                x += h / 6 * (k1[0] + 2 * (k2[0] + k3[0]) + k4[0])
                y += h / 6 * (k1[1] + 2 * (k2[1] + k3[1]) + k4[1])
                th += h / 6 * (k1[2] + 2 * (k2[2] + k3[2]) + k4[2])
                v += h / 6 * (k1[3] + 2 * (k2[3] + k3[3]) + k4[3])
                w += h / 6 * (k1[4] + 2 * (k2[4] + k3[4]) + k4[4])
            th = _wrap(th)
        out[r, 0], out[r, 1], out[r, 2], out[r, 3] = x, y, th, iae
    return out
