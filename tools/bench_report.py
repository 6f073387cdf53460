#!/usr/bin/env python3
"""Markdown report (and a plot) from a vibrodem_bench JSON file.

    bench_report.py bench.json [--machine machine.txt] [--out report.md] [--plot ns.png]
                    [--lammps lammps/results.json]

Reads Google Benchmark JSON with aggregates (median, min, max, ... over repetitions, as
tools/run_bench.sh writes it) or plain repetitions (aggregated here). Tables:
headline ns per particle-step (BM_StepPhases) by N x threads x initial state against the
recorded LAMMPS figures (docs/performance.md), the whole-period check (BM_StepPeriod), the cost over the
drive cycle (BM_PhaseProfile), the targets of the speed issue, the leave-out rows, replicas,
the two passes on their own, neighbour list, history, memory; with --lammps (tools/run_bench.sh
passes it when LAMMPS is installed) the speed of LAMMPS and vibrodem measured in the same
run by `tools/lammps_compare.sh speed`.
"""
import argparse
import json
import re
import statistics
import sys
from collections import defaultdict

# Recorded reference figures (docs/performance.md), ns per particle-step on the shaken bed
# (crystal-A, Gamma = 2, dt = t_c/50).
LAMMPS = {1: {200: 44, 400: 52, 800: 55, 1600: 64}, 2: {200: 173, 400: 124, 800: 89, 1600: 82}}
COMPACT = {1: {200: "6.5–9.4", 400: "6.7–8.9", 800: "8.9–13", 1600: "9.8–15"},
           2: {200: "25–32", 400: "14–21", 800: "10–13", 1600: "8.3–12"}}
INIT = {0: "crystal-a", 1: "random"}
STATS = ("median", "min", "max", "mean", "stddev", "cv")


def parse_name(run_name):
    parts = run_name.split("/")
    params = {}
    for p in parts[1:]:
        m = re.fullmatch(r"([A-Za-z_][A-Za-z_0-9]*):(-?\d+)", p)
        if m and m.group(1) not in ("iterations", "repeats", "threads_gb"):
            params[m.group(1)] = int(m.group(2))
    return parts[0], params


class Row:
    """One benchmark (all its repetitions): stat(metric, 'median'|'min'|...)."""

    def __init__(self, run_name):
        self.run_name = run_name
        self.family, self.params = parse_name(run_name)
        self.aggregates = {}   # aggregate name -> entry
        self.iterations = []   # plain repetitions
        self.unit = "ns"

    def metric_values(self, entry, metric):
        if metric in ("real_time", "cpu_time"):
            scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[entry.get("time_unit", "ns")]
            return entry[metric] * scale  # seconds
        return entry.get(metric)

    def stat(self, metric, which="median"):
        if which in self.aggregates:
            return self.metric_values(self.aggregates[which], metric)
        values = [self.metric_values(e, metric) for e in self.iterations]
        values = [v for v in values if v is not None]
        if not values:
            return None
        if which == "median":
            return statistics.median(values)
        if which == "min":
            return min(values)
        if which == "max":
            return max(values)
        if which == "mean":
            return statistics.fmean(values)
        return None

    def repetitions(self):
        if self.iterations:
            return len(self.iterations)
        e = self.aggregates.get("median") or next(iter(self.aggregates.values()), {})
        return e.get("repetitions", 1)


def load(path):
    with open(path) as f:
        data = json.load(f)
    rows = {}
    for b in data.get("benchmarks", []):
        name = b.get("run_name", b["name"])
        row = rows.setdefault(name, Row(name))
        if b.get("error_occurred"):
            row.error = b.get("error_message", "error")
            continue
        if b.get("run_type") == "aggregate":
            row.aggregates[b["aggregate_name"]] = b
        else:
            row.iterations.append(b)
    return data.get("context", {}), rows


def find(rows, family, **params):
    for r in rows.values():
        if r.family == family and all(r.params.get(k) == v for k, v in params.items()):
            return r
    return None


def fmt(v, digits=3):
    if v is None:
        return "–"
    if v == 0:
        return "0"
    a = abs(v)
    if a >= 100:
        return f"{v:.0f}"
    if a >= 10:
        return f"{v:.1f}"
    return f"{v:.{digits - 1}f}" if a >= 1 else f"{v:.{digits}g}"


def rng(row, metric):
    lo, hi = row.stat(metric, "min"), row.stat(metric, "max")
    if lo is None or hi is None:
        return "–"
    return f"{fmt(lo)}–{fmt(hi)}"


