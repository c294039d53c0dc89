#!/usr/bin/env python3
"""Least-squares harmonics of timeseries columns at k·ω0 (k = 0..4) over a time window.

Usage: tools/harmonics.py nadir-out/timeseries.csv [t_start_s] col [col ...]
Prints, per column, the bias and the amplitude at each harmonic (same unit as the column).
Standard library only (normal equations solved by Gaussian elimination).
"""
import csv, math, sys

W0 = 2 * math.pi / 6080.929
K = 4


def solve(a, b):
    n = len(b)
    m = [row[:] + [b[i]] for i, row in enumerate(a)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(m[r][c]))
        m[c], m[p] = m[p], m[c]
        for r in range(n):
            if r != c:
                f = m[r][c] / m[c][c]
                for j in range(c, n + 1):
                    m[r][j] -= f * m[c][j]
    return [m[i][n] / m[i][i] for i in range(n)]


def fit(ts, ys):
    basis = lambda t: [1.0] + [f(k * W0 * t) for k in range(1, K + 1) for f in (math.cos, math.sin)]
    n = 1 + 2 * K
    ata = [[0.0] * n for _ in range(n)]
    atb = [0.0] * n
    for t, y in zip(ts, ys):
        b = basis(t)
        for i in range(n):
            atb[i] += b[i] * y
            for j in range(n):
                ata[i][j] += b[i] * b[j]
    c = solve(ata, atb)
    res = [y - sum(ci * bi for ci, bi in zip(c, basis(t))) for t, y in zip(ts, ys)]
    rms_res = math.sqrt(sum(r * r for r in res) / len(res))
    return c[0], [math.hypot(c[2 * k - 1], c[2 * k]) for k in range(1, K + 1)], rms_res


def main():
    path = sys.argv[1]
    t0 = float(sys.argv[2])
    cols = sys.argv[3:]
    rows = [r for r in csv.DictReader(open(path)) if float(r["t_s"]) >= t0]
    ts = [float(r["t_s"]) for r in rows]
    print(f"{len(rows)} rows from t = {t0:.0f} s; amplitudes at k·ω0, ω0 = 2π/6080.929 s")
    print(f"{'column':28} {'bias':>10} " + " ".join(f"{k}w0".rjust(10) for k in range(1, K + 1)) + f" {'rms rest':>10}")
    for c in cols:
        ys = [float(r[c]) for r in rows]
        bias, amps, rr = fit(ts, ys)
        print(f"{c:28} {bias:10.2e} " + " ".join(f"{a:10.2e}" for a in amps) + f" {rr:10.2e}")


if __name__ == "__main__":
    main()
