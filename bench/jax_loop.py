"""The same fixed-gain closed loop as bench/numba_loop.py, as a JAX user writes it
(make bench-batch): one robot's period as a pure function, lax.fori_loop over the RK4
substeps, lax.scan over the periods, jax.vmap over the robots, jax.jit around it all,
float64 (jax_enable_x64).
"""
import math

import jax
import jax.numpy as jnp
from jax import lax

jax.config.update("jax_enable_x64", True)


def _wrap(a):
    return jnp.where((a > -math.pi) & (a <= math.pi), a,
                     jnp.where(jnp.fmod(a + math.pi, 2 * math.pi) <= 0, jnp.fmod(a + math.pi, 2 * math.pi) + 2 * math.pi,
                               jnp.fmod(a + math.pi, 2 * math.pi)) - math.pi)


def make_runner(periods, T, substeps, circle, gains, limits, pd, plant):
    """A jitted function: initial (robots, 5) -> (robots, 4) final x, y, theta and position IAE."""
    cx, cy, rad, speed, phi0, d = circle
    kx, ky, kth = gains
    v_max, w_max, a_max, al_max = limits
    kp, kd, tf, tau_max, keep = pd
    R, L, Mv, Mw, mcd, bv, bw = plant
    h = T / substeps

    def deriv(s, fv, fw):
        x, y, th, v, w = s
        return jnp.stack([v * jnp.cos(th), v * jnp.sin(th), w, (fv + mcd * w * w - bv * v) / Mv,
                          (fw - mcd * w * v - bw * w) / Mw])

    def period(carry, k):
        s, last, rate, last_e, iae = carry
        x, y, th, v, w = s
        t = k * T
        phi = phi0 + d * speed / rad * t
        xr, yr, thr = cx + rad * jnp.cos(phi), cy + rad * jnp.sin(phi), _wrap(phi + d * math.pi / 2)
        c, sn = jnp.cos(th), jnp.sin(th)
        ex, ey = c * (xr - x) + sn * (yr - y), -sn * (xr - x) + c * (yr - y)
        eth = _wrap(thr - th)
        iae = iae + jnp.hypot(ex, ey) * T
        cmd = jnp.stack([speed * jnp.cos(eth) + kx * ex, d * speed / rad + speed * (ky * ey + kth * jnp.sin(eth))])
        top, step = jnp.array([v_max, w_max]), jnp.array([a_max, al_max]) * T
        cmd = jnp.minimum(jnp.maximum(cmd, jnp.maximum(-top, last - step)), jnp.minimum(top, last + step))
        wheel = lambda vv, ww: jnp.stack([(vv + L * ww) / R, (vv - L * ww) / R])
        e = wheel(cmd[0], cmd[1]) - wheel(v, w)
        rate = jnp.where(k > 0, (tf * rate + (e - last_e)) / (tf + T), rate)
        tau = kp * e + kd * rate
        peak = jnp.max(jnp.abs(tau))
        saturated = tau * (tau_max / peak) if keep else jnp.clip(tau, -tau_max, tau_max)
        tau = jnp.where(peak > tau_max, saturated, tau)
        fv, fw = (tau[0] + tau[1]) / R, L * (tau[0] - tau[1]) / R

        def rk4(_, z):
            k1 = deriv(z, fv, fw)
            k2 = deriv(z + h / 2 * k1, fv, fw)
            k3 = deriv(z + h / 2 * k2, fv, fw)
            k4 = deriv(z + h * k3, fv, fw)
            return z + h / 6 * (k1 + 2 * (k2 + k3) + k4)

        s = lax.fori_loop(0, substeps, rk4, s)
        s = s.at[2].set(_wrap(s[2]))
        return (s, cmd, rate, e, iae), None

    def one(initial):
        carry = (initial, initial[3:5], jnp.zeros(2), jnp.zeros(2), jnp.zeros(()))
        (s, _, _, _, iae), _ = lax.scan(period, carry, jnp.arange(periods))
        return jnp.concatenate([s[:3], iae[None]])

    return jax.jit(jax.vmap(one))
