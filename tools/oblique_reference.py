#!/usr/bin/env python3
"""Reference solutions of oblique impacts under vibrodem's contact law (docs/accuracy.md).

An event-driven high-accuracy ODE solve (scipy solve_ivp, DOP853, rtol 1e-12) of the law of
docs/model.md in continuous time, independent of the engine's time step: free flight to the touch
(solved in closed form), then the contact in stick and slide phases, with events at the
touch, at every stick/slide switch, where F_n changes sign (the cone's kink) and at the
separation.

  F_n = k_n delta - gamma_n m_eff v_n
  stick:  xi' = v_t,  F_t = -k_t xi - gamma_t m_eff v_t,  while |F_t| < mu |F_n|
  slide:  F_t = s mu |F_n| (s = +-1), xi = -(F_t + gamma_t m_eff v_t) / k_t
  stick -> slide when |F_t| reaches mu |F_n|; slide -> stick when, with xi' = v_t, |F_t|
  would fall below the cone (s dF_free/dt < d(mu |F_n|)/dt).
  At the touch xi = 0 is projected onto the cone of that instant (F_n = -gamma_n m_eff v_n).

Cases (Chung & Ooi style): a disk hitting the floor at speed 1 and angle theta from the
normal, with initial spin (backspin / topspin as omega R / |v_t| = -+0.5), and two disks
(diameters d1, d2) with relative speed 1 at impact parameter b/d. Quantities: the tangential
restitution e_t = -(v_t' + R omega')/(v_t + R omega) (pairs: the relative tangential
velocity of the contact points in the frame of the normal at the touch), the rebound spin
omega' (of disk 1), the rebound angle from the normal, and the kinetic energy ratio.

  python3 tools/oblique_reference.py --write tests/data/oblique_reference.csv
      regenerates the test data (deliberately; review the diff as data);
  python3 tools/oblique_reference.py --grid accuracy OUT.csv      the accuracy report's cases;
  python3 tools/oblique_reference.py --crosscheck                 against tiny-step explicit runs.
"""
import argparse
import csv
import math
import sys

import numpy as np
from scipy.integrate import solve_ivp

# The paper's parameters (docs/model.md) (disk-disk and disk-wall alike); mass = d^2 (density 4/pi), I = m d^2 / 8.
K_N, K_T, GAMMA_N, GAMMA_T, MU = 1e6, 1e4, 100.0, 100.0, 0.6
RTOL, ATOL = 1e-12, 1e-15
DEBUG = False


class Case:
    """kind 'wall': disk 1 (diameter d1) hits the floor (n = +z).
    kind 'pair': disk 1 moves at (vx, vz) toward disk 2 at rest, offset sideways by b."""

    def __init__(self, name, kind, d1, d2, vx, vz, w1, w2=0.0, b=0.0):
        self.name, self.kind = name, kind
        self.d1, self.d2 = d1, d2
        self.vx, self.vz, self.w1, self.w2, self.b = vx, vz, w1, w2, b

    @property
    def m1(self):
        return self.d1 ** 2

    @property
    def m2(self):
        return math.inf if self.kind == "wall" else self.d2 ** 2


def wall_case(theta_deg, spin=0.0, d=1.0, name=None):
    th = math.radians(theta_deg)
    vx, vz = math.sin(th), -math.cos(th)
    # spin: omega R / |v_x| (+ = topspin: the contact point slides faster, - = backspin)
    w = spin * abs(vx) / (0.5 * d) if vx != 0 else 0.0
    return Case(name or f"wall_{theta_deg:g}_{spin:+g}", "wall", d, 0.0, vx, vz, w)


def pair_case(b_over_d, d1=1.0, d2=1.0, name=None):
    # disk 1 at the left moving +x at speed 1; disk 2 at rest, centre offset by -b in z:
    # n at the touch makes angle asin(b/d) with the velocity.
    return Case(name or f"pair_{b_over_d:g}_{d1:g}_{d2:g}", "pair", d1, d2, 1.0, 0.0, 0.0, b=b_over_d)


