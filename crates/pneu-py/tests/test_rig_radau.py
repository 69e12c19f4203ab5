"""An independent check of the simulated rig's integration (issue 19).

The equations of one axis of the Rust rig (docs/model.md §2.3-§2.7) are
written again here in NumPy: ideal-gas chambers with mass and pressure
states (T = p V / (m R)), wall heat transfer h S (T_s - T), the ISO 6358
orifice law with its laminar branch (flow from the true upstream side at its
temperature), the valve map with leakage of the closed paths, the spool's
2nd-order dynamics, viscous + Stribeck friction while sliding. They are
integrated with SciPy's implicit Radau IIA (order 5) at a tight tolerance,
period by period with the same held commands, over an interval in which the
piston slides without stopping (the stick-slip switching is not modelled
here; an event stops the integration if the velocity reaches zero, and the
test asserts it does not). The start state is the Rust rig's at the start
of the interval, the parameters are read from its configuration.

Measured (2026-12), over 0.3 s of sliding (maxima over the periods): the
default rig (W-method, 3 sub-steps of 1/3 ms per period) is within 4.1 um
and 4.3 Pa of Radau; at 1/6 ms within 1.03 um and 1.08 Pa (4x closer for
half the step: order 2), at 25 us within 0.024 um and 0.025 Pa.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import pneu

scipy_integrate = pytest.importorskip("scipy.integrate")

TS = 1e-3


def command(k: int) -> tuple[float, float]:
    """Smooth open-loop commands (V) for period k."""
    t = k * TS
    return (
        5.0 + 1.2 * math.sin(2.0 * math.pi * 0.8 * t),
        5.0 - 1.0 * math.sin(2.0 * math.pi * 1.1 * t),
    )


class Axis:
    """One axis of the rig's physics, from a `pneu.RigConfig` (axis `i`)."""

    def __init__(self, cfg: pneu.RigConfig, i: int) -> None:
        m = cfg.model
        self.area = m.area
        self.bore = m.bore
        self.half = 0.5 * m.stroke
        self.va0 = m.dead_volume_a
        self.vb0 = m.dead_volume_b
        self.h = m.heat_transfer
        self.ps = m.supply_pressure
        self.gamma = m.gamma
        self.r = m.r
        self.ts = m.t_supply
        self.p0 = m.p_exhaust
        self.pr = m.critical_ratio
        self.lam = m.laminar_ratio
        offsets, areas = m.valve_table
        self.offsets = np.asarray(offsets, dtype=float)
        self.areas = np.asarray(areas, dtype=float) * float(cfg.valve_gain[i])
        self.centre = m.valve_centre
        self.mass = float(cfg.mass[i])
        self.b = float(cfg.viscous[i])
        self.fc = float(cfg.coulomb[i])
        self.fs = float(cfg.stiction[i])
        self.vs = float(cfg.stribeck_velocity[i])
        self.wn = 2.0 * math.pi * float(cfg.valve_frequency[i])
        self.zeta = float(cfg.valve_damping[i])
        g = self.gamma
        self.c1 = math.sqrt(g / self.r * (2.0 / (g + 1.0)) ** ((g + 1.0) / (g - 1.0)))
        q = (self.lam - self.pr) / (1.0 - self.pr)
        self.laminar_slope = math.sqrt(max(1.0 - q * q, 0.0)) / (1.0 - self.lam)

    def forward(self, pu: float, pd: float, tu: float) -> float:
        """Mass flux per unit area for pu >= pd (choked, ellipse, laminar)."""
        choked = self.c1 * pu / math.sqrt(tu)
        ratio = pd / pu
        if ratio <= self.pr:
            return choked
        if ratio <= self.lam:
            q = (ratio - self.pr) / (1.0 - self.pr)
            return choked * math.sqrt(max(1.0 - q * q, 0.0))
        return choked * self.laminar_slope * (1.0 - ratio)

    def flux(self, p1: float, t1: float, p2: float, t2: float) -> float:
        """From node 1 to node 2, upstream temperature."""
        if p2 > p1:
            return -self.forward(p2, p1, t2)
        return self.forward(p1, p2, t1)

    def opening(self, offset: float) -> float:
        return float(np.interp(abs(offset), self.offsets, self.areas))

    def ports(self, spool: float) -> tuple[float, float, float, float]:
        """(supply->a, a->exhaust, supply->b, b->exhaust) areas."""
        du = spool - self.centre
        leak = self.areas[0]
        open_ = self.opening(du)
        if du > 0.0:
            return open_, leak, leak, open_
        if du < 0.0:
            return leak, open_, open_, leak
        return leak, leak, leak, leak

    def rhs(self, y: np.ndarray, u: float, direction: float) -> np.ndarray:
        x, v, pa, pb, ma, mb, s, sd = y
        xc = min(max(x, -self.half), self.half)
        la, lb = self.half + xc, self.half - xc
        va, vb = self.va0 + self.area * la, self.vb0 + self.area * lb
        ta, tb = pa * va / (ma * self.r), pb * vb / (mb * self.r)
        a_sa, a_ae, a_sb, a_be = self.ports(s)
        ts = self.ts
        m_sa = a_sa * self.flux(self.ps, ts, pa, ta)
        m_ae = a_ae * self.flux(pa, ta, self.p0, ts)
        m_sb = a_sb * self.flux(self.ps, ts, pb, tb)
        m_be = a_be * self.flux(pb, tb, self.p0, ts)

        def carried(mdot: float, t_pos: float, t_neg: float) -> float:
            return mdot * (t_pos if mdot >= 0.0 else t_neg)

        ha = carried(m_sa, ts, ta) - carried(m_ae, ta, ts)
        hb = carried(m_sb, ts, tb) - carried(m_be, tb, ts)
        sa = 2.0 * self.area + math.pi * self.bore * la
        sb = 2.0 * self.area + math.pi * self.bore * lb
        qa = self.h * sa * (ts - ta)
        qb = self.h * sb * (ts - tb)
        g, r = self.gamma, self.r
        dva = self.area * v
        dpa = (g * r * ha - g * dva * pa + (g - 1.0) * qa) / va
        dpb = (g * r * hb + g * dva * pb + (g - 1.0) * qb) / vb
        q = v / self.vs
        friction = self.b * v + direction * (
            self.fc + (self.fs - self.fc) * math.exp(-q * q)
        )
        force = self.area * (pa - pb)
        dv = (force - friction) / self.mass
        dsd = self.wn**2 * (u - s) - 2.0 * self.zeta * self.wn * sd
        return np.array([v, dv, dpa, dpb, m_sa - m_ae, m_sb - m_be, sd, dsd])


