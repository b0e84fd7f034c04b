#!/usr/bin/env python3
"""Derives the constants of `crates/kinemath/src/fastmath.rs` and checks its accuracy.

    python crates/kinemath/tools/fit_fastmath.py fit     # coefficients + split constants
    python crates/kinemath/tools/fit_fastmath.py check   # ulp errors against mpmath

Needs only mpmath (in the dev venv). The fits run at 40 digits (160 for
the functions, whose leading terms cancel).

fit
---
Polynomial kernels, each a weighted minimax (Remez exchange) fit of the *relative*
error of the function it approximates, with the coefficients rounded to f64 lowest
order first, the higher ones refitted after each of the first three is rounded (so
rounding the coefficients costs almost nothing; the error printed is that of the
rounded coefficients, in exact arithmetic):

* atan: ``atan(t) = t + t s P(s)``, ``s = t^2``, ``t in [0, ATAN_SPLIT]``; the weight
  makes ``t s (h(s) - P(s)) / atan(t)`` (the relative error of atan) equioscillate.
* sin: ``sin(r) = r + r z S(z)``, ``z = r^2``, ``|r| <= pi/4``, relative error.
* cos: ``cos(r) = 1 - z/2 + z^2 C(z)``, ``|r| <= pi/4``, relative error.

Split constants: pi/4 as hi + lo with hi of 50 bits (so ``k * hi`` is exact for
``k <= 4``); pi/2 in Cody-Waite parts of ``53 - RED_BITS`` bits (so ``k * part`` is
exact for ``|k| < 2^RED_BITS``) and a last full-precision part.

Range reduction: for every binade of ``[pi/4, SIN_COS_MAX]`` the smallest distance
from a double to a multiple of pi/2 is bounded below with the continued fraction of
``2^(e - 52) * 2/pi`` (the best approximations of the second kind are its
convergents), which gives the relative error of the reduced argument.

check
-----
Runs the ignored Rust test ``fastmath::tests::dump_samples`` (which writes
``x, y, f(x, y)`` as exact hex floats for random and special arguments of every
function) and compares each value with the correctly rounded result from mpmath at
50 digits, reporting the max error in ulps of the correctly rounded result.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import mpmath as mp
from mpmath import mpf

mp.mp.dps = 40

ATAN_SPLIT = mpf(9) / 16  # t above this is reduced with pi/4 + atan((t-1)/(t+1))
SIN_COS_MAX = mpf(8192)  # |x| bound of the branch-free sin_cos
RED_BITS = 14  # |k| = |round(x * 2/pi)| < 2^RED_BITS for |x| <= SIN_COS_MAX

DEGREES = {"atan": 13, "sin": 6, "cos": 6}  # number of coefficients of P, S, C


# ------------------------------------------------------------------ Remez exchange


def remez(h, w, a, b, n, iters=40, grid=3000):
    """Coefficients c[0..n] minimising max |w(x) (h(x) - sum c_j x^j)| on [a, b]."""
    m = n + 2
    xs = [(a + b) / 2 - (b - a) / 2 * mp.cos(mp.pi * i / (m - 1)) for i in range(m)]
    xs[0] = a + (b - a) * mpf("1e-2")  # w may vanish at a
    gx = [(a + b) / 2 - (b - a) / 2 * mp.cos(mp.pi * (i + mpf(1) / 2) / grid) for i in range(grid)]
    hg = [h(x) for x in gx]
    wg = [w(x) for x in gx]
    best = None
    for _ in range(iters):
        A = mp.matrix(m, m)
        rhs = mp.matrix(m, 1)
        for i, x in enumerate(xs):
            for j in range(n + 1):
                A[i, j] = x**j
            A[i, n + 1] = (-1) ** i / w(x)
            rhs[i] = h(x)
        sol = mp.lu_solve(A, rhs)
        c = [sol[j] for j in range(n + 1)]
        lev = abs(sol[n + 1])
        err = [wg[i] * (hg[i] - mp.polyval(c[::-1], gx[i])) for i in range(grid)]
        # one extremum per run of constant sign
        ext = []
        start = 0
        for i in range(1, grid + 1):
            if i == grid or mp.sign(err[i]) != mp.sign(err[start]):
                k = max(range(start, i), key=lambda j: abs(err[j]))
                ext.append(k)
                start = i
        while len(ext) > m:  # drop the smaller end
            if abs(err[ext[0]]) < abs(err[ext[-1]]):
                ext.pop(0)
            else:
                ext.pop()
        emax = max(abs(e) for e in err)
        best = (c, emax)
        if len(ext) < m or emax <= lev * (1 + mpf("1e-6")):
            break
        xs = [gx[k] for k in ext]
    return best


def to_f64(x) -> float:
    return float(mp.mpf(x))


def fit_rounded(h, w, a, b, n, refit=3):
    """Remez fit with the coefficients rounded to f64, lowest order first; the
    remaining ones are refitted after each of the first `refit` is rounded (the
    higher ones are multiplied by powers of x <= b, so rounding them directly costs
    nothing measurable)."""
    fixed: list[float] = []
    for j in range(refit + 1):
        def hj(x, j=j):
            with mp.workdps(3 * mp.mp.dps):  # the fixed terms cancel the leading digits
                r = h(x)
                for i, c in enumerate(fixed):
                    r -= c * x**i
                return r / x**j

        def wj(x, j=j):
            return w(x) * x**j

        c, _ = remez(hj, wj, a, b, n - 1 - j)
        if j < refit:
            fixed.append(to_f64(c[0]))
        else:
            fixed.extend(to_f64(v) for v in c)

    def final_err(x):
        return w(x) * (h(x) - mp.polyval([mpf(c) for c in fixed[::-1]], x))

    xs = [a + (b - a) * mpf(i) / 20000 for i in range(1, 20001)]
    return fixed, max(abs(final_err(x)) for x in xs)


def hp(f):
    """Evaluates f at four times the working precision (it cancels leading terms)."""
    def g(x):
        with mp.workdps(4 * mp.mp.dps):
            return f(mpf(x))
    return g


def fits():
    t2 = ATAN_SPLIT**2
    q4 = (mp.pi / 4) ** 2
    out = {}
    # atan: h(s) = (atan(t)/t - 1)/s, relative-error weight t s / atan(t)
    out["atan"] = fit_rounded(
        hp(lambda s: (mp.atan(mp.sqrt(s)) / mp.sqrt(s) - 1) / s),
        hp(lambda s: mp.sqrt(s) * s / mp.atan(mp.sqrt(s))),
        mpf(0), t2, DEGREES["atan"])
    out["sin"] = fit_rounded(
        hp(lambda z: (mp.sin(mp.sqrt(z)) / mp.sqrt(z) - 1) / z),
        hp(lambda z: mp.sqrt(z) * z / mp.sin(mp.sqrt(z))),
        mpf(0), q4, DEGREES["sin"])
    out["cos"] = fit_rounded(
        hp(lambda z: (mp.cos(mp.sqrt(z)) - 1 + z / 2) / z**2),
        hp(lambda z: z**2 / mp.cos(mp.sqrt(z))),
        mpf(0), q4, DEGREES["cos"])
    return out


# ----------------------------------------------------------------- split constants


def split(x, bits):
    """x truncated to `bits` significant bits (so x_hi * k is exact for small k)."""
    e = mp.floor(mp.log(abs(x), 2))
    scale = mpf(2) ** (bits - 1 - e)
    return mp.floor(x * scale) / scale


def constants():
    pi4 = mp.pi / 4
    pi4_hi = split(pi4, 50)
    pi4_lo = to_f64(pi4 - pi4_hi)
    pio2 = mp.pi / 2
    b = 53 - RED_BITS
    p1 = split(pio2, b)
    p2 = split(pio2 - p1, b)
    p3 = mpf(to_f64(pio2 - p1 - p2))
    tail = pio2 - p1 - p2 - p3
    return {
        "PI4_HI": pi4_hi, "PI4_LO": pi4_lo,
        "PIO2_1": p1, "PIO2_2": p2, "PIO2_3": p3, "pio2 tail": tail,
    }


def min_reduced(max_x):
    """A lower bound of min |x - k pi/2| over doubles x in [pi/4, max_x], k = round(x 2/pi)."""
    lo = None
    e = -1
    while mpf(2) ** e <= max_x:
        beta = mpf(2) ** (e - 52) * 2 / mp.pi
        # convergents of beta; the best ||M beta|| over M < 2^53 is at a convergent
        p0, q0, p1, q1 = mpf(0), mpf(1), mpf(1), mpf(0)
        x = beta
        best = mpf(1)
        for _ in range(200):
            a = mp.floor(x)
            p0, q0, p1, q1 = p1, q1, a * p1 + p0, a * q1 + q0
            if q1 >= 2**53:
                break
            if q1 > 0:
                best = min(best, abs(q1 * beta - mp.nint(q1 * beta)))
            if x == a:
                break
            x = 1 / (x - a)
        d = best * mp.pi / 2
        lo = d if lo is None else min(lo, d)
        e += 1
    return lo


def hexf(x: float) -> str:
    return float(x).hex()


def cmd_fit():
    c = constants()
    print("// ---- split constants")
    for k in ("PI4_HI", "PIO2_1", "PIO2_2", "PIO2_3"):
        v = to_f64(c[k])
        assert mpf(v) == c[k], k
        print(f"const {k}: f64 = {v!r}; // {hexf(v)}")
    print(f"const PI4_LO: f64 = {c['PI4_LO']!r}; // {hexf(c['PI4_LO'])}")
    print(f"// pi/2 - (PIO2_1 + PIO2_2 + PIO2_3) = {mp.nstr(c['pio2 tail'], 5)}")
    lo = min_reduced(SIN_COS_MAX)
    k_max = mp.nint(SIN_COS_MAX * 2 / mp.pi)
    abs_err = k_max * abs(c["pio2 tail"]) + k_max * abs(c["PIO2_3"]) * mpf(2) ** -53
    print(f"// |x| <= {SIN_COS_MAX}: |k| <= {k_max} < 2^{RED_BITS}; min |x - k pi/2| >= {mp.nstr(lo, 5)} "
          f"= 2^{mp.nstr(mp.log(lo, 2), 4)}; reduction error <= {mp.nstr(abs_err, 3)}, "
          f"relative <= 2^{mp.nstr(mp.log(abs_err / lo, 2), 4)}")
    for name, (coefs, err) in fits().items():
        print(f"// ---- {name}: {len(coefs)} coefficients, max relative approximation error "
              f"{mp.nstr(err, 4)} = 2^{mp.nstr(mp.log(err, 2), 4)}")
        for i, v in enumerate(coefs):
            print(f"    {v!r}, // {hexf(v)}")


# ------------------------------------------------------------------------- check


def ulp(x) -> mpf:
    """ulp of the f64 nearest to x (subnormal spacing below 2^-1022)."""
    x = abs(mpf(x))
    if x < mpf(2) ** -1022:
        return mpf(2) ** -1074
    e = int(mp.floor(mp.log(x, 2)))
    if mpf(2) ** (e + 1) <= x:  # log rounding
        e += 1
    return mpf(2) ** (e - 52)


def err_ulps(got: float, exact) -> mpf:
    if got != got:
        return mpf(0) if exact is None else mp.inf
    if exact is None:  # NaN expected
        return mp.inf
    if mp.isinf(exact):
        return mpf(0) if got == float(exact) else mp.inf
    return abs(mpf(got) - exact) / ulp(float(exact))


def exact(fn: str, a: float, b: float):
    """The exact value of the sample `fn a b` (atan2: a = y, b = x; sin, cos: a = x)."""
    if a != a or b != b:
        return None
    a, b = mpf(a), mpf(b)
    if fn == "atan2":
        return mp.atan2(a, b)
    if fn == "sin":
        return mp.sin(a)
    if fn == "cos":
        return mp.cos(a)
    raise ValueError(fn)


def cmd_check():
    crate = Path(__file__).resolve().parents[1]
    out = Path(os.environ.get("CARGO_TARGET_DIR", crate.parents[1] / "target")) / "fastmath_samples.txt"
    env = dict(os.environ, FASTMATH_SAMPLES=str(out))
    subprocess.run(["cargo", "test", "-q", "-p", "kinemath", "--lib", "fastmath::tests::dump_samples",
                    "--", "--ignored"], cwd=crate, env=env, check=True, stdout=subprocess.DEVNULL)
    mp.mp.dps = 50
    worst: dict[str, tuple] = {}
    counts: dict[str, int] = {}
    for line in out.read_text().split("\n"):
        if not line:
            continue
        fn, a_s, b_s, got_s = line.split()
        a, b, got = float.fromhex(a_s), float.fromhex(b_s), float.fromhex(got_s)
        e = err_ulps(got, exact(fn, a, b))
        counts[fn] = counts.get(fn, 0) + 1
        if fn not in worst or e > worst[fn][0]:
            worst[fn] = (e, a, b, got)
    bad = False
    for fn, (e, a, b, got) in sorted(worst.items()):
        args = f"{a!r}, {b!r}" if fn == "atan2" else f"{a!r}"
        print(f"{fn:6s} {counts[fn]:7d} samples: max error {mp.nstr(e, 4)} ulp at {fn}({args}) = {got!r}")
        bad |= e > 2
    return 1 if bad else 0


if __name__ == "__main__":
    if len(sys.argv) != 2 or sys.argv[1] not in ("fit", "check"):
        print(__doc__)
        sys.exit(2)
    sys.exit(cmd_fit() if sys.argv[1] == "fit" else cmd_check())
