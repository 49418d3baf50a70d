#!/usr/bin/env python3
"""Reference values of the Mittag-Leffler function E_a(-x), 0 < a <= 1, with mpmath.

Writes worker/tests/data/ml_reference.csv (columns: alpha,x,value; value to 25 significant
digits; 141 log-spaced x per alpha plus 24 in the middle region). CI does not run this script; it only reads the CSV.

Methods (working precision >= 45 digits, raised where the series cancels):
  * a = 1:    exp(-x).   a = 1/2: exp(x^2) erfc(x).
  * series    sum_k (-x)^k / Gamma(a k + 1), working precision raised by t/ln(10) digits,
              t = x^(1/a) (the largest term is ~ e^t), used for t <= T_SERIES;
  * asymptotic sum_{k>=1} (-1)^(k+1) x^(-k) / Gamma(1 - a k), used for t >= T_ASYMP where the
              optimally truncated remainder (~ e^(-t)) is below 1e-50 relative;
  * quadrature (tanh-sinh, mpmath.quad) of
              E_a(-x) = int_0^1 exp(-(x sin(a pi v)/sin(a pi (1-v)))^(1/a)) dv
              (the Laplace representation int_0^inf e^(-r t) K_a(r) dr written in the kernel's
              CDF variable v), split at the transition v* where the exponent is 1, used
              in between.
Cross-checks (printed; the script fails if any disagree beyond 1e-30 relative):
  series vs quadrature on a sample with t in [0.5, T_SERIES], asymptotic vs quadrature on
  a sample with t in [T_ASYMP, 4 T_ASYMP], a second representation (u-form Laplace integral)
  vs quadrature on a sample, and all methods vs the exact a = 1/2 and a = 1 values.

Usage: python3 scripts/ml_reference.py [OUT.csv]   (about 2-5 minutes)
"""

import math
import sys
import time

import mpmath as mp

DPS = 45
T_SERIES = 25.0
T_ASYMP = 130.0

ALPHAS = [
    0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8,
    0.85, 0.9, 0.95, 0.99, 0.999, 1.0,
]
N_X = 141  # log-spaced over [1e-8, 1e12], 7 points per decade
N_T = 24  # plus, per alpha, x = t^alpha with t log-spaced over [0.2, 200] (the middle region)


def series(a, x):
    t = x ** (1 / a)
    extra = int(float(t) / 2.302585) + 15
    with mp.workdps(DPS + extra):
        a = mp.mpf(a)
        x = mp.mpf(x)
        s = mp.mpf(0)
        k = 0
        term = mp.mpf(1)
        tol = mp.mpf(10) ** (-(DPS + 5))
        while True:
            term = (-x) ** k * mp.rgamma(a * k + 1)
            s += term
            if k > 5 and abs(term) < tol * abs(s) and k * a > 2:
                break
            k += 1
            if k > 200000:
                raise RuntimeError("series did not converge")
        return +s


def asymptotic(a, x):
    with mp.workdps(DPS + 10):
        a = mp.mpf(a)
        x = mp.mpf(x)
        s = mp.mpf(0)
        tol = mp.mpf(10) ** (-(DPS + 5))
        k = 1
        while True:
            term = (-1) ** (k + 1) * x ** (-k) * mp.rgamma(1 - a * k)
            s += term
            if term != 0 and abs(term) < tol * abs(s):
                break
            k += 1
        return +s


def quad_v(a, x):
    with mp.workdps(DPS + 10):
        a = mp.mpf(a)
        x = mp.mpf(x)
        A = a * mp.pi
        ia = 1 / a

        def f(v):
            if v <= 0:
                return mp.mpf(1)
            if v >= 1:
                return mp.mpf(0)
            rho = mp.sin(A * v) / mp.sin(A * (1 - v))
            return mp.exp(-((x * rho) ** ia))

        # transition: x rho(v*) = 1
        th = mp.atan2(mp.sin(A), x + mp.cos(A))
        vs = th / A
        pts = [mp.mpf(0), vs / 4, vs, (1 + vs) / 2, mp.mpf(1)]
        pts = sorted(set(pts))
        return +mp.quad(f, pts, maxdegree=10)


