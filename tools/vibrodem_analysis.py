"""Shared analysis for vibrodem's figure tools: reading tables and trajectories, fits, local order.

Fits
  weighted_line(x, y, sigma)        least squares line with its covariance
  arrhenius_fit(K_m, p_s, err)      ln p_s = ln p0 - E_b / K_m  (docs/model.md, "Arrhenius fit of p_s")
  two_segment_fit(x, y, sigma)      breakpoint search: two lines fitted separately on either
                                    side of the best split, kept when the BIC prefers them
  bootstrap_breakpoint(x, seeds)    that break's median and 16-84 % range, resampling seeds
Study points (aggregate.csv / results.csv with seeds)
  load_points(path)                 one record per physical point: means, sems, verdict
                                    fractions, pooled p_s (pooled_slip: binomial, 3/n bound)
  transition_band(gamma, fraction)  the band where a verdict switches on, flip-backs reported
  drift(series), drift_over_seeds   second-half minus first-half mean in units of its error
Local order (keep in sync with src/observers/local_order.cpp and the [measure] defaults)
  psi_n(positions, cutoff, n)       |(1/n_i) sum_j exp(i n theta_ij)| over centres closer than cutoff
  order_classes(positions, ...)     0 disordered, 1 hexagonal (psi_6 > 0.7), 2 square (psi_4 > 0.7)
"""

import csv
import math
import os

import numpy as np

NEIGHBOR_CUTOFF = 1.2   # measure.neighbor_cutoff [sigma]
HEX_THRESHOLD = 0.7     # measure.hex_threshold
SQUARE_THRESHOLD = 0.7  # measure.square_threshold
DISORDERED, HEXAGONAL, SQUARE = 0, 1, 2
CLASS_NAMES = {DISORDERED: "disordered", HEXAGONAL: "hexagonal", SQUARE: "square"}


class ToolError(Exception):
    """A problem to report on one line (missing file, column, dataset) before exiting non-zero."""


# ---------------------------------------------------------------------------------------------
# Results tables (results.csv of `vibrodem sweep`)

class Table:
    """Columns of results.csv as lists of strings, with typed accessors that name what is missing."""

    def __init__(self, path):
        if not os.path.isfile(path):
            raise ToolError(f"{path}: no such file (the results.csv written by `vibrodem sweep`)")
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            if reader.fieldnames is None:
                raise ToolError(f"{path}: empty file")
            self.columns = list(reader.fieldnames)
            self.rows = list(reader)
        self.path = path

    def __len__(self):
        return len(self.rows)

    def require(self, *names, hint=""):
        missing = [n for n in names if n not in self.columns]
        if missing:
            raise ToolError(f"{self.path}: no column {', '.join(repr(m) for m in missing)}"
                            + (f" ({hint})" if hint else ""))
        for n in names:
            if all(r[n] == "" for r in self.ok_rows()):
                raise ToolError(f"{self.path}: column '{n}' is empty in every finished row"
                                + (f" ({hint})" if hint else ""))

    def ok_rows(self):
        return [r for r in self.rows if r.get("status", "ok") == "ok"]

    def numbers(self, name, rows=None):
        rows = self.ok_rows() if rows is None else rows
        return np.array([to_float(r.get(name, "")) for r in rows])

    def strings(self, name, rows=None, default=""):
        rows = self.ok_rows() if rows is None else rows
        return [r.get(name, default) or default for r in rows]


def to_float(text):
    text = (text or "").strip().lower()
    if text in ("", "nan", "none", "null"):
        return math.nan
    if text == "true":
        return 1.0
    if text == "false":
        return 0.0
    try:
        return float(text)
    except ValueError:
        return math.nan


OBSERVER_HINT = {
    "s_c": "the sweep's scene needs [measure] tracers = true",
    "s_b": "the sweep's scene needs [measure] tracers = true",
    "convecting": "the sweep's scene needs [measure] tracers = true",
    "bouncing": "the sweep's scene needs [measure] tracers = true",
    "T_g_star": "the sweep's scene needs [measure] temperature = true",
    "p_s": "the sweep's scene needs [measure] slip = true",
    "p_s_stderr": "the sweep's scene needs [measure] slip = true",
}


def hint_for(*names):
    hints = sorted({OBSERVER_HINT[n] for n in names if n in OBSERVER_HINT})
    return "; ".join(hints) + ("; were the observers built into this vibrodem?" if hints else "")


# ---------------------------------------------------------------------------------------------
# Fits