# --- the law --------------------------------------------------------------------------------
# Pair state y = [x1, z1, vx1, vz1, w1, x2, z2, vx2, vz2, w2, xi]; a wall case freezes disk 2
# (infinite mass, no spin) and uses n = (0, 1), delta = R1 - z1 (floor at z = 0).
class Law:
    def __init__(self, c):
        self.c = c
        self.R1, self.R2 = 0.5 * c.d1, 0.5 * c.d2
        self.m1, self.m2 = c.m1, c.m2
        self.I1 = self.m1 * c.d1 ** 2 / 8
        self.I2 = math.inf if c.kind == "wall" else self.m2 * c.d2 ** 2 / 8
        self.wall = c.kind == "wall"
        self.m_eff = self.m1 if self.wall else self.m1 * self.m2 / (self.m1 + self.m2)

    def kin(self, y):
        if self.wall:
            nx, nz, r = 0.0, 1.0, y[1]
            delta = self.R1 - y[1]
            dvx, dvz = y[2], y[3]
            spin = self.R1 * y[4]
        else:
            rx, rz = y[0] - y[5], y[1] - y[6]
            r = math.hypot(rx, rz)
            nx, nz = rx / r, rz / r
            delta = self.R1 + self.R2 - r
            dvx, dvz = y[2] - y[7], y[3] - y[8]
            spin = self.R1 * y[4] + self.R2 * y[9]
        v_n = dvx * nx + dvz * nz
        v_t = -dvx * nz + dvz * nx - spin
        return nx, nz, r, delta, dvx, dvz, v_n, v_t

    def f_n(self, y):
        _, _, _, delta, _, _, v_n, _ = self.kin(y)
        return K_N * delta - GAMMA_N * self.m_eff * v_n

    def f_free(self, y, xi):
        v_t = self.kin(y)[7]
        return -K_T * xi - GAMMA_T * self.m_eff * v_t

    def rates(self, y, f_n, f_t):
        """d/dt of the mechanical state under forces (f_n, f_t), and dv_n/dt, dv_t/dt."""
        nx, nz, r, delta, dvx, dvz, v_n, v_t = self.kin(y)
        tx, tz = -nz, nx
        fx, fz = f_n * nx + f_t * tx, f_n * nz + f_t * tz
        a1x, a1z, al1 = fx / self.m1, fz / self.m1, -self.R1 * f_t / self.I1
        dy = np.zeros(11)
        dy[0], dy[1], dy[2], dy[3], dy[4] = y[2], y[3], a1x, a1z, al1
        if self.wall:
            dax, daz, dal = a1x, a1z, self.R1 * al1
            ndx = ndz = 0.0
        else:
            a2x, a2z, al2 = -fx / self.m2, -fz / self.m2, -self.R2 * f_t / self.I2
            dy[5], dy[6], dy[7], dy[8], dy[9] = y[7], y[8], a2x, a2z, al2
            dax, daz, dal = a1x - a2x, a1z - a2z, self.R1 * al1 + self.R2 * al2
            ndx, ndz = (dvx - v_n * nx) / r, (dvz - v_n * nz) / r
        dv_n = dax * nx + daz * nz + dvx * ndx + dvz * ndz
        dv_t = -dax * nz + daz * nx + (-dvx * ndz + dvz * ndx) - dal
        return dy, dv_n, dv_t

    def stick_rhs(self, y):
        f_n = self.f_n(y)
        f_t = self.f_free(y, y[10])
        dy, _, _ = self.rates(y, f_n, f_t)
        dy[10] = self.kin(y)[7]
        return dy

    def slide_rhs(self, y, s):
        f_n = self.f_n(y)
        dy, _, _ = self.rates(y, f_n, s * MU * abs(f_n))
        dy[10] = 0.0  # xi follows the cone; set at the switch
        return dy

    def slide_gap(self, y, s):
        """s dF_free/dt (stick dynamics) - d(mu |F_n|)/dt at the cone: < 0 means stick."""
        f_n = self.f_n(y)
        f_t = s * MU * abs(f_n)
        _, dv_n, dv_t = self.rates(y, f_n, f_t)
        v_n, v_t = self.kin(y)[6], self.kin(y)[7]
        dfree = -K_T * v_t - GAMMA_T * self.m_eff * dv_t
        dfn = -K_N * v_n - GAMMA_N * self.m_eff * dv_n
        sgn = 1.0 if f_n > 0 else (-1.0 if f_n < 0 else math.copysign(1.0, dfn))
        return s * dfree - MU * sgn * dfn

    def xi_cap(self, y, s):
        v_t = self.kin(y)[7]
        return -(s * MU * abs(self.f_n(y)) + GAMMA_T * self.m_eff * v_t) / K_T

    def decide(self, y):
        """Mode at a boundary point with spring y[10]: ('stick', None) or ('slide', s)."""
        f_n = self.f_n(y)
        free, cap = self.f_free(y, y[10]), MU * abs(f_n)
        if abs(free) < cap * (1 - 1e-13):
            return "stick", None
        s = math.copysign(1.0, free) if free != 0 else 1.0
        y[10] = self.xi_cap(y, s)
        if self.slide_gap(y, s) < 0:
            return "stick", None
        return "slide", s


