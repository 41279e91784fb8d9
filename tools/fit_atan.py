"""Fit the polynomial and the constants of gazectl's own atan2 (include/gazectl/gaze_ik.hpp, detail::atan2_fast2).

    python tools/fit_atan.py [--degree 6]

atan2_fast2 reduces atan2(y, x) to atan(t), t = min(|x|, |y|) / max(|x|, |y|) in [0, 1], then to
atan(z) with z = (t - c) / (1 + c t) for the nearest c of {0, 1/4, 1/2, 1} (atan t = atan c + atan z),
|z| <= ZMAX. This script, with mpmath at 60 digits:
  * chooses the breakpoints between the c (where |z| is the same for both neighbours), and ZMAX;
  * fits atan(z) = z + z u q(u), u = z^2, q a polynomial of the given degree, by the Remez exchange
    on u in [0, ZMAX^2], minimising the relative error of atan(z) (weight 1 / atan(z)), then rounds
    the coefficients to doubles and reports the rounded polynomial's max relative error on a dense
    grid;
  * prints atan c (c = 1/4, 1/2, 1), pi/2 and pi as double-double pairs (hi, lo), hi the double
    nearest to the value and lo the double nearest to the rest.
Prints C++ (hex float literals) to paste into the header. Needs mpmath (pip install mpmath).
"""

from __future__ import annotations

import argparse

import mpmath as mp

mp.mp.dps = 60

CS = [mp.mpf(0), mp.mpf(1) / 4, mp.mpf(1) / 2, mp.mpf(1)]


def z_of(t, c):
    return (t - c) / (1 + c * t)


def breakpoint(c0, c1):
    # t in (c0, c1) with z_of(t, c0) = -z_of(t, c1)
    return mp.findroot(lambda t: z_of(t, c0) + z_of(t, c1), (c0 + c1) / 2)


def h(u):
    """atan(sqrt u) / sqrt u - 1 (the series 1 - u/3 + ... minus 1), for u >= 0."""
    if u == 0:
        return mp.mpf(0)
    s = mp.sqrt(u)
    return mp.atan(s) / s - 1


def rel_err(coef, u):
    """Relative error of z + z u q(u) against atan(z), z = sqrt(u): (u q(u) - h(u)) / (1 + h(u))."""
    q = mp.mpf(0)
    for a in reversed(coef):
        q = q * u + a
    return (u * q - h(u)) / (1 + h(u))


def remez(deg, U, iters=30):
    n = deg + 1  # coefficients of q
    # initial reference: Chebyshev extrema mapped to (0, U]
    pts = [U * (1 - mp.cos(mp.pi * (i + 1) / (n + 1))) / 2 for i in range(n + 1)]
    coef = None
    for _ in range(iters):
        # u q(u) - h(u) = (-1)^i E (1 + h(u))  at the reference points
        A = mp.matrix(n + 1, n + 1)
        b = mp.matrix(n + 1, 1)
        for i, u in enumerate(pts):
            for j in range(n):
                A[i, j] = u ** (j + 1)
            A[i, n] = -((-1) ** i) * (1 + h(u))
            b[i] = h(u)
        sol = mp.lu_solve(A, b)
        coef = [sol[j] for j in range(n)]
        E = sol[n]
        # new reference: the extrema of the error on a grid, refined
        grid = [U * (1 - mp.cos(mp.pi * k / 4000)) / 2 for k in range(1, 4001)]
        errs = [rel_err(coef, u) for u in grid]
        ext = []
        for k in range(len(grid)):
            left = errs[k - 1] if k > 0 else None
            right = errs[k + 1] if k + 1 < len(grid) else None
            e = errs[k]
            if (left is None or abs(e) >= abs(left)) and (right is None or abs(e) >= abs(right)):
                if ext and (ext[-1][1] > 0) == (e > 0):
                    if abs(e) > abs(ext[-1][1]):
                        ext[-1] = (grid[k], e)
                else:
                    ext.append((grid[k], e))
        if len(ext) < n + 1:
            break
        # keep the n + 1 largest alternating ones (drop from the ends)
        while len(ext) > n + 1:
            if abs(ext[0][1]) < abs(ext[-1][1]):
                ext.pop(0)
            else:
                ext.pop()
        new = [u for u, _ in ext]
        if max(abs(a - b) for a, b in zip(new, pts)) < U * mp.mpf(10) ** -30:
            pts = new
            break
        pts = new
    return coef, abs(E)


def hexd(x) -> str:
    return float(x).hex()


def dd(x):
    hi = float(x)
    lo = float(x - mp.mpf(hi))
    return hi, lo


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--degree", type=int, default=6)
    a = ap.parse_args()
    bps = [breakpoint(CS[i], CS[i + 1]) for i in range(3)]
    # b1 must lie above 1/8 (so that t - 1/4 is exact, Sterbenz): moved up to 0.13 if below.
    chosen = [max(bps[0], mp.mpf("0.13")), bps[1], bps[2]]
    chosen = [mp.mpf(float(mp.nstr(b, 4))) for b in chosen]  # short decimal breakpoints
    zs = []
    edges = [mp.mpf(0)] + chosen + [mp.mpf(1)]
    for i, c in enumerate(CS):
        zs += [abs(z_of(edges[i], c)), abs(z_of(edges[i + 1], c))]
    zmax = max(zs) * (1 + mp.mpf(10) ** -6)
    U = zmax ** 2
    print(f"// balanced breakpoints {[mp.nstr(b, 8) for b in bps]}, chosen {[mp.nstr(b, 6) for b in chosen]}")
    print(f"// |z| <= {mp.nstr(zmax, 8)}, u = z^2 <= {mp.nstr(U, 8)}")
    coef, E = remez(a.degree, U)
    print(f"// Remez: degree {a.degree}, max relative error of atan(z) {mp.nstr(E, 5)} (2^{mp.nstr(mp.log(E, 2), 4)})")
    rc = [mp.mpf(float(c)) for c in coef]
    grid = [U * k / 200000 for k in range(1, 200001)]
    worst = max(abs(rel_err(rc, u)) for u in grid)
    print(f"// coefficients rounded to doubles: max relative error {mp.nstr(worst, 5)} (2^{mp.nstr(mp.log(worst, 2), 4)}) "
          f"on 200000 points")
    print("q = {" + ", ".join(hexd(c) for c in coef) + "}")
    print("    // " + ", ".join(mp.nstr(c, 17) for c in coef))
    his, los = zip(*(dd(mp.atan(c)) for c in CS[1:]))
    print("kAtanHi = {" + ", ".join(hexd(x) for x in his) + "}  // atan c, c = 1/4, 1/2, 1")
    print("kAtanLo = {" + ", ".join(hexd(x) for x in los) + "}")
    for name, v in (("kHalfPi", mp.pi / 2), ("kPi", mp.pi)):
        hi, lo = dd(v)
        print(f"{name}Hi = {hexd(hi)}, {name}Lo = {hexd(lo)}")

if __name__ == "__main__":
    main()