def weighted_line(x, y, sigma=None):
    """Fit y = a + b x by weighted least squares (weights 1/sigma^2).

    Returns dict(a, b, cov (2x2, of a and b), chi2, dof, n). With sigma given, the covariance
    is scaled by max(1, chi2/dof) so that scatter beyond the stated errors widens the
    uncertainty; without sigma it is the usual residual-based estimate.
    """
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    n = len(x)
    if n < 2 or len(np.unique(x)) < 2:
        raise ValueError(f"a line needs at least 2 distinct x values (have {len(np.unique(x))})")
    w = np.ones(n) if sigma is None else 1.0 / np.asarray(sigma, float) ** 2
    A = np.column_stack([np.ones(n), x])
    AtW = A.T * w
    normal = AtW @ A
    cov = np.linalg.inv(normal)
    a, b = cov @ (AtW @ y)
    r = y - (a + b * x)
    chi2 = float(np.sum(w * r * r))
    dof = n - 2
    if sigma is None:
        cov = cov * (chi2 / dof if dof > 0 else math.nan)
    elif dof > 0:
        cov = cov * max(1.0, chi2 / dof)
    return {"a": float(a), "b": float(b), "cov": cov, "chi2": chi2, "dof": dof, "n": n,
            "x_min": float(x.min()), "x_max": float(x.max())}


def arrhenius_fit(k_m, p_s, p_s_err=None):
    """ln p_s = ln p0 - E_b / K_m, fitted against 1/K_m; weights from p_s_err (delta ln p = err/p).

    Points with p_s <= 0 (no slip seen) are dropped: their logarithm does not exist.
    Returns dict(E_b, E_b_err, ln_p0, ln_p0_err, n, chi2, dof, k_min, k_max).
    """
    k_m = np.asarray(k_m, float)
    p_s = np.asarray(p_s, float)
    keep = np.isfinite(k_m) & np.isfinite(p_s) & (p_s > 0) & (k_m > 0)
    sigma = None
    if p_s_err is not None:
        err = np.asarray(p_s_err, float)
        keep &= np.isfinite(err) & (err > 0)
        sigma = err[keep] / p_s[keep]
    if keep.sum() < 2:
        raise ValueError(f"an Arrhenius fit needs at least 2 points with p_s > 0 (have {keep.sum()})")
    fit = weighted_line(1.0 / k_m[keep], np.log(p_s[keep]), sigma)
    return {"E_b": -fit["b"], "E_b_err": math.sqrt(fit["cov"][1, 1]),
            "ln_p0": fit["a"], "ln_p0_err": math.sqrt(fit["cov"][0, 0]),
            "n": fit["n"], "chi2": fit["chi2"], "dof": fit["dof"],
            "k_min": float(k_m[keep].min()), "k_max": float(k_m[keep].max())}


def _bic(chi2, n, k):
    return n * math.log(max(chi2, 1e-300) / n) + k * math.log(n)


def two_segment_fit(x, y, sigma=None, min_points=3):
    """Breakpoint search: try every split of the x-sorted points into two runs of at least
    min_points, fit a line to each side separately and keep the split with the least total
    (weighted) squared residual. The break is `significant` when the Bayesian information
    criterion prefers the two lines (5 parameters: two lines and the split) over one (2).

    Returns dict(single, segments=[left, right] or [single], break_x (midway between the two
    points either side of the split, or None), significant).
    """
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    s = None if sigma is None else np.asarray(sigma, float)
    order = np.argsort(x)
    x, y = x[order], y[order]
    s = None if s is None else s[order]
    n = len(x)
    single = weighted_line(x, y, s)
    w = np.ones(n) if s is None else 1.0 / s ** 2

    def sse(fit, lo, hi):
        r = y[lo:hi] - (fit["a"] + fit["b"] * x[lo:hi])
        return float(np.sum(w[lo:hi] * r * r))

    best = None
    for k in range(min_points, n - min_points + 1):
        if x[k - 1] == x[k]:
            continue
        left = weighted_line(x[:k], y[:k], None if s is None else s[:k])
        right = weighted_line(x[k:], y[k:], None if s is None else s[k:])
        total = sse(left, 0, k) + sse(right, k, n)
        if best is None or total < best[0]:
            best = (total, k, left, right)
    result = {"single": single, "segments": [single], "break_x": None, "significant": False}
    if best is None:
        return result
    total, k, left, right = best
    single_sse = sse(single, 0, n)
    significant = _bic(total, n, 5) < _bic(single_sse, n, 2)
    result.update(break_x=0.5 * (x[k - 1] + x[k]), split_index=int(k), significant=bool(significant),
                  candidate=[left, right], gap=(float(x[k - 1]), float(x[k])))
    if significant:
        result["segments"] = [left, right]
    return result