def touch_state(c):
    """The state at the moment of touch (free flight from afar, solved in closed form)."""
    law = Law(c)
    y = np.zeros(11)
    if c.kind == "wall":
        y[:5] = [0.0, law.R1, c.vx, c.vz, c.w1]
    else:
        d = law.R1 + law.R2
        # disk 2 at the origin, disk 1 at (-sqrt(d^2 - (b d)^2), b d) touching; approaching along +x
        bz = c.b * d
        y[:5] = [-math.sqrt(d * d - bz * bz), bz, c.vx, c.vz, c.w1]
        y[5:10] = [0.0, 0.0, 0.0, 0.0, c.w2]
    return law, y


def solve(c, max_phases=200):
    law, y = touch_state(c)
    t = 0.0
    xi_touch_y = y.copy()
    mode, s = law.decide(xi_touch_y)
    y = xi_touch_y
    phases = []
    kinked = False  # F_n changes sign once, near the end (the dashpot turns attractive)
    for _ in range(max_phases):
        if mode == "stick":
            fun = lambda t_, y_: law.stick_rhs(y_)
            ev_switch = lambda t_, y_: abs(law.f_free(y_, y_[10])) - MU * abs(law.f_n(y_))
            ev_switch.direction = 1
        else:
            fun = lambda t_, y_, s=s: law.slide_rhs(y_, s)
            ev_switch = lambda t_, y_, s=s: law.slide_gap(y_, s)
            ev_switch.direction = -1
        ev_switch.terminal = True
        ev_sep = lambda t_, y_: law.kin(y_)[3]
        ev_sep.terminal, ev_sep.direction = True, -1
        ev_kink = lambda t_, y_: law.f_n(y_)
        ev_kink.terminal, ev_kink.direction = True, 0
        events = [ev_switch, ev_sep] + ([] if kinked else [ev_kink])
        sol = solve_ivp(fun, (t, t + 1.0), y, method="DOP853", rtol=RTOL, atol=ATOL,
                        events=events, first_step=1e-7, max_step=2e-5)
        if sol.status != 1:
            raise RuntimeError(f"{c.name}: the contact did not end ({sol.message})")
        which = [k for k in range(len(events)) if len(sol.t_events[k])]
        k = min(which, key=lambda k: sol.t_events[k][0])
        t_new = sol.t_events[k][0]
        y = sol.y_events[k][0].copy()
        phases.append((mode, t, t_new))
        if DEBUG: print(mode, s, k, t, t_new, file=sys.stderr)
        t = t_new
        if k == 1:
            break
        kinked = kinked or k == 2
        if mode == "slide":
            y[10] = law.xi_cap(y, s)
        if k == 0 and mode == "slide":
            mode, s = "stick", None
        else:  # stick -> slide, or the cone's kink: decide again
            mode, s = law.decide(y)
            if k == 0 and mode == "stick":  # numerically at the cone: go on sliding
                s = math.copysign(1.0, law.f_free(y, y[10]))
                y[10] = law.xi_cap(y, s)
                mode = "slide"
    else:
        raise RuntimeError(f"{c.name}: too many stick/slide phases")
    return law, y, t, phases


