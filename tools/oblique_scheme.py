#!/usr/bin/env python3
"""The engine's time step for one oblique impact, written again in Python, to try changes to the
scheme before they go into the C++ kernels (docs/accuracy.md, "What the half-step velocity costs").

The step is the engine's velocity Verlet (half kick, drift, forces at the new positions, half
kick) with the touch onset of include/vibrodem/contact_model.hpp (contact.onset = "touch"); the
case, its touch state and its reference values come from tools/oblique_reference.py. Each case is
started (2 + phase) steps before its touch, for 8 phases of a step, as the engine's accuracy grid
does. Variants of what the dashpots see:

  half       the half-step velocity v(t + dt/2) (the engine before the prediction, and with
             contact.onset = "step");
  predicted  v(t + dt/2) + dt/2 a(t), the full-step velocity predicted with the previous step's
             acceleration (the tangential spring still advances with the half-step velocity,
             and the event times still use it);
  predicted_t  the same for the tangential dashpot only;
  all_predicted  every velocity the contact sees (dashpots, spring, event times) is the
             prediction: what the engine does under contact.onset = "touch" (the disk pass
             writes the prediction into the 32-byte mirror the pair pass reads).

Event rules (--rules): "weights" the earlier ones (the event step's F_t weighted by the part of
its window in which it acts, also where the cone closes); "cone" (default, the engine's now) the
kick-window impulse where the cone closes (the force min(F0, mu k_n v_n (theta_c - s)) up to
the close and k_t |v_t| (s - theta_c) after it, integrated over the step's window; the step
after a close likewise) and a touch computed up to 1/64 of a step before the step's start
taken as at its start (the pair geometry's turn of the normal).

Prints, per case, the worst relative error over the phases in e_t and omega' and the largest
E'/E, for every steps-per-contact k (with --per-phase, the signed error of every phase); then the
RMS error over cases and phases per k.

  "$(bash tools/vibrodem_python.sh)" tools/oblique_scheme.py --ks 25,50,100,200 --variants half,predicted
  "$(bash tools/vibrodem_python.sh)" tools/oblique_scheme.py --ks 50 --phases 32 --variants all_predicted --rules cone
"""
import argparse
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
try:
    import oblique_reference as ref  # noqa: E402
except ImportError as e:
    sys.exit(f"oblique_scheme.py: {e}: this tool needs numpy and scipy (Debian: python3-numpy "
             "python3-scipy); run it with the interpreter that tools/vibrodem_python.sh prints")

K_N, K_T, GAMMA_N, GAMMA_T, MU = ref.K_N, ref.K_T, ref.GAMMA_N, ref.GAMMA_T, ref.MU


def touch_law(delta, v_n, v_t, v_n_damp, v_t_damp, m_eff, xi, dt, rules="cone"):
    """One step of the touch-onset law; v_n, v_t move the contact (events, spring), v_n_damp and
    v_t_damp are what the dashpots see. Returns (F_n, F_t, xi)."""
    f_raw = K_N * delta - GAMMA_N * m_eff * v_n_damp
    f_n = f_raw
    damping = GAMMA_T * m_eff * v_t_damp
    fresh = xi == 0.0
    starts = -v_n * dt * (1.0 + 1.0 / 64) > delta if rules == "cone" else -v_n * dt > delta
    ends = v_n * dt > delta
    k_step = K_N * (v_n * dt)
    closed = f_raw <= 0.0 and f_raw + k_step > 0.0
    closes = 0.0 < f_raw < k_step
    inv_v = 1.0 / (abs(v_n) if (starts or ends or closed or closes) else 1.0)
    until = delta * inv_v
    tau = min(until, dt) if starts else dt
    delta_0 = 0.0 if starts else delta + v_n * dt
    cone_0 = MU * abs(K_N * delta_0 - GAMMA_N * m_eff * v_n_damp)
    xi_touch = -(math.copysign(cone_0, -damping) + damping) / K_T if abs(damping) > cone_0 else 0.0
    theta = -f_raw * inv_v / K_N  # since the cone closed (when closed)
    if fresh:
        xi_0, span = xi_touch, tau
    elif closed:
        xi_0, span = -damping / K_T, theta
    else:
        xi_0, span = xi, dt
    s = xi_0 + v_t * span
    f_free = -K_T * s - damping
    cone = MU * abs(f_n)
    slide = abs(f_free) > cone
    f_t = math.copysign(cone, f_free) if slide else f_free
    xi = -(f_t + damping) / K_T if slide else s
    theta_c = f_raw * inv_v / K_N
    theta_b = max(theta_c - abs(f_t) * inv_v / (MU * K_N), 0.0)
    resticks = K_T * abs(v_t) < MU * K_N * v_n
    a = tau - 0.5 * dt if (fresh and starts) else 0.0
    if closes and resticks:
        b = 0.5 * (theta_c + theta_b - dt)
    elif ends and not slide:
        b = until - 0.5 * dt
    else:
        b = 0.0
    through = K_T * abs(v_t) >= MU * K_N * v_n  # the spring outruns the reopening cone
    if rules == "cone" and (closes or closed) and not through:
        # The impulse of this step's kick window, [-dt/2, dt/2] around it, extended back to a
        # touch and on to a separation that comes before the next step. Where the cone closes
        # (theta_c after this step) F_t = min(F0, c (theta_c - s)), c = mu k_n v_n, F0 the free
        # force of this step; from the close on the restarted spring gives r (s - theta_c),
        # r = min(k_t |v_t|, c). After a close theta before it, F_t = r (s + theta).
        c = MU * K_N * v_n
        r = min(K_T * abs(v_t), c)
        s_end = until if (ends and not slide) else 0.5 * dt
        if closes:
            f0 = abs(f_free)
            t_max = theta_c + (tau if (fresh and starts) else 0.5 * dt)
            t_b = f0 / c
            imp = 0.5 * c * t_max * t_max if t_b >= t_max else f0 * (t_max - 0.5 * t_b)
            if s_end > theta_c:
                imp += 0.5 * r * (s_end - theta_c) ** 2
        else:
            lo = max(theta - 0.5 * dt, 0.0)
            hi = s_end + theta
            imp = 0.5 * r * (hi * hi - lo * lo)
        f_w = imp / dt
        return f_n, math.copysign(f_w, f_t), xi
    if rules == "cone":
        b = until - 0.5 * dt if (ends and not slide) else 0.0
    f_w = abs(f_t) * (1.0 + (a + b) / dt)
    return f_n, math.copysign(min(f_w, cone), f_t), xi