# ---------------------------------------------------------------------------------------------
# Local order

def psi_n(positions, n, cutoff=NEIGHBOR_CUTOFF):
    """|psi_n| of every disk over the neighbours whose centres are closer than cutoff; also their count."""
    from scipy.spatial import cKDTree

    p = np.asarray(positions, float)
    tree = cKDTree(p)
    pairs = tree.query_pairs(cutoff, output_type="ndarray")
    total = np.zeros(len(p), complex)
    count = np.zeros(len(p), int)
    if len(pairs):
        i, j = pairs[:, 0], pairs[:, 1]
        d = p[j] - p[i]
        theta = np.arctan2(d[:, 1], d[:, 0])
        e = np.exp(1j * n * theta)
        np.add.at(total, i, e)
        np.add.at(total, j, e * np.exp(1j * n * math.pi))  # theta_ji = theta_ij + pi
        np.add.at(count, i, 1)
        np.add.at(count, j, 1)
    psi = np.where(count > 0, np.abs(total) / np.maximum(count, 1), 0.0)
    return psi, count


def order_classes(positions, cutoff=NEIGHBOR_CUTOFF, hex_threshold=HEX_THRESHOLD,
                  square_threshold=SQUARE_THRESHOLD):
    """Class of each disk (HEXAGONAL, SQUARE, DISORDERED) and its psi_6, psi_4."""
    psi6, _ = psi_n(positions, 6, cutoff)
    psi4, _ = psi_n(positions, 4, cutoff)
    cls = np.full(len(psi6), DISORDERED, int)
    cls[psi4 > square_threshold] = SQUARE
    cls[psi6 > hex_threshold] = HEXAGONAL
    return cls, psi6, psi4


def hexagonal_lattice(rows, columns, spacing=1.0):
    """Centres of a perfect hexagonal patch (rows horizontal), for tests."""
    pts = []
    for r in range(rows):
        for c in range(columns):
            pts.append(((c + 0.5 * (r % 2)) * spacing, r * spacing * math.sqrt(3) / 2))
    return np.array(pts)


# ---------------------------------------------------------------------------------------------
# Trajectories (H5MD written by vibrodem)

def open_h5(path):
    import h5py

    if not os.path.isfile(path):
        raise ToolError(f"{path}: no such file (an H5MD trajectory written by `vibrodem run`)")
    try:
        return h5py.File(path, "r")
    except OSError as e:
        raise ToolError(f"{path}: not a readable HDF5 file ({e})")


def dataset(f, name):
    if name not in f:
        raise ToolError(f"{f.filename}: no dataset /{name}")
    return f[name]


def measure_settings(f):
    """neighbor_cutoff, hex_threshold, square_threshold from the scene stored in the file
    (parameters/scene, TOML), falling back to the defaults above."""
    out = {"neighbor_cutoff": NEIGHBOR_CUTOFF, "hex_threshold": HEX_THRESHOLD,
           "square_threshold": SQUARE_THRESHOLD}
    try:
        import tomllib

        text = f["parameters/scene"][()]
        text = text.decode() if isinstance(text, bytes) else str(text)
        measure = tomllib.loads(text).get("measure", {})
        for k in out:
            if k in measure:
                out[k] = float(measure[k])
    except Exception:  # no scene text, older Python, or a scene that tomllib cannot read
        pass
    return out


# ---------------------------------------------------------------------------------------------
# Points of a study with seeds: aggregate.csv (one row per physical point) and results.csv
# (one row per seed). A plain results.csv without seeds gives one point per row (n_ok = 1).

SEED_KEY = "particles.seed"
POINT_OBSERVABLES = ["s_c", "s_b", "T_g_star", "p_s", "p_s_stderr", "hexagonal_fraction",
                     "wall_seconds", "ns_per_particle_step"]
VERDICTS = ["bouncing", "convecting"]


def grid_columns(columns, stop):
    """The grid keys of a sweep table: the columns between `point` and `stop` (status in
    results.csv, n_seeds in aggregate.csv)."""
    if "point" in columns and stop in columns:
        return columns[columns.index("point") + 1:columns.index(stop)]
    return []