def observables(c, law, y):
    """e_t, omega' of disk 1, rebound angle [deg] and kinetic energy ratio after the contact."""
    if c.kind == "wall":
        u0 = c.vx + law.R1 * c.w1
        u1 = y[2] + law.R1 * y[4]
        angle = math.degrees(math.atan2(y[2], y[3]))
        e0 = 0.5 * law.m1 * (c.vx ** 2 + c.vz ** 2) + 0.5 * law.I1 * c.w1 ** 2
        e1 = 0.5 * law.m1 * (y[2] ** 2 + y[3] ** 2) + 0.5 * law.I1 * y[4] ** 2
    else:
        _, y0 = touch_state(c)
        nx, nz = law.kin(y0)[:2]
        tx, tz = -nz, nx

        def slip(vx1, vz1, w1, vx2, vz2, w2):
            return (vx1 - vx2) * tx + (vz1 - vz2) * tz - (law.R1 * w1 + law.R2 * w2)

        u0 = slip(c.vx, c.vz, c.w1, 0.0, 0.0, c.w2)
        u1 = slip(y[2], y[3], y[4], y[7], y[8], y[9])
        # rebound angle of the relative velocity from the normal at the touch (0 = head-on)
        vn1 = (y[2] - y[7]) * nx + (y[3] - y[8]) * nz
        vt1 = (y[2] - y[7]) * tx + (y[3] - y[8]) * tz
        angle = math.degrees(math.atan2(vt1, vn1))
        e0 = 0.5 * law.m1 * (c.vx ** 2 + c.vz ** 2) + 0.5 * law.I1 * c.w1 ** 2 + 0.5 * law.I2 * c.w2 ** 2
        e1 = (0.5 * law.m1 * (y[2] ** 2 + y[3] ** 2) + 0.5 * law.I1 * y[4] ** 2
              + 0.5 * law.m2 * (y[7] ** 2 + y[8] ** 2) + 0.5 * law.I2 * y[9] ** 2)
    e_t = -u1 / u0 if u0 != 0 else float("nan")
    return {"e_t": e_t, "omega": y[4], "angle": angle, "energy": e1 / e0}


# --- the cases ------------------------------------------------------------------------------
def test_cases():
    cases = [wall_case(a) for a in (5, 20, 40, 50, 60, 85)]
    # backspin and topspin (at 30 degrees topspin 0.5 leaves omega' ~ 0: 1.0 there)
    cases += [wall_case(30, spin=-0.5), wall_case(30, spin=1.0)]
    cases += [wall_case(50, spin=sp) for sp in (-0.5, 0.5)]
    cases += [pair_case(b) for b in (0.1, 0.3, 0.5, 0.7, 0.9)]
    cases += [pair_case(0.7, 1.0, 1.4), pair_case(0.5, 0.8, 1.2),
              wall_case(50, d=0.8, name="wall_50_+0_d0.8")]
    return cases


def accuracy_cases():
    cases = [wall_case(a) for a in (5, 10, 20, 30, 40, 50, 60, 70, 80, 85)]
    cases += [wall_case(a, spin=sp) for a in (20, 40, 60) for sp in (-0.5, 0.5)]
    cases += [pair_case(b) for b in (0.1, 0.3, 0.5, 0.7, 0.9)]
    cases += [pair_case(b, 1.0, 1.4) for b in (0.3, 0.7)]
    return cases


FIELDS = ["name", "kind", "d1", "d2", "vx", "vz", "omega1", "b", "e_t", "omega", "angle",
          "energy", "t_contact", "phases"]


def write(cases, path):
    with open(path, "w", newline="") as f:
        f.write("# Oblique impacts under vibrodem's contact law (the paper's parameters, docs/model.md), solved by\n"
                "# tools/oblique_reference.py (event-driven DOP853, rtol 1e-12). Regenerate only\n"
                "# deliberately: python3 tools/oblique_reference.py --write tests/data/oblique_reference.csv\n")
        w = csv.writer(f)
        w.writerow(FIELDS)
        for c in cases:
            law, y, t, phases = solve(c)
            o = observables(c, law, y)
            seq = "-".join(m for m, _, _ in phases)
            w.writerow([c.name, c.kind, repr(c.d1), repr(c.d2), repr(c.vx), repr(c.vz), repr(c.w1),
                        repr(c.b), repr(o["e_t"]), repr(o["omega"]), repr(o["angle"]),
                        repr(o["energy"]), repr(t), seq])
            print(f"{c.name:22s} e_t {o['e_t']:+.6f} omega' {o['omega']:+.6f} angle {o['angle']:+8.4f}"
                  f" E'/E {o['energy']:.6f} t_c {t:.6e} {seq}", file=sys.stderr)