def run(case, k, phase, variant, rules="cone"):
    """The impact at dt = t_c / k, started (2 + phase) steps before the touch; observables."""

    def force(law, y, acc, xi, h):
        _, _, _, delta, _, _, v_n, v_t = law.kin(y)
        v_n_damp, v_t_damp = v_n, v_t
        if variant in ("predicted", "predicted_t", "all_predicted"):
            yp = y.copy()
            yp[2:5] += 0.5 * h * acc[2:5]
            yp[7:10] += 0.5 * h * acc[7:10]
            v_n_p, v_t_damp = law.kin(yp)[6:8]
            if variant != "predicted_t":
                v_n_damp = v_n_p
            if variant == "all_predicted":
                v_n, v_t = v_n_damp, v_t_damp
        return touch_law(delta, v_n, v_t, v_n_damp, v_t_damp, law.m_eff, xi, h, rules)

    return ref.verlet_impact(case, k, 2.0 + phase, force)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ks", default="50", help="steps per contact, comma-separated (default 50)")
    ap.add_argument("--variants", default="all_predicted",
                    help="half, predicted, predicted_t, all_predicted (comma-separated; default all_predicted, the engine's)")
    ap.add_argument("--phases", type=int, default=8, help="contact-start phases per case (default 8)")
    ap.add_argument("--cases", help="only these cases (comma-separated names, e.g. wall_5_+0,wall_20_+0.5)")
    ap.add_argument("--per-phase", action="store_true",
                    help="print the signed error of every phase instead of the worst one")
    ap.add_argument("--rules", default="cone", choices=("weights", "cone"),
                    help="event rules: the closing-cone impulse (default, the engine's) or the earlier weights")
    a = ap.parse_args()
    try:
        ks = [float(k) for k in a.ks.split(",")]
    except ValueError:
        sys.exit(f"oblique_scheme.py: --ks {a.ks!r}: expected numbers separated by commas")
    variants = a.variants.split(",")
    for v in variants:
        if v not in ("half", "predicted", "predicted_t", "all_predicted"):
            sys.exit(f"oblique_scheme.py: --variants: unknown variant {v!r} (half, predicted)")
    if a.phases < 1:
        sys.exit("oblique_scheme.py: --phases must be at least 1")
    seen, cases = set(), []
    for c in ref.accuracy_cases() + ref.test_cases():
        if c.name not in seen:
            seen.add(c.name)
            cases.append(c)
    if a.cases:
        wanted = a.cases.split(",")
        unknown = [n for n in wanted if n not in seen]
        if unknown:
            sys.exit(f"oblique_scheme.py: --cases: unknown case(s) {', '.join(unknown)} "
                     f"(known: {', '.join(c.name for c in cases)})")
        cases = [c for c in cases if c.name in wanted]
    phases = [i / a.phases for i in range(a.phases)]
    sq = {}
    if not a.per_phase:
        print("worst over phases: e_t error, omega' error, max E'/E")
    for c in cases:
        law, y_ref, _, _ = ref.solve(c)
        r0 = ref.observables(c, law, y_ref)
        cells = []
        for v in variants:
            for k in ks:
                runs = [run(c, k, p, v, a.rules) for p in phases]
                errs = {q: [(r[q] - r0[q]) / abs(r0[q]) for r in runs] for q in ("e_t", "omega")}
                for q, e in errs.items():
                    sq.setdefault((v, k, q), []).extend(e)
                if a.per_phase:
                    for q in ("e_t", "omega"):
                        print(f"{c.name:18s} {v:9s} k={k:<5g} {q:6s} [%] "
                              + " ".join(f"{100 * x:+.2f}" for x in errs[q]))
                    continue
                cells.append(f"{v} k={k:g}: {100 * max(map(abs, errs['e_t'])):.2f}% "
                             f"{100 * max(map(abs, errs['omega'])):.2f}% {max(r['energy'] for r in runs):.4f}")
        if not a.per_phase:
            print(f"{c.name:18s} " + " | ".join(cells), flush=True)
    print("RMS over cases and phases:")
    for (v, k, q), e in sorted(sq.items()):
        print(f"  {v:9s} k={k:<5g} {q:6s} {math.sqrt(sum(x * x for x in e) / len(e)):.3e}")


if __name__ == "__main__":
    main()
