#!/usr/bin/env python3
"""vibrodem and LAMMPS side by side (docs/lammps.md); started by tools/lammps_compare.sh.

    lammps_compare.py {bed,wall,all,speed} --vibrodem BIN --lmp LMP --out DIR [options]

bed:  the shaken bed from the same initial state in both codes, one random pour per seed
      (particles.seed = each seed: independent initial states), exported with
      `vibrodem export --format lammps-input`. dt is set so that a period is a whole number
      of steps and the phases fall on the same steps in both codes. Per frame: bed height
      (centre of mass above the plate), gap (lowest disk's bottom above the plate), granular
      temperature T_g* = (1/N) sum m |v - v_cm|^2 / 2. Per seed, after the transient periods:
      the profile against the drive phase, the means and the flight height (largest
      phase-averaged gap). Error bars: standard error over seeds. Speed: ns per particle-step
      of both codes on one thread, run interleaved (vibrodem, LAMMPS; then LAMMPS, vibrodem).
wall: one disk hitting the left wall (vx = -0.05, vz = 0.1, no gravity): vz and omega after
      the contact in vibrodem, LAMMPS and an independent integration of the stated law (and of
      the law without the wall's tangential spring), for two wall stiffnesses k_t.
speed: perf_configs/n<N>.toml (crystal-a, Gamma = 2, moving side walls) with drive.phase =
      -pi/2, --periods of it (default 0.25 here), both codes on one thread, --repeats times
      interleaved; the medians go into the benchmark report (tools/run_bench.sh).
Writes DIR/report.md, DIR/results.json and DIR/*.png; prints the report.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import time

import numpy as np

PI = math.pi


class Failed(Exception):
    pass


def run(cmd, cwd=None, log=None, fatal=True):
    t = time.time()
    r = subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if log:
        with open(log, "w") as f:
            f.write(r.stdout)
    if r.returncode != 0:
        msg = f"lammps_compare: failed ({r.returncode}): {' '.join(cmd)}\n{r.stdout[-3000:]}"
        if not fatal:
            raise Failed(r.stdout.strip().split("\n")[-1])
        sys.exit(msg)
    return r.stdout, time.time() - t


def info(vibrodem, scene, sets=()):
    out, _ = run([vibrodem, "info", scene] + [a for s in sets for a in ("--set", s)])
    return json.loads(out)


def read_dump(path):
    """LAMMPS custom dump -> list of (step, dict of columns)."""
    frames = []
    with open(path) as f:
        lines = f.read().split("\n")
    i = 0
    while i < len(lines):
        if lines[i].startswith("ITEM: TIMESTEP"):
            step = int(lines[i + 1])
            n = int(lines[i + 3])
            cols = lines[i + 8].split()[2:]
            data = np.loadtxt(lines[i + 9:i + 9 + n], ndmin=2)
            frames.append((step, {c: data[:, k] for k, c in enumerate(cols)}))
            i += 9 + n
        else:
            i += 1
    return frames


def lammps_loop_seconds(log):
    for line in open(log):
        if line.startswith("Loop time of"):
            return float(line.split()[3])
    sys.exit(f"lammps_compare: no 'Loop time' in {log}")


def observables(z, vx, vz, mass, radius, z_plate):
    """Bed height, gap and T_g* of frames (F, N) arrays."""
    m = mass[None, :]
    zc = (m * z).sum(1) / mass.sum()
    vcx = (m * vx).sum(1) / mass.sum()
    vcz = (m * vz).sum(1) / mass.sum()
    tg = (0.5 * m * ((vx - vcx[:, None]) ** 2 + (vz - vcz[:, None]) ** 2)).sum(1) / z.shape[1]
    return zc - z_plate, (z - radius[None, :]).min(1) - z_plate, tg


def per_seed(steps, h, g, tg, every, phases, transient):
    k = (steps // every) % phases
    cycle = steps // (every * phases)
    keep = (cycle >= transient) & (steps % every == 0)
    prof = {}
    for name, v in (("height", h), ("gap", g), ("T_g", tg)):
        prof[name] = np.array([v[keep & (k == p)].mean() for p in range(phases)])
    scal = {name: float(prof[name].mean()) for name in prof}
    scal["flight"] = float(prof["gap"].max())
    return prof, scal


def mean_se(values):
    a = np.asarray(values, float)
    se = a.std(ddof=1) / math.sqrt(len(a)) if len(a) > 1 else float("nan")
    return float(a.mean()), float(se)


def bed(args):
    results = []
    for gamma in args.gammas:
        sets = [f"drive.gamma={gamma}", "drive.phase=-1.5707963267948966", "drive.ramp_periods=0",
                f"drive.move_side_walls={'true' if args.move_side_walls else 'false'}",
                f"particles.count={args.n}", "particles.init='random'", "particles.settle_speed=3e-3",
                f"time.periods={args.periods}", f"contact.onset='{args.onset}'",
                "output.frames_per_period=1"] + args.set
        base = os.path.join(args.out, "base.toml")
        open(base, "w").write("# tools/lammps_compare.py: the shared scene; the rest is --set\n")
        d = info(args.vibrodem, base, sets)
        period = 2 * PI / 1.0
        every = max(1, round(period / (d["dt"] * args.phases)))
        dt = period / (every * args.phases)  # a period is phases * every steps in both codes
        runs = []
        for i, seed in enumerate(args.seeds):
            wd = os.path.join(args.out, f"gamma{gamma:g}_seed{seed}")
            os.makedirs(wd, exist_ok=True)
            s = sets + [f"particles.seed={seed}", f"time.dt={dt!r}", "output.file='vibrodem.h5'",
                        f"output.every={every}"]
            scene = os.path.join(wd, "scene.toml")
            open(scene, "w").write("# tools/lammps_compare.py bed: see overrides.txt\n")
            open(os.path.join(wd, "overrides.txt"), "w").write("\n".join(s) + "\n")
            setargs = [a for x in s for a in ("--set", x)]
            try:
                run([args.vibrodem, "export", scene, "--format", "lammps-input", "-o", os.path.join(wd, "lammps"),
                     "--threads", "1", "--dump-every", str(every)] + setargs, log=os.path.join(wd, "export.txt"),
                    fatal=False)
            except Failed as e:  # e.g. a pour that does not settle: that seed is left out, and said so
                args.skipped.append(f"Γ = {gamma:g}, seed {seed}: {e}")
                print(f"  Gamma {gamma:g} seed {seed}: skipped: {e}", file=sys.stderr)
                continue

            def vibro():
                run([args.vibrodem, "run", scene, "--threads", "1", "--quiet", "--summary",
                     os.path.join(wd, "summary.json")] + setargs, cwd=wd)

            def lammps():
                run([args.lmp, "-in", "in.vibrodem", "-log", "log.lammps", "-screen", "none"],
                    cwd=os.path.join(wd, "lammps"))

            order = (vibro, lammps) if i % 2 == 0 else (lammps, vibro)
            for f in order:
                f()
            runs.append((seed, wd))
            print(f"  Gamma {gamma:g} seed {seed}: done", file=sys.stderr)
        results.append(analyse_bed(args, gamma, d, dt, every, runs))
    return results


def analyse_bed(args, gamma, d, dt, every, runs):
    import h5py
    amp = d["amplitude"]
    height = 100.0
    plate = lambda t: -0.5 * height - amp * np.cos(t)  # drive.phase = -pi/2, omega = 1
    codes = {"vibrodem": [], "LAMMPS": []}
    speed = {"vibrodem": [], "LAMMPS": []}
    for seed, wd in runs:
        with h5py.File(os.path.join(wd, "vibrodem.h5"), "r") as f:
            st = f["particles/all/position/step"][()]
            pos = f["particles/all/position/value"][()]
            vel = f["particles/all/velocity/value"][()]
            mass = f["particles/all/mass"][()]
            radius = f["particles/all/radius"][()]
        h, g, tg = observables(pos[:, :, 1], vel[:, :, 0], vel[:, :, 1], mass, radius, plate(st * dt))
        codes["vibrodem"].append(per_seed(st, h, g, tg, every, args.phases, args.transient))
        summ = json.load(open(os.path.join(wd, "summary.json")))
        speed["vibrodem"].append(summ["ns_per_particle_step"])
        frames = read_dump(os.path.join(wd, "lammps", "traj.lammpstrj"))
        st = np.array([s for s, _ in frames])
        z = np.array([c["y"] for _, c in frames])
        vx = np.array([c["vx"] for _, c in frames])
        vz = np.array([c["vy"] for _, c in frames])
        m, r = frames[0][1]["mass"], frames[0][1]["radius"]
        h, g, tg = observables(z, vx, vz, m, r, plate(st * dt))
        codes["LAMMPS"].append(per_seed(st, h, g, tg, every, args.phases, args.transient))
        loop = lammps_loop_seconds(os.path.join(wd, "lammps", "log.lammps"))
        speed["LAMMPS"].append(1e9 * loop / (summ["steps"] * summ["particles"]))
    out = {"gamma": gamma, "amplitude": amp, "dt": dt, "steps_per_period": every * args.phases,
           "seeds": [s for s, _ in runs], "scalars": {}, "profiles": {}, "speed_ns": speed}
    for code, per in codes.items():
        out["scalars"][code] = {k: mean_se([s[1][k] for s in per]) for k in per[0][1]}
        out["scalars"][code]["per_seed"] = {k: [s[1][k] for s in per] for k in per[0][1]}
        out["profiles"][code] = {k: [mean_se([s[0][k][p] for s in per]) for p in range(args.phases)]
                                 for k in per[0][0]}
    return out


def figures_bed(args, results):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    paths = []
    for r in results:
        fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
        phase = np.arange(args.phases) / args.phases * 360.0
        for ax, key, label in zip(axes, ("height", "gap", "T_g"),
                                  ("bed height above plate [σ]", "bed-plate gap [σ]", "T_g* [m g σ]")):
            for code, style in (("vibrodem", "o-"), ("LAMMPS", "s--")):
                m = np.array([x[0] for x in r["profiles"][code][key]])
                e = np.array([x[1] for x in r["profiles"][code][key]])
                ax.errorbar(phase, m, yerr=e, fmt=style, ms=3, capsize=2, label=code)
            ax.set_xlabel("drive phase ωt mod 2π [deg] (plate lowest at 0)")
            ax.set_ylabel(label)
        axes[0].legend()
        fig.suptitle(f"N = {args.n}, Γ = {r['gamma']:g}, {len(r['seeds'])} seeds (random pours), "
                     f"{args.periods - args.transient:g} periods after {args.transient:g}; ± standard error over seeds")
        fig.tight_layout()
        p = os.path.join(args.out, f"bed_gamma{r['gamma']:g}.png")
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths


def report_bed(args, results):
    L = [f"## Shaken bed: N = {args.n}, side walls {'moving' if args.move_side_walls else 'static'}, "
         f"{len(args.seeds)} seeds (random pours {args.seeds}), {args.periods:g} periods, "
         f"the first {args.transient:g} skipped, {args.phases} phases", ""]
    if args.set:
        L += ["Extra settings: `" + " ".join(args.set) + "`", ""]
    if args.skipped:
        L += ["Left out: " + "; ".join(args.skipped), ""]
    for r in results:
        L += [f"### Γ = {r['gamma']:g} (A = {r['amplitude']:.4g}, dt = {r['dt']:.6g}, "
              f"{r['steps_per_period']} steps per period)", "",
              "| quantity | vibrodem | LAMMPS | LAMMPS − vibrodem | in standard errors |", "|---|---|---|---|---|"]
        for key, label in (("height", "bed height (mean over phases) [σ]"), ("gap", "gap (mean) [σ]"),
                           ("flight", "flight height (largest phase-mean gap) [σ]"), ("T_g", "T_g* (mean)")):
            (a, ea), (b, eb) = r["scalars"]["vibrodem"][key], r["scalars"]["LAMMPS"][key]
            diff, e = b - a, math.hypot(ea, eb)
            L.append(f"| {label} | {a:.4g} ± {ea:.2g} | {b:.4g} ± {eb:.2g} | {diff:+.3g} ({100 * diff / a:+.1f} %) "
                     f"| {diff / e:+.1f} |" if e > 0 else f"| {label} | {a:.4g} | {b:.4g} | {diff:+.3g} | – |")
        sv, sl = np.median(r["speed_ns"]["vibrodem"]), np.median(r["speed_ns"]["LAMMPS"])
        L += ["", f"Speed, 1 thread each, interleaved, median over the {len(r['seeds'])} runs: vibrodem "
              f"**{sv:.3g}** ns per particle-step, LAMMPS **{sl:.3g}** (LAMMPS/vibrodem = **{sl / sv:.2f}×**; "
              f"runs: vibrodem {', '.join(f'{x:.3g}' for x in r['speed_ns']['vibrodem'])}; LAMMPS "
              f"{', '.join(f'{x:.3g}' for x in r['speed_ns']['LAMMPS'])}).", "",
              f"![Γ = {r['gamma']:g}](bed_gamma{r['gamma']:g}.png)", ""]
    return L


# --- the one-disk wall case -------------------------------------------------------------------

WALL_SCENE = """# tools/lammps_compare.py wall: one disk hitting the left wall, no gravity
gravity = 0.0
[drive]
amplitude = 0.0
[wall]
k_t = {k_t}
[particles]
init = "list"
[[particles.disk]]
x = -9.5
z = 0.0
vx = -0.05
vz = 0.1
[time]
duration = {duration}
[output]
file = "vibrodem.h5"
every = {every}
"""


def stated_law(k_n, k_t, gamma_n, gamma_t, mu, vx, vz, h, m=1.0, d=1.0):
    """The wall contact of docs/model.md integrated on its own (semi-implicit Euler, step h).
    Left wall, n = +x (from the wall to the disk), t = n turned by +90 degrees = +z;
    delta = overlap, v_n = vx, v_t = vz - R omega; F_n = k_n delta - gamma_n m v_n;
    xi += v_t dt, F_t = -k_t xi - gamma_t m v_t, capped at mu |F_n| (xi reset to the capped
    force); torque -R F_t, I = m d^2 / 8. Returns (vz, omega, vx) after the contact."""
    r, inertia = 0.5 * d, m * d * d / 8
    delta, om, xi = 0.0, 0.0, 0.0
    while True:
        delta -= vx * h
        if delta <= 0:
            return vz, om, vx
        f_n = k_n * delta - gamma_n * m * vx
        v_t = vz - r * om
        xi += v_t * h
        f_t = -k_t * xi - gamma_t * m * v_t
        cap = mu * abs(f_n)
        if abs(f_t) > cap:
            f_t = math.copysign(cap, f_t)
            xi = -(f_t + gamma_t * m * v_t) / k_t if k_t > 0 else 0.0
        vx += f_n / m * h
        vz += f_t / m * h
        om += -r * f_t / inertia * h


def wall(args):
    rows = []
    for k_t in args.wall_kt:
        wd = os.path.join(args.out, f"wall_kt{k_t:g}")
        os.makedirs(wd, exist_ok=True)
        scene = os.path.join(wd, "scene.toml")
        open(scene, "w").write(WALL_SCENE.format(k_t=k_t, duration=0.01, every=1))
        d = info(args.vibrodem, scene)
        steps = d["total_steps"]
        open(scene, "w").write(WALL_SCENE.format(k_t=k_t, duration=0.01, every=steps))
        import h5py

        def last_state(onset):
            # LAMMPS starts a contact's shear history at the first in-contact step: vibrodem's
            # classic onset ("step"); the default ("touch") places the touch inside the step.
            run([args.vibrodem, "run", scene, "--threads", "1", "--quiet",
                 "--set", f"contact.onset='{onset}'"], cwd=wd)
            with h5py.File(os.path.join(wd, "vibrodem.h5"), "r") as f:
                v = f["particles/all/velocity/value"][-1, 0]
                w = f["particles/all/angular_velocity/value"][-1, 0]
            return [float(v[1]), float(w), float(v[0])]

        touch = last_state("touch")
        classic = last_state("step")
        run([args.vibrodem, "export", scene, "--format", "lammps-input", "-o", os.path.join(wd, "lammps"),
             "--dump-every", str(steps)], log=os.path.join(wd, "export.txt"))
        run([args.lmp, "-in", "in.vibrodem", "-log", "log.lammps", "-screen", "none"], cwd=os.path.join(wd, "lammps"))
        last = read_dump(os.path.join(wd, "lammps", "traj.lammpstrj"))[-1][1]
        fine = d["t_c_wall"] / 200000
        rows.append({"k_t": k_t, "steps": steps, "dt": d["dt"],
                     "vibrodem": classic, "vibrodem_touch": touch,
                     "LAMMPS": [float(last["vy"][0]), float(last["c_spin"][0]), float(last["vx"][0])],
                     "stated_law_dt": list(stated_law(1e6, k_t, 100.0, 100.0, 0.6, -0.05, 0.1, d["dt"])),
                     "stated_law": list(stated_law(1e6, k_t, 100.0, 100.0, 0.6, -0.05, 0.1, fine)),
                     "no_wall_spring_dt": list(stated_law(1e6, 0.0, 100.0, 100.0, 0.6, -0.05, 0.1, d["dt"])),
                     "no_wall_spring": list(stated_law(1e6, 0.0, 100.0, 100.0, 0.6, -0.05, 0.1, fine))})
    return rows


def report_wall(rows):
    L = ["## One disk hitting a wall (vx = −0.05, vz = 0.1, no gravity; after the contact)", "",
         "| wall k_t | | vz | ω | vx |", "|---|---|---|---|---|"]
    for r in rows:
        for key, label in (("vibrodem", "vibrodem, contact.onset = \"step\" (as LAMMPS)"),
                           ("vibrodem_touch", "vibrodem, contact.onset = \"touch\" (default)"),
                           ("LAMMPS", "LAMMPS"),
                           ("stated_law_dt", f"stated law, integrated on its own, the codes' dt = {r['dt']:.4g}"),
                           ("stated_law", "stated law, integrated on its own, dt = t_c,wall/200000 (converged)"),
                           ("no_wall_spring_dt", "the law without the wall spring (k_t = 0), the codes' dt"),
                           ("no_wall_spring", "the law without the wall spring (k_t = 0), converged")):
            vz, om, vx = r[key]
            L.append(f"| {r['k_t']:g} | {label} | {vz:.6f} | {om:.6f} | {vx:.6f} |")
    L.append("")
    return L


def speed(args):
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    rows = []
    for n in args.ns:
        scene = os.path.join(root, "perf_configs", f"n{n}.toml")
        wd = os.path.join(args.out, f"speed_n{n}")
        sets = ["drive.phase=-1.5707963267948966", "drive.ramp_periods=0", f"time.periods={args.periods}",
                f"contact.onset='{args.onset}'"]
        setargs = [a for x in sets for a in ("--set", x)]
        run([args.vibrodem, "export", scene, "--format", "lammps-input", "-o", wd, "--dump-every", "100000000"]
            + setargs, log=os.path.join(args.out, f"export_n{n}.txt"))
        v, l = [], []
        for rep in range(args.repeats):
            def vibro():
                summ = os.path.join(wd, "summary.json")
                run([args.vibrodem, "run", scene, "--threads", "1", "--quiet", "--summary", summ] + setargs, cwd=wd)
                j = json.load(open(summ))
                v.append(j["ns_per_particle_step"])
                return j
            def lammps():
                run([args.lmp, "-in", "in.vibrodem", "-log", "log.lammps", "-screen", "none"], cwd=wd)
            order = (vibro, lammps) if rep % 2 == 0 else (lammps, vibro)
            j = None
            for f in order:
                j = f() or j
            l.append(1e9 * lammps_loop_seconds(os.path.join(wd, "log.lammps")) / (j["steps"] * j["particles"]))
        rows.append({"N": n, "steps": j["steps"], "vibrodem_ns": v, "lammps_ns": l,
                     "vibrodem_median": float(np.median(v)), "lammps_median": float(np.median(l))})
        print(f"  speed N = {n}: vibrodem {np.median(v):.3g}, LAMMPS {np.median(l):.3g} ns", file=sys.stderr)
    return rows


def report_speed(args, rows):
    L = [f"## Speed, both codes on one thread, the same run (perf_configs/n<N>.toml, drive.phase = -pi/2, "
         f"{args.periods:g} period from the crystal at rest; {args.repeats} runs each, interleaved)", "",
         "| N | steps | vibrodem ns/particle-step (median) | LAMMPS (median) | LAMMPS / vibrodem | runs vibrodem | runs LAMMPS |",
         "|---|---|---|---|---|---|---|"]
    for r in rows:
        L.append(f"| {r['N']} | {r['steps']} | **{r['vibrodem_median']:.3g}** | **{r['lammps_median']:.3g}** | "
                 f"{r['lammps_median'] / r['vibrodem_median']:.2f}× | "
                 f"{', '.join(f'{x:.3g}' for x in r['vibrodem_ns'])} | {', '.join(f'{x:.3g}' for x in r['lammps_ns'])} |")
    L.append("")
    return L


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=["bed", "wall", "all", "speed"], nargs="?", default="all")
    ap.add_argument("--vibrodem", required=True)
    ap.add_argument("--lmp", required=True)
    ap.add_argument("--out", default="lammps_compare")
    ap.add_argument("--n", type=int, default=400)
    ap.add_argument("--onset", choices=["step", "touch"], default="step",
                    help="vibrodem's contact.onset in the bed and speed runs (default step: LAMMPS's own rule)")
    ap.add_argument("--gammas", type=lambda s: [float(x) for x in s.split(",")], default=[2.0, 3.0])
    ap.add_argument("--seeds", type=lambda s: [int(x) for x in s.split(",")], default=[1, 2, 3, 4])
    ap.add_argument("--periods", type=float, default=None, help="bed: 6 (default), speed: 0.25")
    ap.add_argument("--transient", type=float, default=2.0)
    ap.add_argument("--phases", type=int, default=16)
    ap.add_argument("--static-side-walls", dest="move_side_walls", action="store_false",
                    help="only the plate moves (default: the whole cell shakes, as in vibrodem's default)")
    ap.add_argument("--set", action="append", default=[], help="a scene override for both codes, KEY=VALUE")
    ap.add_argument("--ns", type=lambda s: [int(x) for x in s.split(",")], default=[200, 400, 1600],
                    help="speed: the perf_configs scenes")
    ap.add_argument("--repeats", type=int, default=3, help="speed: runs of each code per N")
    ap.add_argument("--wall-kt", type=lambda s: [float(x) for x in s.split(",")], default=[1e4, 1e5])
    args = ap.parse_args()
    args.skipped = []
    if args.periods is None:
        args.periods = 0.25 if args.what == "speed" else 6.0
    os.makedirs(args.out, exist_ok=True)
    args.out = os.path.abspath(args.out)
    version = subprocess.run([args.lmp, "-h"], stdout=subprocess.PIPE, text=True).stdout.split("\n")
    version = next((l.strip() for l in version if "Large-scale" in l), "LAMMPS")
    lines = [f"# vibrodem and LAMMPS side by side", "",
             f"{version}; vibrodem {subprocess.run([args.vibrodem, '--version'], stdout=subprocess.PIPE, text=True).stdout.strip()}; "
             f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f} at the start "
             f"(`{' '.join(sys.argv)}`)", ""]
    results = {"lammps": version, "command": sys.argv}
    if args.what in ("wall", "all"):
        results["wall"] = wall(args)
        lines += report_wall(results["wall"])
    if args.what == "speed":
        results["speed"] = speed(args)
        lines += report_speed(args, results["speed"])
    if args.what in ("bed", "all"):
        results["bed"] = bed(args)
        figures_bed(args, results["bed"])
        lines += report_bed(args, results["bed"])
    lines += [f"Load average at the end: {os.getloadavg()[0]:.1f}.", ""]
    open(os.path.join(args.out, "results.json"), "w").write(json.dumps(results, indent=1))
    open(os.path.join(args.out, "report.md"), "w").write("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