def rust_run(rig: pneu.Rig, periods: int) -> np.ndarray:
    """States of axis 0 after each period (x, v, pa, pb)."""
    out = []
    for k in range(periods):
        rig.step(command(k))
        a = rig.axis(0)
        out.append((a["x"], a["xdot"], a["pa"], a["pb"], a["stuck"]))
    return np.array(out, dtype=float)


def sliding_interval(states: np.ndarray, half: float) -> tuple[int, int]:
    """The longest run of periods in which axis 0 slides one way at > 20 mm/s
    away from the stops; trimmed by 5 periods at each end."""
    v = states[:, 1]
    ok = (states[:, 4] == 0.0) & (np.abs(v) > 0.02) & (np.abs(states[:, 0]) < half - 1e-3)
    best, start = (0, 0), None
    for k in range(len(v) + 1):
        good = k < len(v) and ok[k] and (start is None or np.sign(v[k]) == np.sign(v[start]))
        if good and start is None:
            start = k
        if not good and start is not None:
            if k - start > best[1] - best[0]:
                best = (start, k)
            start = k if (k < len(v) and ok[k]) else None
    return best[0] + 5, best[1] - 5


def radau(axis: Axis, y0: np.ndarray, k0: int, k1: int, direction: float) -> np.ndarray:
    """Integrate from the end of period k0 - 1 to the end of k1 - 1 with
    the held commands; the state after each period (x, v, pa, pb)."""

    def stopped(_t: float, y: np.ndarray, *_args: float) -> float:
        return y[1] * direction

    stopped.terminal = True  # type: ignore[attr-defined]
    y = y0.copy()
    out = []
    for k in range(k0, k1):
        u = command(k)[0]
        sol = scipy_integrate.solve_ivp(
            lambda _t, z, u, d: axis.rhs(z, u, d),
            (0.0, TS),
            y,
            args=(u, direction),
            method="Radau",
            rtol=1e-10,
            atol=np.array([1e-12, 1e-10, 1e-5, 1e-5, 1e-14, 1e-14, 1e-10, 1e-7]),
            events=stopped,
        )
        assert sol.status == 0, f"period {k}: {sol.message} (the piston stopped?)"
        y = sol.y[:, -1]
        out.append(y[:4].copy())
    return np.array(out)