def ratio(a, b):
    return a / b if a and b else None


def cpu_ns(row, n):
    """ns per particle-step from the process CPU time (1-thread rows: time not descheduled)."""
    cpu = row.stat("cpu_time")
    steps = row.stat("steps_per_second")
    real = row.stat("real_time")
    if not (cpu and steps and real):
        return None
    total_steps = steps * real  # per iteration
    return cpu / (total_steps * n) * 1e9


def targets(w, rows):
    """The targets of the speed issue, each with the number of this run that decides it."""
    def ns(n, t, init=0):
        r = find(rows, "BM_StepPhases", N=n, threads=t, init=init)
        return r.stat("ns_per_particle_step") if r and not getattr(r, "error", None) else None

    def verdict(ok):
        return "–" if ok is None else ("met" if ok else "**not met**")

    lines = []
    a = ns(1600, 2)
    lines.append(("N = 1600, 2 threads ≤ 5 ns", f"{fmt(a)} ns", None if a is None else a <= 5))
    a = ns(1600, 1)
    lines.append(("N = 1600, 1 thread ≤ 9 ns", f"{fmt(a)} ns", None if a is None else a <= 9))
    one, two = ns(200, 1), ns(200, 2)
    best = min(v for v in (one, two) if v is not None) if (one or two) else None
    lines.append(("N = 200, best thread count ≤ 8 ns", f"{fmt(best)} ns (1 thread {fmt(one)}, 2 threads {fmt(two)})",
                  None if best is None else best <= 8))
    one, two = ns(1600, 1), ns(1600, 2)
    sp = ratio(one, two)
    lines.append(("2-thread speed-up ≥ 1.8 at N = 1600", f"{fmt(sp)}×", None if sp is None else sp >= 1.8))
    worst, cells = None, []
    for init in (0, 1):
        for n in (200, 400, 800, 1200, 1600):
            r = find(rows, "BM_StepPhases", N=n, threads=1, init=init)
            auto = r.stat("auto_threads") if r else None
            if not auto:
                continue
            t_auto, t_one = ns(n, int(auto), init), ns(n, 1, init)
            q = ratio(t_auto, t_one)
            if q is None:
                continue
            worst = q if worst is None else max(worst, q)
            if auto > 1:
                cells.append(f"N = {n} {INIT[init]}: {int(auto)} threads, {fmt(q)}× the 1-thread time")
    auto_text = "; ".join(cells) if cells else "1 thread at every N measured"
    # Since session 14 the count is chosen as the run goes: BM_AutoThreads measures it.
    autos = [r for r in rows.values() if r.family == "BM_AutoThreads" and r.params.get("threads") == 0]
    if autos:
        worst, cells = None, []
        for r in sorted(autos, key=lambda r: (r.params.get("gamma10"), r.params.get("N"))):
            p = r.params
            one = find(rows, "BM_AutoThreads", N=p["N"], threads=1, init=p["init"], gamma10=p["gamma10"])
            q = ratio(r.stat("ns_per_particle_step"), one.stat("ns_per_particle_step") if one else None)
            if q is None:
                continue
            worst = q if worst is None else max(worst, q)
            cells.append(f"N = {p['N']} Gamma {p['gamma10'] / 10:g}: {fmt(q)}×")
        auto_text = "BM_AutoThreads, automatic over 1 thread: " + "; ".join(cells)
    lines.append(("automatic thread count never slower than 1 thread", auto_text + (f" (worst {fmt(worst)}×)" if worst else ""),
                  None if worst is None else worst <= 1.0))
    for n in (800, 1600):
        a, b = find(rows, "BM_Replicas", N=n, replicas=1), find(rows, "BM_Replicas", N=n, replicas=2)
        if a and b:
            q = ratio(b.stat("particle_steps_per_second"), a.stat("particle_steps_per_second"))
            lines.append((f"two replicas ≥ 1.9× one (N = {n})", f"{fmt(q)}×", None if q is None else q >= 1.9))
    a = ns(1600, 2)
    period = find(rows, "BM_StepPhases", N=1600, threads=2, init=0)
    if a:
        # 200 periods of 141,333 steps (dt = t_c/50) at the 2-thread cycle average; the observers
        # cost within noise (BM_Observers), docs/performance.md runs the real thing.
        minutes = 200 * 141333 * 1600 * a * 1e-9 / 60
        lines.append(("200 periods at N = 1600 < 5 min on two cores (estimate from the 2-thread row)",
                      f"≈ {fmt(minutes)} min", minutes < 5))
    for n in (800, 1600):
        r, base = find(rows, "BM_Frictionless", N=n), find(rows, "BM_StepPhases", N=n, threads=1, init=0)
        if r and base:
            q = ratio(r.stat("ns_per_particle_step"), base.stat("ns_per_particle_step"))
            lines.append((f"frictionless cheaper than the full step (N = {n})", f"{fmt(q)}×", None if q is None else q < 1))
        off, on = find(rows, "BM_Observers", N=n, on=0), find(rows, "BM_Observers", N=n, on=1)
        if off and on:
            q = ratio(on.stat("ns_per_particle_step"), off.stat("ns_per_particle_step"))
            lines.append((f"observers off cost nothing: on / off (N = {n})", f"{fmt(q)}× (the difference is what they cost when on)", None))
    r = find(rows, "BM_StepPhases", N=1600, threads=1, init=0)
    if r:
        lines.append(("memory per disk reported", f"{fmt(r.stat('bytes_per_disk'))} bytes at N = 1600, 1 thread (table below)", True))
    lines.append(("no allocation in the step loop", "tests/unit/test_no_allocation.cpp (ctest), not a benchmark", None))
    w("## Targets of the speed issue\n")
    w("Decided by the medians of this run. Where the time goes: the cost over the drive cycle "
      "(BM_PhaseProfile) below and the profile in docs/profiling.md; what two threads can get "
      "from these two vCPUs: BM_CoreInterference (console.txt).\n")
    w("| target | this run | |")
    w("|---|---|---|")
    for name, value, ok in lines:
        w(f"| {name} | {value} | {verdict(ok)} |")
    ci = [r for r in rows.values() if r.family == "BM_CoreInterference"]
    for r in sorted(ci, key=lambda r: r.params.get("latency", 0)):
        kind = "latency-bound chain" if r.params.get("latency") else "throughput-bound loop"
        w(f"\nBM_CoreInterference, {kind}: two threads give {fmt(r.stat('speedup'))}× the throughput of one.")
    w("")


