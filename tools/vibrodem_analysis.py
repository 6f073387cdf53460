"""Shared analysis for vibrodem's figure tools: reading tables and trajectories, fits, local order.

Fits
  weighted_line(x, y, sigma)        least squares line with its covariance
  arrhenius_fit(K_m, p_s, err)      ln p_s = ln p0 - E_b / K_m  (docs/model.md, "Arrhenius fit of p_s")
  two_segment_fit(x, y, sigma)      breakpoint search: two lines fitted separately on either
                                    side of the best split, kept when the BIC prefers them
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
                  candidate=[left, right])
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