def strip_seed(name):
    """The point name without its seed part (`..._seed3` -> `...`)."""
    import re

    return re.sub(r"_seed[0-9]+(?=_|$)", "", name or "")


def sample_sem(values):
    """Mean and standard error (sample sd / sqrt(n)) of the finite values; sem nan when n < 2."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if len(v) == 0:
        return math.nan, math.nan, 0
    if len(v) < 2:
        return float(v[0]), math.nan, 1
    return float(v.mean()), float(v.std(ddof=1) / math.sqrt(len(v))), len(v)


def pooled_slip(slips_total, disk_periods):
    """Pooled p_s = slips / disk-periods with its binomial error sqrt(p(1-p)/n); with no slip
    seen the error is undefined and the 95 % upper bound is 3/n (the 'rule of three':
    (1 - p)^n = 0.05 at p = -ln(0.05)/n = 3.0/n). Returns (p, err, upper95)."""
    if not (np.isfinite(slips_total) and np.isfinite(disk_periods)) or disk_periods <= 0:
        return math.nan, math.nan, math.nan
    p = slips_total / disk_periods
    if slips_total == 0:
        return 0.0, math.nan, 3.0 / disk_periods
    return p, math.sqrt(p * (1 - p) / disk_periods), math.nan


def _point_key(row, keys):
    if keys:
        return tuple(row.get(k, "") for k in keys if k != SEED_KEY)
    return (strip_seed(row.get("point", "")), row.get("N", ""), row.get("init", ""), row.get("Gamma", ""))


def _summarise(rows, name):
    """A point's record from its ok per-seed rows of results.csv."""
    first = rows[0]
    p = {"name": name, "init": first.get("init", "") or "unknown", "n_ok": len(rows),
         "seeds": rows, "mean": {}, "sem": {}, "fraction": {}}
    for k in ("N", "Gamma", "K_m", "N_l"):
        p[k] = to_float(first.get(k, ""))
    for x in POINT_OBSERVABLES:
        m, s, _ = sample_sem([to_float(r.get(x, "")) for r in rows])
        p["mean"][x], p["sem"][x] = m, s
    for v in VERDICTS:
        vals = [to_float(r.get(v, "")) for r in rows]
        vals = [x for x in vals if np.isfinite(x)]
        p["fraction"][v] = float(np.mean(vals)) if vals else math.nan
    slips = [to_float(r.get("slips_total", "")) for r in rows]
    periods = [to_float(r.get("disk_periods", "")) for r in rows]
    if rows and all(np.isfinite(slips)) and all(np.isfinite(periods)):
        p["slips_total"], p["disk_periods"] = float(sum(slips)), float(sum(periods))
        p["p_s_pooled"], p["p_s_pooled_err"], p["p_s_upper95"] = pooled_slip(sum(slips), sum(periods))
        p["slip_source"] = "pooled"
    else:
        # No counts (an older results.csv): the mean p_s with the sem over seeds, or with one
        # seed the run's own standard error over its periods.
        p["slips_total"] = p["disk_periods"] = math.nan
        p["p_s_pooled"] = p["mean"]["p_s"]
        p["p_s_pooled_err"] = p["sem"]["p_s"] if len(rows) > 1 else p["mean"]["p_s_stderr"]
        p["p_s_upper95"] = math.nan
        p["slip_source"] = "mean"
    return p