REGIMES = ((0, "resting (Gamma = 0)"), (10, "comoving (Gamma = 1)"), (20, "bouncing (Gamma = 2)"),
           (35, "convecting (Gamma = 3.5)"))


def regimes(w, rows):
    """The regimes a study visits (BM_Regimes) and the study-mix row (BM_StudyMix)."""
    have = [r for r in rows.values() if r.family == "BM_Regimes"]
    if have:
        w("## The regimes a study visits (BM_Regimes)\n")
        w("The windows of BM_StepPhases on the same bed driven at Gamma = 0 (at rest in a still box), "
          "1 (comoving), 2 (bouncing, the headline bed) and 3.5 (convecting). *× bouncing* is the row's "
          "time over the bouncing row's at the same N, threads and initial state (one run). *ns/contact* "
          "is the time over steps × the mean number of contacts.\n")
        w("| N | threads | init | regime | ns/particle-step (median) | min–max | × bouncing | "
          "contacts/disk | ns/contact |")
        w("|---|---|---|---|---|---|---|---|---|")
        for init in (0, 1):
            for threads in (1, 2):
                for n in (200, 800, 1600):
                    base = find(rows, "BM_Regimes", N=n, threads=threads, init=init, gamma10=20)
                    for g, label in REGIMES:
                        r = find(rows, "BM_Regimes", N=n, threads=threads, init=init, gamma10=g)
                        if r is None or getattr(r, "error", None):
                            continue
                        ns = r.stat("ns_per_particle_step")
                        rel = ratio(ns, base.stat("ns_per_particle_step")) if base else None
                        w(f"| {n} | {threads} | {INIT[init]} | {label} | **{fmt(ns)}** | "
                          f"{rng(r, 'ns_per_particle_step')} | {fmt(rel)} | "
                          f"{fmt(r.stat('contacts_per_disk'))} | {fmt(r.stat('ns_per_contact'))} |")
        w("")
    mix = find(rows, "BM_StudyMix")
    if mix and not getattr(mix, "error", None):
        w("## The study-mix row (BM_StudyMix)\n")
        w("The paper study's grid (perf_configs/study/paper.toml), every point stood in for by the nearest "
          "warmed-up bed (N in {200, 800, 1600}; crystal or random; comoving, bouncing or convecting by its "
          "Gamma) and weighted by its particle-steps, run as a sweep runs it: two single-thread jobs side by "
          "side. ns per particle-step is the machine's wall time per particle-step of the whole grid.\n")
        w("| study-mix ns/particle-step (median) | min–max | stand-in beds | paper study, particle-steps | "
          "paper study on this machine, 2 jobs |")
        w("|---|---|---|---|---|")
        w(f"| **{fmt(mix.stat('ns_per_particle_step'))}** | {rng(mix, 'ns_per_particle_step')} | "
          f"{fmt(mix.stat('stand_in_beds'))} | {fmt(mix.stat('paper_particle_steps'))} | "
          f"{fmt(mix.stat('paper_study_hours'))} h |")
        w("")


