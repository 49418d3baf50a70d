#!/usr/bin/env python3
"""Reference values of the Mittag-Leffler functions E_a(-x) and E_{a,a}(-x), 0 < a <= 1, with mpmath.

Writes worker/tests/data/ml_reference.csv (columns: alpha,x,value,value_aa; value = E_a(-x),
value_aa = E_{a,a}(-x), both to 25 significant digits; 141 log-spaced x over [1e-8, 1e12] per
alpha plus 24 in the middle region). The alphas cover [0.001, 1]: a grid of 0.05 steps, the
small orders 0.001 ... 0.04, and the ladder 1 - 10^-k (k = 3 ... 15) with 1 - 2^-52 next to 1.
CI does not run this script; it only reads the CSV.

Methods (working precision >= 45 digits, raised where the series cancels), for beta = 1 and
beta = a:
  * a = 1:    exp(-x) (both).  a = 1/2: exp(x^2) erfc(x) and 1/sqrt(pi) - x exp(x^2) erfc(x).
  * series    sum_k (-x)^k / Gamma(a k + beta), working precision raised by t/ln(10) digits,
              t = x^(1/a) (the largest term is ~ e^t), used for t <= T_SERIES (for a >= 0.99:
              t <= T_ASYMP, where the quadrature's kernel is too narrow);
  * asymptotic sum_{k>=1} (-1)^(k+1) x^(-k) / Gamma(beta - a k), used for t >= T_ASYMP where the
              optimally truncated remainder (~ e^(-t)) is below 1e-40 relative, and only while
              it needs at most 4000 terms (small a and x close to 1 would need ~ t/a);
  * quadrature (tanh-sinh, mpmath.quad) of
              E_a(-x) = int_0^1 exp(-y) dv,  E_{a,a}(-x) = (1/x) int_0^1 y exp(-y) dv,
              y = (x sin(a pi v)/sin(a pi (1-v)))^(1/a)
              (the Laplace representation int_0^inf e^(-r t) K_a(r) dr written in the kernel's
              CDF variable v), split at the transition v* where y = 1, used in between.
Cross-checks (printed; the script fails if any disagree beyond 1e-30 relative):
  series vs quadrature on a sample with t in [0.5, T_SERIES], asymptotic vs quadrature on
  a sample with t in [T_ASYMP, 4 T_ASYMP], series vs asymptotic for a near 1, a second
  representation (u-form Laplace integral) vs quadrature on a sample, and all methods vs the
  exact a = 1/2 and a = 1 values.

Usage: python3 scripts/reference/ml_reference.py [OUT.csv]   (about 6 minutes on one core)
"""

import math
import sys
import time

import mpmath as mp

DPS = 45
T_SERIES = 25.0
T_ASYMP = 130.0
ASYMP_MAX_TERMS = 4000

ALPHAS = [
    0.001, 0.002, 0.005, 0.01, 0.015, 0.02, 0.025, 0.03, 0.04,
    0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8,
    0.85, 0.9, 0.95, 0.99, 0.995, 0.999, 0.9995,
] + [1.0 - 10.0 ** -k for k in range(4, 16)] + [1.0 - 2.0 ** -52, 1.0]
N_X = 141  # log-spaced over [1e-8, 1e12], 7 points per decade
N_T = 24  # plus, per alpha, x = t^alpha with t log-spaced over [0.2, 200] (the middle region)


def beta_of(a, aa):
    return mp.mpf(a) if aa else mp.mpf(1)


def series(a, x, aa=False):
    t = x ** (1 / a)
    extra = int(float(t) / 2.302585) + 15
    with mp.workdps(DPS + extra):
        b = beta_of(a, aa)
        a = mp.mpf(a)
        x = mp.mpf(x)
        s = mp.mpf(0)
        k = 0
        tol = mp.mpf(10) ** (-(DPS + 5))
        while True:
            term = (-x) ** k * mp.rgamma(a * k + b)
            s += term
            if k > 5 and abs(term) < tol * abs(s) and k * a > 2:
                break
            k += 1
            if k > 200000:
                raise RuntimeError("series did not converge")
        return +s


def asymptotic(a, x, aa=False):
    with mp.workdps(DPS + 10):
        b = beta_of(a, aa)
        a = mp.mpf(a)
        x = mp.mpf(x)
        s = mp.mpf(0)
        tol = mp.mpf(10) ** (-(DPS + 5))
        k = 1
        while True:
            term = (-1) ** (k + 1) * x ** (-k) * mp.rgamma(b - a * k)
            s += term
            if term != 0 and abs(term) < tol * abs(s):
                break
            k += 1
            if k > 100000:
                raise RuntimeError("asymptotic expansion did not converge")
        return +s


def quad_v(a, x, aa=False):
    with mp.workdps(DPS + 10):
        a = mp.mpf(a)
        x = mp.mpf(x)
        A = a * mp.pi
        ia = 1 / a

        def f(v):
            if v <= 0:
                return mp.mpf(0) if aa else mp.mpf(1)
            if v >= 1:
                return mp.mpf(0)
            rho = mp.sin(A * v) / mp.sin(A * (1 - v))
            y = (x * rho) ** ia
            return y * mp.exp(-y) if aa else mp.exp(-y)

        # transition: x rho(v*) = 1
        th = mp.atan2(mp.sin(A), x + mp.cos(A))
        vs = th / A
        pts = [mp.mpf(0), vs / 4, vs, (1 + vs) / 2, mp.mpf(1)]
        pts = sorted(set(pts))
        q = mp.quad(f, pts, maxdegree=10)
        return +(q / x) if aa else +q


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


