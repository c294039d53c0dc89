"""Dataset 11: confidence-interval oracles from scipy for crates/sim/src/stats.rs.

- `clopper_pearson`: k successes of n at two-sided confidence `conf` (a = 1 - conf), the exact (Clopper-Pearson)
  interval as beta quantiles, scipy.stats.beta.ppf(a/2, k, n-k+1) and beta.ppf(1-a/2, k+1, n-k) (0 for k = 0, 1 for
  k = n; Boost's inverse incomplete beta, accurate to ~1e-15); cross-checked against
  scipy.stats.binomtest(k, n).proportion_ci(confidence_level=conf, method="exact"), which finds the same ends by a
  root search with an absolute tolerance of about 1e-12 (so it differs from the beta quantiles by up to ~5e-13).
- `student_t`: scipy.stats.t.ppf(p, df).
- `betainc`: scipy.special.betainc(a, b, x) (regularised incomplete beta I_x(a, b)).
- `order_ranks`: for sorted samples x_(1) <= ... <= x_(n) and the p-quantile q, with B ~ Bin(n, p) and
  F(r) = P(B <= r - 1) = scipy.stats.binom.cdf(r - 1, n, p):
  one-sided bounds at confidence c: `lower` = largest r with F(r) <= 1 - c, `upper` = smallest r with F(r) >= c;
  two-sided `interval` = [l, u] with equal tails (largest l with F(l) <= (1-c)/2, smallest u with F(u) >= (1+c)/2),
  else, when the upper tail has too few runs, u = n and l the largest with F(n) - F(l) >= c (the lower tail likewise:
  l = 1, u the smallest with F(u) - F(1) >= c); null where no such rank exists. Ranks are 1-based.
  These are the rules of docs/model.md#confidence-intervals, evaluated with scipy's binomial CDF by a plain scan.
  (n = 1 is left out: there P(B <= 0) = 1 - p equals the threshold 1 - c exactly for p = c, a tie that rounding
  decides either way.)
"""
import json
import os
import numpy as np
import scipy
from scipy import special, stats
import nadir_common as C

CP_N = [1, 2, 3, 5, 10, 20, 50, 59, 100, 500, 1109, 5000, 100000]
CONFS = [0.95, 0.90]


def cp_cases():
    rows, max_dev = [], 0.0
    for n in CP_N:
        ks = sorted({0, 1, n // 3, n // 2, n - 1, n} & set(range(n + 1)))
        for k in ks:
            for conf in CONFS:
                ci = stats.binomtest(k, n).proportion_ci(confidence_level=conf, method="exact")
                a = 1.0 - conf
                lo_b = 0.0 if k == 0 else stats.beta.ppf(a / 2, k, n - k + 1)
                hi_b = 1.0 if k == n else stats.beta.ppf(1 - a / 2, k + 1, n - k)
                max_dev = max(max_dev, abs(lo_b - ci.low), abs(hi_b - ci.high))
                rows.append({"k": k, "n": n, "conf": conf, "lo": float(lo_b), "hi": float(hi_b)})
    return rows, max_dev


def t_cases():
    out = []
    for df in [1, 2, 3, 4, 5, 9, 19, 29, 58, 99, 999, 99999]:
        for p in [0.975, 0.95, 0.995, 0.6, 0.025]:
            out.append({"df": df, "p": p, "t": float(stats.t.ppf(p, df))})
    return out


def betainc_cases():
    out = []
    rng = np.random.default_rng(20261214)
    for a, b in [(0.5, 0.5), (1.0, 3.0), (2.5, 7.5), (10.0, 10.0), (50.0, 3.0), (1108.0, 2.0), (3.0, 5000.0),
                 (1000.0, 99001.0)]:
        for x in rng.uniform(0.0, 1.0, 5).tolist() + [a / (a + b)]:
            out.append({"a": a, "b": b, "x": x, "i": float(special.betainc(a, b, x))})
    return out


def ranks(n, p, conf):
    F = stats.binom.cdf(np.arange(0, n), n, p)  # F[r-1] = P(B <= r-1), r = 1..n
    f = lambda r: float(F[r - 1])
    lower = max([r for r in range(1, n + 1) if f(r) <= 1 - conf], default=None)
    upper = min([r for r in range(1, n + 1) if f(r) >= conf], default=None)
    a = (1 - conf) / 2
    lo = max([r for r in range(1, n + 1) if f(r) <= a], default=None)
    hi = min([r for r in range(1, n + 1) if f(r) >= 1 - a], default=None)
    if lo is not None and hi is not None:
        l, u = lo, hi
    elif lo is not None:
        u = n
        l = max([r for r in range(1, n + 1) if f(r) <= f(n) - conf], default=None)
    elif hi is not None:
        l = 1
        u = min([r for r in range(1, n + 1) if f(r) >= f(1) + conf], default=None)
    else:
        l, u = 1, n
    ok = l is not None and u is not None and l < u and f(u) - f(l) >= conf
    return {"n": n, "p": p, "conf": conf, "lower": lower, "upper": upper,
            "interval": [l, u] if ok else None, "coverage": f(u) - f(l) if ok else None}


def rank_cases():
    out = []
    for p in [0.5, 0.9, 0.95, 0.9973, 0.05]:
        for n in [2, 5, 10, 20, 50, 58, 59, 60, 71, 72, 100, 300, 1108, 1109, 2000]:
            out.append(ranks(n, p, 0.95))
    return out


cp, cp_dev = cp_cases()
doc = {
    "description": __doc__.strip(),
    "clopper_pearson": cp,
    "student_t": t_cases(),
    "betainc": betainc_cases(),
    "order_ranks": rank_cases(),
    "versions": C.versions(),
}
checks = {"max_abs_binomtest_exact_vs_beta_ppf": cp_dev, "scipy": scipy.__version__,
          "wilks_9973_95_runs": int(np.ceil(np.log(0.05) / np.log(0.9973))),
          "cp_lower_one_sided_95_all_pass_1109": float(stats.beta.ppf(0.05, 1109, 1))}
with open(os.path.join(C.DATA, "stats_scipy.json"), "w") as f:
    json.dump(doc, f)
json.dump(checks, open(os.path.join(C.DATA, "..", "checks", "stats_scipy.json"), "w"), indent=1)
print(json.dumps(checks, indent=1))