def packed_targets(w, rows):
    """The targets of the packed-bed issue, each with the number of this run that decides it."""
    def ns(family, **kw):
        r = find(rows, family, **kw)
        return r.stat("ns_per_particle_step") if r and not getattr(r, "error", None) else None

    lines = []
    for n in (800, 1600):
        for init in (0, 1):
            b = ns("BM_Regimes", N=n, threads=1, init=init, gamma10=20)
            for g, label in REGIMES[:2]:
                q = ratio(ns("BM_Regimes", N=n, threads=1, init=init, gamma10=g), b)
                lines.append((f"{label.split(' ')[0]} ≤ 1.3× bouncing (N = {n}, 1 thread, {INIT[init]})",
                              f"{fmt(q)}×", None if q is None else q <= 1.3))
    a = ns("BM_StepPhases", N=1600, threads=2, init=0)
    lines.append(("N = 1600, 2 threads ≤ 6 ns (bouncing)", f"{fmt(a)} ns", None if a is None else a <= 6))
    r = find(rows, "BM_StepPhases", N=200, threads=1, init=0)
    auto = int(r.stat("auto_threads")) if r and r.stat("auto_threads") else None
    a = ns("BM_StepPhases", N=200, threads=auto, init=0) if auto else None
    lines.append(("N = 200, automatic thread count ≤ 5 ns", f"{fmt(a)} ns ({auto} thread(s))", None if a is None else a <= 5))
    ceiling = None
    for c in rows.values():
        if c.family == "BM_CoreInterference" and not c.params.get("latency"):
            ceiling = c.stat("speedup")
    one, two = ns("BM_StepPhases", N=1600, threads=1, init=0), ns("BM_StepPhases", N=1600, threads=2, init=0)
    sp = ratio(one, two)
    if ceiling:
        lines.append((f"two threads ≥ 0.9 × the ceiling at N = 1600 (ceiling {fmt(ceiling)}×)",
                      f"{fmt(sp)}× = {fmt(ratio(sp, ceiling) if sp else None)} of the ceiling",
                      None if sp is None else sp >= 0.9 * ceiling))
        for n in (800, 1600):
            a, b = find(rows, "BM_Replicas", N=n, replicas=1), find(rows, "BM_Replicas", N=n, replicas=2)
            if a and b:
                q = ratio(b.stat("particle_steps_per_second"), a.stat("particle_steps_per_second"))
                lines.append((f"two replicas ≥ 0.95 × the ceiling (N = {n})", f"{fmt(q)}× = {fmt(ratio(q, ceiling) if q else None)} of the ceiling",
                              None if q is None else q >= 0.95 * ceiling))
    w("## Targets of the packed-bed issue\n")
    w("| target | this run | |")
    w("|---|---|---|")
    for name, value, ok in lines:
        w(f"| {name} | {value} | {'–' if ok is None else ('met' if ok else '**not met**')} |")
    w("")