def quad_u(a, x):
    """Second representation: (sin a pi/(a pi)) int_0^inf exp(-u^(1/a)) x/(u^2+2xu cos a pi+x^2) du."""
    with mp.workdps(DPS + 10):
        a = mp.mpf(a)
        x = mp.mpf(x)
        A = a * mp.pi
        c = mp.cos(A)
        ia = 1 / a

        def f(u):
            return mp.exp(-(u ** ia)) * x / (u * u + 2 * x * u * c + x * x)

        pts = [mp.mpf(0), mp.mpf(1)]
        for p in (x * abs(c), x, x * 2):
            pts.append(p)
        pts.append(mp.inf)
        pts = sorted(set(pts))
        return +(mp.sin(A) / A * mp.quad(f, pts, maxdegree=10))


def exact(a, x):
    with mp.workdps(DPS + 10):
        x = mp.mpf(x)
        if a == 1.0:
            return mp.exp(-x)
        if a == 0.5:
            return mp.exp(x * x) * mp.erfc(x)
    return None


def series_terms(a, x):
    """Number of series terms until |term| < 1e-55 (float estimate)."""
    lx = math.log(x)
    k = 1
    while k < 100000:
        if k * a > 1 and k * lx - math.lgamma(1 + a * k) < -127:
            return k
        k += 1
    return k


def value(a, x):
    e = exact(a, x)
    if e is not None:
        return e, "exact"
    t = float(x) ** (1 / a) if math.log10(x) / a < 300 else math.inf
    if t <= T_SERIES and series_terms(a, x) <= 600:
        return series(a, x), "series"
    if t >= T_ASYMP:
        return asymptotic(a, x), "asymptotic"
    return quad_v(a, x), "quad"


def rel(p, q):
    return abs(p - q) / abs(q) if q != 0 else abs(p - q)


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "worker/tests/data/ml_reference.csv"
    mp.mp.dps = DPS
    t0 = time.time()
    xs = [mp.mpf(10) ** (mp.mpf(-8) + mp.mpf(20) * i / (N_X - 1)) for i in range(N_X)]
    # x must be exactly representable: round the grid to doubles first.
    xs = [float(x) for x in xs]

    worst = mp.mpf(0)

    def check(tag, p, q, a, x):
        nonlocal worst
        r = rel(p, q)
        worst = max(worst, r)
        if r > mp.mpf("1e-30"):
            raise SystemExit(f"cross-check {tag} failed at a={a} x={x}: {p} vs {q} (rel {r})")

    # cross-checks
    for a in (0.05, 0.25, 0.5, 0.75, 0.9, 0.99, 1.0):
        for x in xs[::10]:
            t = x ** (1 / a) if math.log10(x) / a < 300 else math.inf
            q = None
            if 0.5 <= t <= T_SERIES and a < 1 and series_terms(a, x) <= 600:
                q = quad_v(a, x)
                check("series/quad", series(a, x), q, a, x)
            if T_ASYMP <= t <= 4 * T_ASYMP and a < 1:
                q = quad_v(a, x)
                check("asymptotic/quad", asymptotic(a, x), q, a, x)
            if 0.5 <= t <= 4 * T_ASYMP and a in (0.25, 0.75, 0.9):
                if q is None:
                    q = quad_v(a, x)
                check("quad_u/quad_v", quad_u(a, x), q, a, x)
            e = exact(a, x)
            if e is not None and t < 4 * T_ASYMP:
                if t <= T_SERIES:
                    check("series/exact", series(a, x), e, a, x)
                elif a < 1:
                    check("quad/exact", quad_v(a, x), e, a, x)
                if t >= T_ASYMP and a < 1:
                    check("asymptotic/exact", asymptotic(a, x), e, a, x)
    print(f"cross-checks passed, worst relative disagreement {mp.nstr(worst, 3)} "
          f"({time.time() - t0:.0f} s)", file=sys.stderr)

    rows = []
    counts = {}
    for a in ALPHAS:
        extra = [float(mp.mpf(0.2) * mp.mpf(1000) ** (mp.mpf(i) / (N_T - 1))) ** a
                 for i in range(N_T)]
        for x in sorted(set(xs + extra)):
            v, how = value(a, x)
            counts[how] = counts.get(how, 0) + 1
            rows.append((a, x, v))
        print(f"alpha={a} done ({time.time() - t0:.0f} s)", file=sys.stderr)
    with open(out, "w") as f:
        f.write("alpha,x,value\n")
        for a, x, v in rows:
            f.write(f"{a!r},{x!r},{mp.nstr(v, 25)}\n")
    print(f"wrote {len(rows)} rows to {out}; methods {counts}; {time.time() - t0:.0f} s",
          file=sys.stderr)


if __name__ == "__main__":
    main()