def load_points(path, results_path=None):
    """Physical points of a study table. `path` is aggregate.csv (has `n_seeds`) or results.csv.
    For aggregate.csv the per-seed rows come from results_path or results.csv next to it (when
    present), matched on the grid values other than particles.seed. Returns (points, info)."""
    t = Table(path)
    info = {"table": path, "kind": "aggregate" if "n_seeds" in t.columns else "results", "results": None}
    if info["kind"] == "results":
        keys = grid_columns(t.columns, "status")
        groups = {}
        for r in t.ok_rows():
            groups.setdefault(_point_key(r, keys), []).append(r)
        info["results"] = path
        info["columns"] = t.columns
        return [_summarise(rows, strip_seed(rows[0].get("point", ""))) for rows in groups.values()], info
    keys = grid_columns(t.columns, "n_seeds")
    info["columns"] = t.columns
    per_seed = {}
    rp = results_path or os.path.join(os.path.dirname(os.path.abspath(path)), "results.csv")
    if os.path.isfile(rp):
        rt = Table(rp)
        rkeys = grid_columns(rt.columns, "status")
        for r in rt.ok_rows():
            per_seed.setdefault(_point_key(r, rkeys), []).append(r)
        info["results"] = rp
    points = []
    for r in t.rows:
        if to_float(r.get("n_ok", "1")) == 0:
            continue
        p = {"name": r.get("point", ""), "init": r.get("init", "") or "unknown",
             "n_ok": int(to_float(r.get("n_ok", "1"))), "seeds": per_seed.get(_point_key(r, keys), []),
             "mean": {}, "sem": {}, "fraction": {}}
        for k in ("N", "Gamma", "K_m", "N_l"):
            p[k] = to_float(r.get(k, ""))
        for x in POINT_OBSERVABLES:
            p["mean"][x] = to_float(r.get(x + "_mean", ""))
            p["sem"][x] = to_float(r.get(x + "_sem", ""))
        for v in VERDICTS:
            p["fraction"][v] = to_float(r.get(v + "_fraction", ""))
        for k in ("slips_total", "disk_periods", "p_s_pooled", "p_s_pooled_err", "p_s_upper95"):
            p[k] = to_float(r.get(k, ""))
        p["slip_source"] = "pooled"
        points.append(p)
    return points, info


def require_point_values(points, info, what, hint=""):
    """Refuse (ToolError) when no point has `what` ('T_g_star', 'bouncing', 'p_s'): names the
    column of the table that is missing."""
    cols = info.get("columns", [])
    if info["kind"] == "aggregate":
        need = {"bouncing": ["bouncing_fraction", "convecting_fraction"], "p_s": ["p_s_pooled"]}.get(
            what, [what + "_mean"])
    else:
        need = {"bouncing": ["bouncing", "convecting"]}.get(what, [what])
    missing = [c for c in need if c not in cols]
    if missing:
        raise ToolError(f"{info['table']}: no column {', '.join(repr(m) for m in missing)}"
                        + (f" ({hint})" if hint else ""))


# ---------------------------------------------------------------------------------------------
# Phase boundaries from seed fractions

def transition_band(gamma, fraction):
    """Where a verdict switches on along Gamma, from the fraction of seeds saying yes.

    A point says yes when more than half of its seeds do, no when fewer than half do; exactly
    half is undecided and is neither (it lies inside the band, so it widens the band rather
    than being rounded either way). The band runs from the last `no` below the first `yes` to
    that first `yes`. Points above the first `yes` that say `no` again are flip-backs: they are
    reported, not drawn as another boundary.

    Returns dict(status = 'band' | 'below_grid' (yes already at the lowest Gamma) | 'not_reached',
    Gamma_low, Gamma_high, Gamma (midpoint), undecided (Gammas at exactly half inside the band),
    flip_back (Gammas above the onset saying no), fractions).
    """
    g = np.asarray(gamma, float)
    f = np.asarray(fraction, float)
    keep = np.isfinite(g) & np.isfinite(f)
    order = np.argsort(g[keep])
    g, f = g[keep][order], f[keep][order]
    out = {"status": "not_reached", "Gamma_low": None, "Gamma_high": None, "Gamma": None,
           "undecided": [], "flip_back": [], "fractions": [[float(a), float(b)] for a, b in zip(g, f)]}
    yes = np.flatnonzero(f > 0.5)
    if len(yes) == 0:
        out["undecided"] = [float(x) for x in g[f == 0.5]]
        return out
    j = int(yes[0])
    out["Gamma_high"] = float(g[j])
    no_below = np.flatnonzero(f[:j] < 0.5)
    if len(no_below):
        i = int(no_below[-1])
        out.update(status="band", Gamma_low=float(g[i]), Gamma=0.5 * float(g[i] + g[j]),
                   undecided=[float(x) for x in g[i + 1:j]])
    else:
        out.update(status="below_grid", undecided=[float(x) for x in g[:j]])
    out["flip_back"] = [float(x) for x in g[j + 1:][f[j + 1:] < 0.5]]
    return out


# ---------------------------------------------------------------------------------------------
# Breakpoint with a bootstrap over seeds

def break_crossing(res):
    """The break of a two_segment_fit result as the crossing of its two lines, kept inside the
    gap between the points either side of the split (the data cannot place it elsewhere)."""
    left, right = res["candidate"]
    k = res["split_index"]
    lo, hi = res["gap"]
    db = left["b"] - right["b"]
    x = (right["a"] - left["a"]) / db if db != 0 else 0.5 * (lo + hi)
    return float(min(max(x, lo), hi)) if k else None