# --- cross-check: tiny-step explicit integration of the same law (classic projection) ------
def verlet_impact(c, steps_per_contact, back_steps, contact_force):
    """The impact integrated with velocity Verlet at h = t_c / steps_per_contact (half kick,
    drift, forces at the new positions, half kick), started back_steps steps before the touch.
    contact_force(law, y, acc, xi, h) -> (f_n, f_t, xi) gives the contact's force at each
    in-contact step (y: positions and half-step velocities; acc: the previous step's rates).
    Returns the observables after the separation."""
    law, y = touch_state(c)
    t_c = math.pi / math.sqrt(K_N / law.m_eff - GAMMA_N ** 2 / 4)
    h = t_c / steps_per_contact
    y = y.copy()  # back off along the free flight
    y[0:2] -= back_steps * h * y[2:4]
    if not law.wall:
        y[5:7] -= back_steps * h * y[7:9]
    xi, force, touched = 0.0, (0.0, 0.0), False
    for _ in range(int(50 * steps_per_contact)):
        acc, _, _ = law.rates(y, *force)
        y[2:5] += 0.5 * h * acc[2:5]
        y[7:10] += 0.5 * h * acc[7:10]
        y[0:2] += h * y[2:4]
        y[5:7] += h * y[7:9]
        delta = law.kin(y)[3]
        if delta > 0:
            touched = True
            f_n, f_t, xi = contact_force(law, y, acc, xi, h)
            force = (f_n, f_t)
        else:
            xi, force = 0.0, (0.0, 0.0)
        acc, _, _ = law.rates(y, *force)
        y[2:5] += 0.5 * h * acc[2:5]
        y[7:10] += 0.5 * h * acc[7:10]
        if touched and delta <= 0:
            break
    return observables(c, law, y)


def classic_force(law, y, acc, xi, h):
    """The Cundall-Strack projection at every step, half-step velocities in the forces."""
    f_n = law.f_n(y)
    v_t = law.kin(y)[7]
    s = xi + v_t * h
    free = -K_T * s - GAMMA_T * law.m_eff * v_t
    cap = MU * abs(f_n)
    if abs(free) > cap:
        free = math.copysign(cap, free)
        s = -(free + GAMMA_T * law.m_eff * v_t) / K_T
    return f_n, free, s


def explicit(c, steps_per_contact):
    """Velocity Verlet with half-step velocities in the forces and the Cundall-Strack
    projection at every step, started 1.5 steps before the touch (the engine's scheme,
    written again here without any onset treatment)."""
    return verlet_impact(c, steps_per_contact, 1.5, classic_force)


def crosscheck(ks):
    cases = [wall_case(5), wall_case(50), wall_case(50, spin=-0.5), pair_case(0.7), pair_case(0.7, 1.0, 1.4)]
    print("case                  quantity   reference     explicit k=" + "  k=".join(str(k) for k in ks))
    for c in cases:
        law, y, _, _ = solve(c)
        ref = observables(c, law, y)
        runs = [explicit(c, k) for k in ks]
        for q in ("e_t", "omega"):
            cells = "  ".join(f"{r[q]:+.6f} ({(r[q] - ref[q]) / abs(ref[q]):+.1e})" for r in runs)
            print(f"{c.name:22s} {q:8s} {ref[q]:+.8f}  {cells}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--write", metavar="CSV", help="write the test cases' reference values")
    ap.add_argument("--grid", nargs=2, metavar=("NAME", "CSV"), help="write a case grid (accuracy)")
    ap.add_argument("--crosscheck", action="store_true", help="compare with tiny-step explicit runs")
    ap.add_argument("--ks", default="2000,8000", help="steps per contact of the cross-check")
    a = ap.parse_args()
    if a.write:
        write(test_cases(), a.write)
    if a.grid:
        write({"accuracy": accuracy_cases, "tests": test_cases}[a.grid[0]](), a.grid[1])
    if a.crosscheck:
        crosscheck([int(k) for k in a.ks.split(",")])
    if not (a.write or a.grid or a.crosscheck):
        ap.print_help()


if __name__ == "__main__":
    main()