def report(context, rows, machine_text):
    out = []
    w = out.append
    w("# vibrodem benchmark report\n")
    if machine_text:
        w("```")
        w(machine_text.strip())
        w("```\n")
    w(f"Google Benchmark context: {context.get('num_cpus', '?')} CPUs at "
      f"{context.get('mhz_per_cpu', '?')} MHz, load average at start "
      f"{', '.join(f'{x:.1f}' for x in context.get('load_avg', []))}; "
      f"library build type {context.get('library_build_type', '?')}.\n")
    w("All times are wall-clock (UseRealTime); medians with min–max over the repetitions. The "
      "machine is shared, so 2-thread rows in particular carry large noise; *CPU ns* is the "
      "same work divided by the process CPU time (for 1 thread: the time the process actually "
      "ran).\n")

    # Headline.
    w("## ns per particle-step, averaged over the drive cycle (BM_StepPhases)\n")
    w("The paper's shaken bed, docs/model.md (Lx = 20, Lz = 100, Gamma = 2, omega = 1, paper contacts, "
      "dt = t_c/50). Each repetition: 32 windows of 1/256 period, restarted from states kept at "
      "32 phases evenly spread over one warmed-up period (1/8 of a period's steps, every "
      "phase weighted equally). LAMMPS and compact-kernel figures: docs/performance.md (crystal-A).\n")
    w("| N | threads | init | ns/particle-step (median) | min–max | CPU ns | × LAMMPS time | LAMMPS | "
      "compact kernel | 2-thread speed-up | contacts/disk | pairs/disk | bytes/disk | reps |")
    w("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    headline = defaultdict(dict)
    for init in (0, 1):
        for threads in (1, 2):
            for n in (200, 400, 800, 1200, 1600):
                r = find(rows, "BM_StepPhases", N=n, threads=threads, init=init)
                if r is None:
                    continue
                if getattr(r, "error", None):
                    w(f"| {n} | {threads} | {INIT[init]} | error: {r.error} |" + " |" * 10)
                    continue
                ns = r.stat("ns_per_particle_step")
                headline[(init, threads)][n] = r
                lam = LAMMPS[threads].get(n)
                one = find(rows, "BM_StepPhases", N=n, threads=1, init=init)
                speedup = ""
                if threads == 2 and one is not None:
                    speedup = fmt(ratio(one.stat("ns_per_particle_step"), ns)) + "×"
                w(f"| {n} | {threads} | {INIT[init]} | **{fmt(ns)}** | {rng(r, 'ns_per_particle_step')} | "
                  f"{fmt(cpu_ns(r, n))} | {fmt(ratio(ns, lam))} | {lam or '–'} | "
                  f"{COMPACT[threads].get(n, '–')} | {speedup} | "
                  f"{fmt(r.stat('contacts_per_disk'))} | {fmt(r.stat('pairs_per_disk'))} | "
                  f"{fmt(r.stat('bytes_per_disk'))} | {r.repetitions()} |")
    w("\n*× LAMMPS time* < 1 means faster than LAMMPS. *contacts/disk* is contact pairs per disk "
      "(sim.contact_count()/N, mean over the 32 window ends; the coordination number is twice "
      "it). *pairs/disk*: half-list pairs per disk.\n")

    # Whole period.
    periods = [r for r in rows.values() if r.family == "BM_StepPeriod" and not getattr(r, "error", None)]
    if periods:
        w("## Check: one continuous period (BM_StepPeriod) against the phase windows\n")
        w("| N | threads | init | ns/particle-step, whole period | windows (BM_StepPhases) | period / windows | "
          "CPU ns period | CPU ns windows | CPU ratio | steps between rebuilds | contacts/disk | reps |")
        w("|---|---|---|---|---|---|---|---|---|---|---|---|")
        for r in sorted(periods, key=lambda r: (r.params.get("init"), r.params.get("threads"), r.params.get("N"))):
            p = r.params
            ph = find(rows, "BM_StepPhases", N=p["N"], threads=p["threads"], init=p["init"])
            a = r.stat("ns_per_particle_step")
            b = ph.stat("ns_per_particle_step") if ph else None
            ca, cb = cpu_ns(r, p["N"]), (cpu_ns(ph, p["N"]) if ph else None)
            w(f"| {p['N']} | {p['threads']} | {INIT[p['init']]} | {fmt(a)} | {fmt(b)} | {fmt(ratio(a, b))} | "
              f"{fmt(ca)} | {fmt(cb)} | {fmt(ratio(ca, cb))} | "
              f"{fmt(r.stat('steps_between_rebuilds'))} | {fmt(r.stat('contacts_per_disk'))} | {r.repetitions()} |")
        w("\nThe windows are short (552 steps) and start from a fresh list, so their "
          "steps-between-rebuilds is not meaningful; the whole period gives it.\n")

    # The threads' split of the bands: by measured band cost against equal.
    splits = [r for r in rows.values() if r.family == "BM_ThreadSplit" and r.params.get("balanced") == 1
              and not getattr(r, "error", None)]
    if splits:
        w("## The threads' split of the bands (BM_ThreadSplit): by band cost against equal\n")
        w("| N | threads | init | Gamma | equal split | by band cost | ratio | split changes | reps |")
        w("|---|---|---|---|---|---|---|---|---|")
        for r in sorted(splits, key=lambda r: (r.params.get("init"), r.params.get("gamma10"))):
            p = r.params
            eq = find(rows, "BM_ThreadSplit", N=p["N"], threads=p["threads"], init=p["init"],
                      gamma10=p["gamma10"], balanced=0)
            a = eq.stat("ns_per_particle_step") if eq else None
            b = r.stat("ns_per_particle_step")
            w(f"| {p['N']} | {p['threads']} | {INIT[p['init']]} | {p['gamma10'] / 10:g} | {fmt(a)} | "
              f"{fmt(b)} | {fmt(ratio(b, a))} | {fmt(r.stat('split_changes'))} | {r.repetitions()} |")
        w("\nOne whole period each, ns per particle-step (medians); ratio < 1: the split by "
          "measured band cost is faster. Which thread runs a band changes no bit.\n")

    # The automatic thread count against one and two threads fixed.
    autos = [r for r in rows.values() if r.family == "BM_AutoThreads" and r.params.get("threads") == 0
             and not getattr(r, "error", None)]
    if autos:
        w("## The automatic thread count (BM_AutoThreads): against one and two threads\n")
        w("| N | init | Gamma | 1 thread | 2 threads | automatic | auto / best | auto / 1 thread | "
          "steps on 1 thread | switches | reps |")
        w("|---|---|---|---|---|---|---|---|---|---|---|")
        for r in sorted(autos, key=lambda r: (r.params.get("gamma10"), r.params.get("init"), r.params.get("N"))):
            p = r.params
            fixed = {t: find(rows, "BM_AutoThreads", N=p["N"], threads=t, init=p["init"], gamma10=p["gamma10"])
                     for t in (1, 2)}
            one, two = (fixed[t].stat("ns_per_particle_step") if fixed[t] else None for t in (1, 2))
            a = r.stat("ns_per_particle_step")
            best = min(x for x in (one, two) if x is not None) if (one or two) else None
            share = r.stat("one_thread_share")
            w(f"| {p['N']} | {INIT[p['init']]} | {p['gamma10'] / 10:g} | {fmt(one)} | {fmt(two)} | {fmt(a)} | "
              f"{fmt(ratio(a, best))} | {fmt(ratio(a, one))} | "
              f"{'–' if share is None else f'{100 * share:.0f} %'} | {fmt(r.stat('thread_switches'))} | "
              f"{r.repetitions()} |")
        w("\nOne whole period each from a new simulation, ns per particle-step (medians). The automatic "
          "count runs chunks of about 2^21 particle-steps on one thread or two and keeps the faster, "
          "probing the other now and then; its probes are part of its time.\n")

    # Phase profile.
    profiles = [r for r in rows.values() if r.family == "BM_PhaseProfile" and not getattr(r, "error", None)]
    if profiles:
        w("## Cost over the drive cycle (BM_PhaseProfile, crystal-a)\n")
        w("Window k starts k/32 of a period after drive phase pi (plate at mid-stroke, moving down). "
          "t: ns per particle-step in the window (median over repetitions); c: contact pairs per "
          "disk at its start (warm-up).\n")
        header = "| k |" + "".join(
            f" t N={r.params['N']} {r.params.get('threads', 1)}thr | c N={r.params['N']} |" for r in profiles)
        w(header)
        w("|---|" + "---|---|" * len(profiles))
        for k in range(32):
            cells = []
            for r in profiles:
                cells.append(fmt(r.stat(f"t_{k:02d}")))
                cells.append(fmt(r.stat(f"c_{k:02d}")))
            if all(c == "–" for c in cells):
                continue
            w(f"| {k} | " + " | ".join(cells) + " |")
        w("")

    targets(w, rows)
    packed_targets(w, rows)
    regimes(w, rows)

    # Leave-outs.
    w("## Leave-out rows (1 thread, crystal-a; ratio to the full step of the same N)\n")
    w("| variant | N | ns/particle-step (median) | min–max | full step | ratio | contacts/disk |")
    w("|---|---|---|---|---|---|---|")
    for fam, label in (("BM_Frictionless", "frictionless (mu = 0: no history, no spin)"),
                       ("BM_GeneralSizes", "general kernels (per-disk sizes read, not the one size)"),
                       ("BM_StaticBox", "static box, bed at rest (force-loop proxy)")):
        for n in (800, 1600):
            r = find(rows, fam, N=n)
            if r is None or getattr(r, "error", None):
                continue
            base = find(rows, "BM_StepPhases", N=n, threads=1, init=0)
            a = r.stat("ns_per_particle_step")
            b = base.stat("ns_per_particle_step") if base else None
            w(f"| {label} | {n} | {fmt(a)} | {rng(r, 'ns_per_particle_step')} | {fmt(b)} | {fmt(ratio(a, b))} | "
              f"{fmt(r.stat('contacts_per_disk'))} |")
    for n in (800, 1600):
        off, on = find(rows, "BM_Observers", N=n, on=0), find(rows, "BM_Observers", N=n, on=1)
        if off and on:
            a, b = on.stat("ns_per_particle_step"), off.stat("ns_per_particle_step")
            w(f"| observers all on vs off (run_scene, 1/4 period) | {n} | {fmt(a)} | "
              f"{rng(on, 'ns_per_particle_step')} | {fmt(b)} (off, {rng(off, 'ns_per_particle_step')}) | "
              f"{fmt(ratio(a, b))} | – |")
    w("")

    # Replicas.
    reps = [(n, find(rows, "BM_Replicas", N=n, replicas=1), find(rows, "BM_Replicas", N=n, replicas=2))
            for n in (800, 1600)]
    if any(a and b for _, a, b in reps):
        w("## Two independent replicas on the two cores (BM_Replicas)\n")
        w("| N | 1 replica: Mparticle-steps/s | 2 replicas: Mparticle-steps/s | throughput ratio | "
          "2-thread single bed (BM_StepPhases), same ratio |")
        w("|---|---|---|---|---|")
        for n, a, b in reps:
            if not (a and b):
                continue
            ta, tb = a.stat("particle_steps_per_second"), b.stat("particle_steps_per_second")
            one = find(rows, "BM_StepPhases", N=n, threads=1, init=0)
            two = find(rows, "BM_StepPhases", N=n, threads=2, init=0)
            st = ratio(one.stat("ns_per_particle_step"), two.stat("ns_per_particle_step")) if one and two else None
            w(f"| {n} | {fmt(ta / 1e6)} ({fmt(a.stat('particle_steps_per_second', 'min') / 1e6)}–"
              f"{fmt(a.stat('particle_steps_per_second', 'max') / 1e6)}) | {fmt(tb / 1e6)} "
              f"({fmt(b.stat('particle_steps_per_second', 'min') / 1e6)}–"
              f"{fmt(b.stat('particle_steps_per_second', 'max') / 1e6)}) | {fmt(ratio(tb, ta))}× | "
              f"{fmt(st)}× |")
        w("")

    # The two passes of a step on their own.
    passes = [r for r in rows.values() if r.family in ("BM_PairPass", "BM_DiskPass") and not getattr(r, "error", None)]
    if passes:
        w("## The two passes on their own (BM_PairPass, BM_DiskPass; 1 thread, every band)\n")
        w("From kept states of the crystal-A bed: phase 2 of 32 is free flight, 14 the bed on the plate. "
          "On their own the passes run over all bands one after the other, so their data come from L2 at "
          "large N; in a step each band's disk pass follows its pair pass on data still in L1.\n")
        w("| pass | N | phase | ns per disk (median) | min–max | contacts/disk |")
        w("|---|---|---|---|---|---|")
        for r in sorted(passes, key=lambda r: (r.family, r.params.get("N", 0), r.params.get("phase", 0))):
            label = "pair pass (force loop)" if r.family == "BM_PairPass" else "disk pass (integration)"
            w(f"| {label} | {r.params.get('N')} | {r.params.get('phase')} | {fmt(r.stat('ns_per_disk'))} | "
              f"{rng(r, 'ns_per_disk')} | {fmt(r.stat('contacts_per_disk'))} |")
        w("")

    # Neighbour list and history.
    w("## Neighbour list and contact history (packed bed at rest)\n")
    w("| benchmark | N | time (median) | min–max | ns per disk or key | amortised ns/particle-step |")
    w("|---|---|---|---|---|---|")
    for fam in ("BM_NeighborBuild", "BM_Rebuild", "BM_HistoryInsert", "BM_HistoryFind"):
        for r in sorted((r for r in rows.values() if r.family == fam), key=lambda r: sorted(r.params.items())):
            if getattr(r, "error", None):
                continue
            n = r.params["N"]
            t = r.stat("real_time")
            lo, hi = r.stat("real_time", "min"), r.stat("real_time", "max")
            per = r.stat("ns_per_disk") if r.stat("ns_per_disk") is not None else r.stat("ns_per_key")
            amort = "–"
            if fam == "BM_Rebuild":
                period = find(rows, "BM_StepPeriod", N=n, threads=1, init=0)
                between = period.stat("steps_between_rebuilds") if period else None
                if between:
                    amort = fmt(t * 1e9 / (between * n)) + f" (every {fmt(between)} steps)"
            extra = ", ".join(f"{k}={v}" for k, v in r.params.items() if k != "N")
            w(f"| {fam}{' (' + extra + ')' if extra else ''} | {n} | {fmt(t * 1e6)} µs | "
              f"{fmt(lo * 1e6) if lo else '–'}–{fmt(hi * 1e6) if hi else '–'} µs | {fmt(per)} | {amort} |")
    w("")

    # Memory.
    w("## Memory per disk (Simulation::bytes()/N)\n")
    w("| N | " + " | ".join(f"{INIT[i]}, {t} thr" for i in (0, 1) for t in (1, 2) if headline.get((i, t))) + " |")
    cols = [(i, t) for i in (0, 1) for t in (1, 2) if headline.get((i, t))]
    w("|---|" + "---|" * len(cols))
    for n in (200, 400, 800, 1200, 1600):
        cells = []
        for c in cols:
            r = headline[c].get(n)
            cells.append(fmt(r.stat("bytes_per_disk")) if r else "–")
        w(f"| {n} | " + " | ".join(cells) + " |")
    w("")
    return "\n".join(out) + "\n", headline


def plot(headline, path, measured=None):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4.5))
    colors = {1: "tab:blue", 2: "tab:orange"}
    for (init, threads), by_n in sorted(headline.items()):
        ns = sorted(by_n)
        med = [by_n[n].stat("ns_per_particle_step") for n in ns]
        lo = [m - by_n[n].stat("ns_per_particle_step", "min") for n, m in zip(ns, med)]
        hi = [by_n[n].stat("ns_per_particle_step", "max") - m for n, m in zip(ns, med)]
        ax.errorbar(ns, med, yerr=[lo, hi], color=colors[threads], capsize=3, marker="o",
                    linestyle="-" if init == 0 else "--", label=f"vibrodem {threads} thread(s), {INIT[init]}")
    for threads, ref in LAMMPS.items():
        ax.plot(sorted(ref), [ref[n] for n in sorted(ref)], color=colors[threads], marker="x",
                linestyle=":", alpha=0.6, label=f"LAMMPS {threads} thread(s)")
    if measured and measured.get("speed"):
        rows = measured["speed"]
        ax.plot([r["N"] for r in rows], [r["lammps_median"] for r in rows], color="black", marker="s",
                linestyle="-", label="LAMMPS 1 thread, this run")
        ax.plot([r["N"] for r in rows], [r["vibrodem_median"] for r in rows], color="gray", marker="s",
                linestyle="-", label="vibrodem 1 thread beside it")
    ax.set_xlabel("N (disks)")
    ax.set_ylabel("ns per particle-step (median, min–max)")
    ax.set_yscale("log")
    ax.set_title("Shaken bed, Gamma = 2, averaged over the drive cycle")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("json")
    ap.add_argument("--machine", help="machine.txt written by tools/run_bench.sh")
    ap.add_argument("--out", help="report.md (default: stdout)")
    ap.add_argument("--plot", help="PNG of ns per particle-step against N")
    ap.add_argument("--lammps", help="results.json of tools/lammps_compare.sh speed (LAMMPS rows)")
    a = ap.parse_args()
    context, rows = load(a.json)
    machine = ""
    if a.machine:
        try:
            with open(a.machine) as f:
                machine = f.read()
        except OSError as e:
            print(f"bench_report.py: {e}", file=sys.stderr)
    text, headline = report(context, rows, machine)
    measured = None
    if a.lammps:
        # LAMMPS rows of this machine and run (tools/lammps_compare.py speed): its report section.
        try:
            with open(a.lammps) as f:
                measured = json.load(f)
            with open(a.lammps.replace("results.json", "report.md")) as f:
                section = f.read().split("\n## ", 1)
            if len(section) > 1:
                text += f"\n## LAMMPS in the same run\n\n{measured.get('lammps', 'LAMMPS')}.\n\n## {section[1]}"
        except (OSError, ValueError) as e:
            print(f"bench_report.py: --lammps: {e}", file=sys.stderr)
            measured = None
    if a.out:
        with open(a.out, "w") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    if a.plot and headline:
        plot(headline, a.plot, measured)


if __name__ == "__main__":
    main()