def bootstrap_breakpoint(x, seed_values, n_boot=400, min_points=3, rng=None, transform=np.log10):
    """Resample the seeds within each point (with replacement), average, refit the two-segment
    fit of transform(mean) against x, and collect the break (break_crossing) and both slopes.

    x: one value per point; seed_values: per point, the per-seed values. Points with fewer than
    1 finite value are dropped. Returns dict(n_boot, break (median, p16, p84), slopes (left,
    right: median, p16, p84, err = half the 16-84 range), significant_fraction)."""
    rng = np.random.default_rng(0) if rng is None else rng
    xs, vs = [], []
    for xi, v in zip(x, seed_values):
        v = np.asarray(v, float)
        v = v[np.isfinite(v)]
        if len(v) and np.isfinite(xi):
            xs.append(xi)
            vs.append(v)
    xs = np.asarray(xs)
    breaks, left, right, sig = [], [], [], 0
    for _ in range(n_boot):
        y = np.array([transform(rng.choice(v, len(v)).mean()) for v in vs])
        if not np.all(np.isfinite(y)):
            continue
        res = two_segment_fit(xs, y, min_points=min_points)
        if "candidate" not in res:
            continue
        breaks.append(break_crossing(res))
        left.append(res["candidate"][0]["b"])
        right.append(res["candidate"][1]["b"])
        sig += res["significant"]

    def q(a):
        if not a:
            return None
        m, lo, hi = np.percentile(a, [50, 16, 84])
        return {"median": float(m), "p16": float(lo), "p84": float(hi), "err": float(0.5 * (hi - lo))}

    n = len(breaks)
    return {"n_boot": n, "break": q(breaks), "left_slope": q(left), "right_slope": q(right),
            "significant_fraction": sig / n if n else None}


# ---------------------------------------------------------------------------------------------
# Drift of a per-period series

def drift(values, blocks_per_half=5):
    """Difference of the means of the second and the first half of a series, in units of its
    error. Each half is cut into up to blocks_per_half blocks; the error of a half's mean is the
    scatter of its block means / sqrt(blocks), so correlation shorter than a block does not make
    a stationary series look drifting. Returns dict(n, first, second, diff, err, z) (err and z
    nan when a half has fewer than 2 values)."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    n = len(v)
    out = {"n": n, "first": math.nan, "second": math.nan, "diff": math.nan, "err": math.nan, "z": math.nan}
    if n < 4:
        return out
    halves = [v[:n // 2], v[n - n // 2:]]
    means, errs = [], []
    for h in halves:
        b = min(blocks_per_half, len(h))
        block_means = np.array([c.mean() for c in np.array_split(h, b)])
        means.append(float(h.mean()))
        errs.append(float(block_means.std(ddof=1) / math.sqrt(b)) if b > 1 else math.nan)
    d = means[1] - means[0]
    e = math.hypot(errs[0], errs[1])
    out.update(first=means[0], second=means[1], diff=d, err=e)
    if e > 0:
        out["z"] = d / e
    elif d == 0:
        out["z"] = 0.0  # a constant series (e.g. p_s = 0 throughout) does not drift
    else:
        out["z"] = math.copysign(math.inf, d)
    return out


def drift_over_seeds(series_list, blocks_per_half=5):
    """The drift of a point: each seed's drift, combined as the mean difference with the error
    sqrt(sum err^2) / n_seeds. Returns dict(n_seeds, periods, mean, diff, err, z, seeds)."""
    per = [drift(s, blocks_per_half) for s in series_list]
    per = [p for p in per if np.isfinite(p["diff"])]
    out = {"n_seeds": len(per), "periods": max((p["n"] for p in per), default=0), "diff": math.nan,
           "err": math.nan, "z": math.nan, "mean": math.nan, "seeds": per}
    if not per:
        return out
    d = float(np.mean([p["diff"] for p in per]))
    errs = [p["err"] for p in per]
    e = math.sqrt(sum(x * x for x in errs)) / len(per) if all(np.isfinite(errs)) else math.nan
    allv = np.concatenate([np.asarray(s, float) for s in series_list])
    out.update(diff=d, err=e, mean=float(np.nanmean(allv)) if np.isfinite(allv).any() else math.nan)
    if np.isfinite(e) and e > 0:
        out["z"] = d / e
    elif d == 0:
        out["z"] = 0.0
    return out