def compare(max_substep: float | None) -> tuple[float, float, int]:
    kwargs = {} if max_substep is None else {"max_substep": max_substep}
    rig = pneu.Rig("paper-like", seed=1, **kwargs)
    axis = Axis(rig.config, 0)
    states = rust_run(rig, 1200)
    k0, k1 = sliding_interval(states, axis.half)
    assert k1 - k0 >= 200, f"a long enough sliding interval: periods {k0}..{k1}"
    k1 = min(k1, k0 + 300)  # 0.3 s of sliding (keeps the test at a few s)
    # The start state: the Rust rig's at the end of period k0 - 1.
    rig.reset()
    for k in range(k0):
        rig.step(command(k))
    a = rig.axis(0)
    # The spool is linear with held commands: its state (position and rate,
    # the rate is not in the snapshot) follows exactly from the rig's
    # initial rest at the centre; the Rust spool must be there too.
    spool, rate = spool_from_history(axis, k0)
    assert abs(a["spool"] - spool) < 1e-9, (a["spool"], spool)
    y0 = np.array([a["x"], a["xdot"], a["pa"], a["pb"], a["ma"], a["mb"], spool, rate])
    direction = 1.0 if a["xdot"] > 0 else -1.0
    ref = radau(axis, y0, k0, k1, direction)
    got = states[k0:k1, :4]
    dx = float(np.max(np.abs(got[:, 0] - ref[:, 0])))
    dp = float(np.max(np.abs(got[:, 2:4] - ref[:, 2:4])))
    return dx, dp, k1 - k0


def spool_from_history(axis: Axis, k0: int) -> tuple[float, float]:
    """The spool's position and rate at the end of period k0 - 1 from its
    linear ODE solved exactly (matrix exponential) from rest at the centre
    (the rig's initial state) through the held commands."""
    wn, z = axis.wn, axis.zeta
    a = np.array([[0.0, 1.0], [-wn * wn, -2.0 * z * wn]])
    # exp(A ts) by scipy.linalg (exact to rounding).
    linalg = pytest.importorskip("scipy.linalg")
    phi = linalg.expm(a * TS)
    s = np.array([axis.centre, 0.0])
    for k in range(k0):
        u = command(k)[0]
        d = phi @ np.array([s[0] - u, s[1]])
        s = np.array([u + d[0], d[1]])
    return float(s[0]), float(s[1])


def test_default_rig_agrees_with_radau_while_sliding() -> None:
    dx, dp, n = compare(None)
    # Measured: 4.1 um, 4.3 Pa.
    assert dx < 8e-6, f"position off by {dx * 1e6:.2f} um over {n} periods"
    assert dp < 10.0, f"pressure off by {dp:.1f} Pa over {n} periods"


def test_rig_converges_to_radau_at_second_order() -> None:
    dx1, dp1, _ = compare(1e-3 / 3.0)
    dx2, dp2, _ = compare(1e-3 / 6.0)
    # Measured: 3.95x and 3.95x for half the step (order 2 gives 4).
    assert dx1 / dx2 > 3.0 and dp1 / dp2 > 3.0, (dx1, dx2, dp1, dp2)


def test_fine_step_rig_converges_to_radau() -> None:
    dx, dp, n = compare(2.5e-5)
    # Measured: 0.024 um, 0.025 Pa: the Rust rig converges to the
    # independent solution as its step shrinks.
    assert dx < 0.1e-6, f"position off by {dx * 1e6:.3f} um over {n} periods"
    assert dp < 0.2, f"pressure off by {dp:.3f} Pa over {n} periods"