def exact(a, x, aa=False):
    with mp.workdps(DPS + 10):
        x = mp.mpf(x)
        if a == 1.0:
            return mp.exp(-x)
        if a == 0.5:
            e = mp.exp(x * x) * mp.erfc(x)
            return 1 / mp.sqrt(mp.pi) - x * e if aa else e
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


def asymptotic_terms(a, x, t):
    """Rough number of asymptotic terms: the smallest term is at k ~ t/a, or x^-k < 1e-55."""
    lx = math.log(x)
    return min(t / a, 127.0 / lx if lx > 0 else math.inf)


def t_of(a, x):
    return float(x) ** (1 / a) if math.log10(x) / a < 300 else math.inf


def series_max_t(a):
    return T_ASYMP if a >= 0.99 else T_SERIES


def value(a, x, aa=False):
    e = exact(a, x, aa)
    if e is not None:
        return e, "exact"
    t = t_of(a, x)
    if t <= series_max_t(a) and series_terms(a, x) <= 600:
        return series(a, x, aa), "series"
    if t >= T_ASYMP and asymptotic_terms(a, x, t) <= ASYMP_MAX_TERMS:
        return asymptotic(a, x, aa), "asymptotic"
    return quad_v(a, x, aa), "quad"


def rel(p, q):
    return abs(p - q) / abs(q) if q != 0 else abs(p - q)


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "worker/tests/data/ml_reference.csv"
    only = sys.argv[2] if len(sys.argv) > 2 else None  # "checks" or "table" (debugging)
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
    for a in (0.002, 0.02, 0.05, 0.25, 0.5, 0.75, 0.9, 0.99, 1 - 1e-9, 1.0):
        if only == "table":
            break
        # the grid's every 10th x, and x = t^a at t in each method's range
        sample = xs[::10] + [float(mp.mpf(t) ** mp.mpf(a)) for t in (0.7, 3.0, 20.0, 150.0, 400.0)]
        for x in sample:
            t = t_of(a, x)
            for aa in (False, True):
                q = None
                if 0.5 <= t <= T_SERIES and a < 1 and series_terms(a, x) <= 600:
                    q = quad_v(a, x, aa)
                    check("series/quad", series(a, x, aa), q, a, x)
                if (T_ASYMP <= t <= 4 * T_ASYMP and a < 1
                        and asymptotic_terms(a, x, t) <= ASYMP_MAX_TERMS):
                    if a < 0.99:
                        q = quad_v(a, x, aa)
                        check("asymptotic/quad", asymptotic(a, x, aa), q, a, x)
                if a >= 0.99 and a < 1 and T_ASYMP <= t <= 1.5 * T_ASYMP:
                    check("asymptotic/series", asymptotic(a, x, aa), series(a, x, aa), a, x)
                if 0.5 <= t <= 4 * T_ASYMP and a in (0.002, 0.02, 0.25, 0.75, 0.9) and not aa:
                    if q is None:
                        q = quad_v(a, x, aa)
                    check("quad_u/quad_v", quad_u(a, x), q, a, x)
                e = exact(a, x, aa)
                if e is not None and t < 4 * T_ASYMP:
                    if t <= T_SERIES:
                        check("series/exact", series(a, x, aa), e, a, x)
                    elif a < 1:
                        check("quad/exact", quad_v(a, x, aa), e, a, x)
                    if t >= T_ASYMP and a < 1:
                        check("asymptotic/exact", asymptotic(a, x, aa), e, a, x)
        print(f"cross-checks alpha={a} passed ({time.time() - t0:.0f} s)", file=sys.stderr)
    print(f"cross-checks passed, worst relative disagreement {mp.nstr(worst, 3)} "
          f"({time.time() - t0:.0f} s)", file=sys.stderr)
    if only == "checks":
        return

    rows = []
    counts = {}
    for a in ALPHAS:
        extra = [float(mp.mpf(0.2) * mp.mpf(1000) ** (mp.mpf(i) / (N_T - 1))) ** a
                 for i in range(N_T)]
        for x in sorted(set(xs + extra)):
            v, how = value(a, x)
            w, how_aa = value(a, x, True)
            counts[how] = counts.get(how, 0) + 1
            counts[how_aa + "_aa"] = counts.get(how_aa + "_aa", 0) + 1
            rows.append((a, x, v, w))
        print(f"alpha={a!r} done ({time.time() - t0:.0f} s)", file=sys.stderr)
    with open(out, "w") as f:
        f.write("alpha,x,value,value_aa\n")
        for a, x, v, w in rows:
            f.write(f"{a!r},{x!r},{mp.nstr(v, 25)},{mp.nstr(w, 25)}\n")
    print(f"wrote {len(rows)} rows to {out}; methods {counts}; {time.time() - t0:.0f} s",
          file=sys.stderr)


if __name__ == "__main__":
    main()
