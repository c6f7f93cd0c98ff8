#!/usr/bin/env python3
"""Generate flapkit's SYNTHETIC sample data (truth plant + identification/validation records).

No laboratory records exist for this project. Everything this script writes is
synthetic: a known "truth" plant is simulated with a known random input and known
coloured output noise, so that identification results can be checked against the
truth. Nothing here was ever measured.

Python 3 standard library only (no numpy); deterministic (fixed seeds, one
random.Random instance per sequence). Run time: a few seconds.

Usage
-----
    python3 scripts/gen_sample_data.py [--out DIR] [--appendix FILE]

    --out DIR        output folder (default: the repository's data/ folder, i.e.
                     <this script's folder>/../data)
    --appendix FILE  the paper's 4th-order plant in flapkit.statespace/1 form
                     (default: <repo>/data/reference/appendix_plant_4th_order.json,
                     a verbatim copy of the seed paper's Appendix matrices)

Outputs (in DIR)
----------------
truth_plant.json  The truth plant G(z), a discrete-time SISO state-space model
                  {"format": "flapkit.statespace/1", "sample_rate_hz": 10000,
                   "A": n x n, "B": n x 1, "C": 1 x n, "D": 1 x 1, "provenance": {...}},
                  every number written with repr() (exact round trip).
ident.csv         Identification record, 200,000 samples (20 s).
validate.csv      Validation record, 100,000 samples (10 s), other seeds.
                  CSV: a few '#' comment lines (SYNTHETIC, generator, seeds), then the
                  header "t,u,y", then one row per sample k = 0, 1, ...:
                  t = k/10000 s, u = input, y = noisy output; all written with '%.10g'.

Truth plant (fs = 10 kHz, T = 1e-4 s): series connection, signal flowing in this order,
------------------------------------------------------------------------------------
  1. P4: the seed paper's Appendix 4th-order plant (A_P, B_P, C_P, D_P as printed to
     4 decimals), with C_P divided by its DC gain C_P (I - A_P)^{-1} B_P (= 0.99554...)
     so that the block's DC gain is 1. Poles: 130.75 Hz (zeta 0.387) and 747.3 Hz
     (zeta 0.088); magnitude peak +4.45 dB at 117.4 Hz, mild dip near 445 Hz.
  2. M1: extra structural mode, biquad defined in discrete time by pole mapping
     z = exp(s T): poles s = -zeta_p w_p +- j w_p sqrt(1 - zeta_p^2) with
     f_p = 1050 Hz, zeta_p = 0.03 (MODE1_POLE_*); zeros likewise at f_z = 1250 Hz,
     zeta_z = 0.15 (MODE1_ZERO_*; a well-damped zero pair: a moderate dip, not a notch);
     H1(z) = k (z^2 + c1 z + c2) / (z^2 + a1 z + a2), k = (1 + a1 + a2) / (1 + c1 + c2)
     for unit DC gain. The paper's plant already has a 747 Hz mode, so this mode sits
     above it rather than near 700 Hz.
  3. M2: extra structural mode at f = 1450 Hz, zeta = 0.02 (MODE2_POLE_*): the exact
     zero-order-hold discretisation of w^2 / (s^2 + 2 zeta w s + w^2), i.e. poles
     exp(s T) and only the single sampling zero that the ZOH produces (no other finite
     zeros); unit DC gain (normalised numerically as well).
  4. AAF: anti-alias filter, 2nd-order Butterworth low-pass at 3 kHz, bilinear transform
     with prewarping (analogue corner (2/T) tan(pi fc T)); unit DC gain.
  5. DLY: pure delay of 2 samples (2 states: x1(k+1) = u(k), x2(k+1) = x1(k), y = x2).
  Each block is realised in state space (biquads in observable canonical form) and the
  blocks are joined by the exact block-lower-triangular series connection
  [x1; x2]: A = [[A1, 0], [B2 C1, A2]], B = [B1; B2 D1], C = [D2 C1, C2], D = D2 D1,
  in pure Python lists. Order n = 4 + 2 + 2 + 2 + 2 = 12. The records are simulated with
  exactly this (A, B, C, D) (the matrices written to truth_plant.json, which round-trip
  exactly), from zero initial state; the script checks that (a) a plain dense
  matrix-vector simulation and (b) the cascade of the five separately simulated blocks
  give the same y on the first 5000 samples (to 1e-9).

Checks printed by the script
----------------------------
  * DC gain C (I - A)^{-1} B + D, the magnitude peak frequency, and |G| at 10 Hz, 118 Hz,
    500 Hz, 1 kHz, 2 kHz. Frequency responses are evaluated as C (zI - A)^{-1} B + D with
    a small complex Gaussian elimination with partial pivoting written here.
  * Anti-resonance depth in 10 Hz - 2 kHz: at every frequency, how far 20 log10 |G| lies
    below the median of 20 log10 |G| over the surrounding octave (f / sqrt 2 .. f sqrt 2,
    log-spaced grid). Resonance peaks barely move a median, so this measures dips against
    their neighbourhood. Also, for every local minimum, its depth below the lower of the
    two adjacent local maxima (classic notch depth). Both must be <= 12 dB: the relative
    accuracy of an identified frequency response follows the local SNR, so the truth must
    not have deep notches.
  * Local SNR(f) = |G(f)|^2 var(u) / Phi_v(f) over 10 Hz - 2 kHz, required >= 15 dB.

Signals
-------
  u(k): white Gaussian, standard deviation U_STD = 0.3, clipped to [-1, 1] (the actuator
        input limit |u| <= 1 V). The recorded u is the clipped value, so y is exactly the
        linear response to the recorded u. Drawn with random.Random(seed).gauss(0, 0.3).
  y(k) = (G u)(k) + v(k), zero initial state.
  v(k) = g * ( L(z) e1(k) + FLOOR * e2(k) ): coloured output noise, e1 and e2 independent
        unit white Gaussian sequences (one random.Random each), L(z) a 2nd-order low-pass
        (Butterworth, bilinear with prewarping, corner NOISE_LP_HZ = 170 Hz, unit DC gain)
        so that the noise spectrum follows the plant's roll-off, FLOOR = 0.01 a small white
        floor (-40 dB relative to L's DC level; it dominates above about 1.55 kHz). Its
        spectrum is Phi_v(f) = g^2 (|L(f)|^2 + FLOOR^2).
        The scale g is computed once, from the identification record:
        g^2 = var(y_clean_ident) / (10^(SNR_DB/10) * var(v0_ident)), v0 = the unscaled
        noise L e1 + FLOOR e2 (sample variances), so the identification record has
        SNR = 10 log10(var(y_clean)/var(v)) = SNR_DB = 30 dB. The same g (same sensor) is
        used for the validation record, whose achieved SNR is therefore close to, not
        exactly, 30 dB; both are printed (and the exact variance of v0 for comparison).
  Seeds:   ident:    u 20091, e1 30091, e2 40091
           validate: u 20092, e1 30092, e2 40092
           (seed 12345 drives the 5000-sample simulator self-check; nothing is written)

Determinism: random.Random(int).gauss() and the float formatting used here are stable
in CPython 3; the files were produced with the Python version printed by the script.
See data/PROVENANCE.md for the generated numbers.
"""

import argparse
import cmath
import json
import math
import os
import random
import sys
import time

FS = 10000.0           # sample rate, Hz
T = 1.0 / FS           # sample time, s

MODE1_POLE_HZ = 1050.0
MODE1_POLE_ZETA = 0.03
MODE1_ZERO_HZ = 1250.0
MODE1_ZERO_ZETA = 0.15
MODE2_POLE_HZ = 1450.0
MODE2_POLE_ZETA = 0.02
AAF_HZ = 3000.0
DELAY_SAMPLES = 2

U_STD = 0.3
U_LIMIT = 1.0
SNR_DB = 30.0
NOISE_LP_HZ = 170.0
NOISE_FLOOR = 0.01

N_IDENT = 200000
N_VALIDATE = 100000
SEEDS = {
    "ident": {"u": 20091, "e1": 30091, "e2": 40091},
    "validate": {"u": 20092, "e1": 30092, "e2": 40092},
}

BAND = (10.0, 2000.0)            # band for the dip and local-SNR checks, Hz
MAX_DIP_DB = 12.0
MIN_LOCAL_SNR_DB = 15.0
REPORT_HZ = (10.0, 118.0, 500.0, 1000.0, 2000.0)


# ----------------------------------------------------------------------------- linear algebra
def solve(M, b):
    """Solves M x = b (real or complex) by Gaussian elimination with partial pivoting."""
    n = len(M)
    a = [list(M[i]) + [b[i]] for i in range(n)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(a[r][c]))
        if a[p][c] == 0:
            raise ZeroDivisionError("singular matrix")
        a[c], a[p] = a[p], a[c]
        piv = a[c][c]
        for r in range(c + 1, n):
            f = a[r][c] / piv
            if f != 0:
                row_r, row_c = a[r], a[c]
                for k in range(c, n + 1):
                    row_r[k] -= f * row_c[k]
    x = [0.0] * n
    for r in range(n - 1, -1, -1):
        s = a[r][n]
        for k in range(r + 1, n):
            s -= a[r][k] * x[k]
        x[r] = s / a[r][r]
    return x


class SS:
    """Discrete-time SISO state space: A n x n, B length n, C length n, D scalar (lists)."""

    def __init__(self, A, B, C, D, name=""):
        # "+ 0.0" turns the -0.0 that products like 0.0 * -x give into 0.0 (same value)
        self.A = [[float(v) + 0.0 for v in r] for r in A]
        self.B = [float(v) + 0.0 for v in B]
        self.C = [float(v) + 0.0 for v in C]
        self.D = float(D) + 0.0
        self.name = name
        n = len(self.B)
        assert len(self.A) == n and all(len(r) == n for r in self.A) and len(self.C) == n

    @property
    def n(self):
        return len(self.B)

    def tf_at(self, z):
        """C (zI - A)^{-1} B + D."""
        n = self.n
        if n == 0:
            return complex(self.D)
        M = [[(z if i == j else 0.0) - self.A[i][j] for j in range(n)] for i in range(n)]
        x = solve(M, [complex(v) for v in self.B])
        return sum(self.C[i] * x[i] for i in range(n)) + self.D

    def freq(self, hz):
        return self.tf_at(cmath.exp(2j * math.pi * hz / FS))

    def dc(self):
        return self.tf_at(1.0 + 0j).real


def series(first, second):
    """u -> first -> second -> y, exact block-lower-triangular connection."""
    n1, n2 = first.n, second.n
    A = [first.A[i] + [0.0] * n2 for i in range(n1)]
    A += [[second.B[i] * first.C[j] for j in range(n1)] + second.A[i] for i in range(n2)]
    B = first.B + [second.B[i] * first.D for i in range(n2)]
    C = [second.D * c for c in first.C] + second.C
    D = second.D * first.D
    return SS(A, B, C, D, first.name + "*" + second.name)


def biquad_ss(b0, b1, b2, a1, a2, name):
    """(b0 z^2 + b1 z + b2) / (z^2 + a1 z + a2) in observable canonical form."""
    return SS([[-a1, 1.0], [-a2, 0.0]], [b1 - a1 * b0, b2 - a2 * b0], [1.0, 0.0], b0, name)


def pole_pair_poly(f_hz, zeta):
    """z^2 + a1 z + a2 with roots exp(s T), s = -zeta w +- j w sqrt(1 - zeta^2)."""
    w = 2.0 * math.pi * f_hz
    sigma, wd = zeta * w, w * math.sqrt(1.0 - zeta * zeta)
    r = math.exp(-sigma * T)
    return -2.0 * r * math.cos(wd * T), r * r


# ----------------------------------------------------------------------------- plant blocks
def block_appendix(path):
    with open(path) as fh:
        j = json.load(fh)
    if j.get("format") != "flapkit.statespace/1" or float(j["sample_rate_hz"]) != FS:
        raise SystemExit("%s: not a flapkit.statespace/1 model at 10 kHz" % path)
    raw = SS(j["A"], [r[0] for r in j["B"]], j["C"][0], j["D"][0][0], "P4")
    dc = raw.dc()
    return SS(raw.A, raw.B, [c / dc for c in raw.C], raw.D / dc, "P4"), dc


def block_mode1():
    a1, a2 = pole_pair_poly(MODE1_POLE_HZ, MODE1_POLE_ZETA)
    c1, c2 = pole_pair_poly(MODE1_ZERO_HZ, MODE1_ZERO_ZETA)
    k = (1.0 + a1 + a2) / (1.0 + c1 + c2)
    return biquad_ss(k, k * c1, k * c2, a1, a2, "M1"), (k, k * c1, k * c2, a1, a2)


def block_mode2():
    w = 2.0 * math.pi * MODE2_POLE_HZ
    zeta = MODE2_POLE_ZETA
    sigma, wd = zeta * w, w * math.sqrt(1.0 - zeta * zeta)
    e = math.exp(-sigma * T)
    cw, sw = math.cos(wd * T), math.sin(wd * T)
    a1, a2 = -2.0 * e * cw, e * e
    b1 = 1.0 - e * (cw + sigma / wd * sw)          # exact ZOH numerator b1 z + b2
    b2 = e * e + e * (sigma / wd * sw - cw)
    k = (1.0 + a1 + a2) / (b1 + b2)                # = 1 up to rounding; enforce unit DC
    b1, b2 = k * b1, k * b2
    return biquad_ss(0.0, b1, b2, a1, a2, "M2"), (0.0, b1, b2, a1, a2)


def butter2_lowpass(fc_hz, name):
    """2nd-order Butterworth low-pass, bilinear with prewarping; unit DC gain."""
    K = math.tan(math.pi * fc_hz / FS)
    r2 = math.sqrt(2.0)
    norm = 1.0 / (1.0 + r2 * K + K * K)
    b0 = K * K * norm
    a1 = 2.0 * (K * K - 1.0) * norm
    a2 = (1.0 - r2 * K + K * K) * norm
    return biquad_ss(b0, 2.0 * b0, b0, a1, a2, name), (b0, 2.0 * b0, b0, a1, a2)


def block_delay(d):
    A = [[1.0 if j == i - 1 else 0.0 for j in range(d)] for i in range(d)]
    B = [1.0] + [0.0] * (d - 1)
    C = [0.0] * (d - 1) + [1.0]
    return SS(A, B, C, 0.0, "DLY")


# ----------------------------------------------------------------------------- simulation
def compile_simulator(sys_):
    """Returns f(u_list) -> y_list simulating sys_ from zero state.

    The step is generated as straight-line Python with the matrix entries inlined by
    repr() (exact), skipping entries that are exactly zero (adding 0.0 * x changes
    nothing for finite x), so this is the same (A, B, C, D), just fast.
    """
    n = sys_.n

    def lin(row, coefs_u):
        terms = ["%r*x%d" % (a, j) for j, a in enumerate(row) if a != 0.0]
        if coefs_u != 0.0:
            terms.append("%r*u" % coefs_u)
        return " + ".join(terms) if terms else "0.0"

    xs = ", ".join("x%d" % i for i in range(n))
    lines = ["def run(us):"]
    lines.append("    %s = %s" % (xs, ", ".join("0.0" for _ in range(n))) if n else "    pass")
    lines.append("    out = []")
    lines.append("    app = out.append")
    lines.append("    for u in us:")
    lines.append("        app(%s)" % lin(sys_.C, sys_.D))
    if n:
        lines.append("        %s = %s" % (xs, ", ".join(lin(sys_.A[i], sys_.B[i])
                                                       for i in range(n))))
    lines.append("    return out")
    ns = {}
    exec("\n".join(lines), ns)  # noqa: S102 - generated from our own numbers only
    return ns["run"]


def simulate_dense(sys_, us):
    """Plain dense x(k+1) = A x + B u, y = C x + D u (reference for checking)."""
    n = sys_.n
    x = [0.0] * n
    ys = []
    for u in us:
        ys.append(sum(sys_.C[i] * x[i] for i in range(n)) + sys_.D * u)
        x = [sum(sys_.A[i][j] * x[j] for j in range(n)) + sys_.B[i] * u for i in range(n)]
    return ys


def variance(xs):
    m = sum(xs) / len(xs)
    return sum((v - m) ** 2 for v in xs) / len(xs)


def db20(x):
    return 20.0 * math.log10(abs(x))


def db10(x):
    return 10.0 * math.log10(x)


def logspace(f0, f1, n):
    return [f0 * (f1 / f0) ** (i / (n - 1)) for i in range(n)]


# ----------------------------------------------------------------------------- analysis
def peak_frequency(sys_):
    grid = logspace(1.0, FS / 2 - 1.0, 3000)
    mags = [abs(sys_.freq(f)) for f in grid]
    i = max(range(len(grid)), key=lambda k: mags[k])
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    for _ in range(80):                      # golden-section refinement of the maximum
        m1, m2 = lo + 0.382 * (hi - lo), lo + 0.618 * (hi - lo)
        if abs(sys_.freq(m1)) > abs(sys_.freq(m2)):
            hi = m2
        else:
            lo = m1
    f = 0.5 * (lo + hi)
    return f, abs(sys_.freq(f))


def dip_check(sys_):
    """Worst depth of |G| below the running one-octave median of |G| (dB), in BAND."""
    pts_per_oct = 96
    f0, f1 = BAND[0] / 2 ** 0.5, BAND[1] * 2 ** 0.5
    n = int(round(math.log2(f1 / f0) * pts_per_oct)) + 1
    grid = logspace(f0, f1, n)
    mag = [db20(sys_.freq(f)) for f in grid]
    half = pts_per_oct // 2
    worst = (-1e9, None, None, None)
    for i in range(half, n - half):
        if grid[i] < BAND[0] or grid[i] > BAND[1]:
            continue
        window = sorted(mag[i - half:i + half + 1])
        med = window[len(window) // 2]
        depth = med - mag[i]
        if depth > worst[0]:
            worst = (depth, grid[i], mag[i], med)
    minima = [(grid[i], mag[i]) for i in range(1, n - 1)
              if mag[i] < mag[i - 1] and mag[i] < mag[i + 1] and BAND[0] <= grid[i] <= BAND[1]]
    maxima = [(grid[i], mag[i]) for i in range(1, n - 1)
              if mag[i] > mag[i - 1] and mag[i] > mag[i + 1] and BAND[0] <= grid[i] <= BAND[1]]
    # classic notch depth: each local minimum against the lower of its two adjacent local
    # maxima (or the band edge when |G| is monotonic up to it), inside BAND
    inband = [i for i in range(n) if BAND[0] <= grid[i] <= BAND[1]]
    i0, i1 = inband[0], inband[-1]
    classic = []
    for i in range(i0 + 1, i1):
        if not (mag[i] < mag[i - 1] and mag[i] < mag[i + 1]):
            continue
        l = i
        while l > i0 and mag[l - 1] > mag[l]:
            l -= 1
        r = i
        while r < i1 and mag[r + 1] > mag[r]:
            r += 1
        classic.append((grid[i], min(mag[l], mag[r]) - mag[i]))
    return worst, minima, maxima, classic


def local_snr(sys_, noise_lp, g, var_u):
    grid = logspace(BAND[0], BAND[1], 2000)
    worst = (1e9, None)
    vals = []
    for f in grid:
        phi_y = abs(sys_.freq(f)) ** 2 * var_u
        phi_v = g * g * (abs(noise_lp.freq(f)) ** 2 + NOISE_FLOOR ** 2)
        s = db10(phi_y / phi_v)
        vals.append((f, s))
        if s < worst[0]:
            worst = (s, f)
    return worst, vals


# ----------------------------------------------------------------------------- records
def make_input(seed, n):
    rng = random.Random(seed)
    gauss = rng.gauss
    us = []
    clipped = 0
    for _ in range(n):
        u = gauss(0.0, U_STD)
        if u > U_LIMIT:
            u, clipped = U_LIMIT, clipped + 1
        elif u < -U_LIMIT:
            u, clipped = -U_LIMIT, clipped + 1
        us.append(u)
    return us, clipped


def make_unscaled_noise(noise_run, seed1, seed2, n):
    r1, r2 = random.Random(seed1), random.Random(seed2)
    e1 = [r1.gauss(0.0, 1.0) for _ in range(n)]
    lp = noise_run(e1)
    return [a + NOISE_FLOOR * r2.gauss(0.0, 1.0) for a in lp]


def write_csv(path, name, seeds, us, ys, extra_comments):
    tmp = path + ".tmp"
    with open(tmp, "w", newline="\n") as fh:
        fh.write("# SYNTHETIC %s record for flapkit - simulated, never measured.\n" % name)
        fh.write("# generator: scripts/gen_sample_data.py (Python %s); truth plant: "
                 "truth_plant.json; see PROVENANCE.md\n" % sys.version.split()[0])
        fh.write("# seeds: u %d, noise e1 %d, noise e2 %d; fs = 10000 Hz; t = k/10000 s\n"
                 % (seeds["u"], seeds["e1"], seeds["e2"]))
        for c in extra_comments:
            fh.write("# %s\n" % c)
        fh.write("t,u,y\n")
        fh.write("".join("%.10g,%.10g,%.10g\n" % (k / FS, u, y)
                         for k, (u, y) in enumerate(zip(us, ys))))
    os.replace(tmp, path)


def fmt_matrix_json(rows):
    return "[" + ",\n        ".join("[" + ", ".join(repr(v) for v in r) + "]" for r in rows) + "]"


def write_plant_json(path, plant, provenance):
    text = ("{\n"
            '  "format": "flapkit.statespace/1",\n'
            '  "sample_rate_hz": 10000,\n'
            '  "A": %s,\n'
            '  "B": %s,\n'
            '  "C": %s,\n'
            '  "D": %s,\n'
            '  "provenance": %s\n'
            "}\n") % (fmt_matrix_json(plant.A),
                      fmt_matrix_json([[b] for b in plant.B]),
                      fmt_matrix_json([plant.C]),
                      fmt_matrix_json([[plant.D]]),
                      json.dumps(provenance, indent=4, ensure_ascii=False).replace("\n", "\n  "))
    tmp = path + ".tmp"
    with open(tmp, "w", newline="\n") as fh:
        fh.write(text)
    os.replace(tmp, path)
    # round-trip check: the file holds exactly the matrices we simulate with
    with open(path) as fh:
        j = json.load(fh)
    assert j["A"] == plant.A and [r[0] for r in j["B"]] == plant.B
    assert j["C"][0] == plant.C and j["D"][0][0] == plant.D


# ----------------------------------------------------------------------------- main
def main():
    repo = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(repo, "data"), help="output folder")
    ap.add_argument("--appendix",
                    default=os.path.join(repo, "data", "reference", "appendix_plant_4th_order.json"),
                    help="the paper's 4th-order plant (flapkit.statespace/1)")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    t_start = time.time()
    print("gen_sample_data: Python %s" % sys.version.split()[0])

    # --- truth plant
    p4, p4_dc_raw = block_appendix(args.appendix)
    m1, m1_coef = block_mode1()
    m2, m2_coef = block_mode2()
    aaf, aaf_coef = butter2_lowpass(AAF_HZ, "AAF")
    dly = block_delay(DELAY_SAMPLES)
    blocks = [p4, m1, m2, aaf, dly]
    plant = blocks[0]
    for b in blocks[1:]:
        plant = series(plant, b)
    print("truth plant: order %d = %s" % (plant.n, " + ".join("%s(%d)" % (b.name, b.n)
                                                                for b in blocks)))
    print("  appendix plant raw DC gain %r (C_P scaled by 1/that)" % p4_dc_raw)
    for b in blocks:
        print("  block %-3s DC gain %.15f" % (b.name, b.dc()))
    dc = plant.dc()
    fpk, mpk = peak_frequency(plant)
    print("  DC gain C(I-A)^-1 B + D = %.15f" % dc)
    print("  magnitude peak: %.2f Hz, |G| = %.4f (%.2f dB)" % (fpk, mpk, db20(mpk)))
    resp = {}
    for f in REPORT_HZ:
        g = plant.freq(f)
        resp[f] = g
        print("  |G(%6.0f Hz)| = %.5f  (%7.2f dB, phase %8.2f deg)"
              % (f, abs(g), db20(g), math.degrees(cmath.phase(g))))
    (depth, fdip, mdip, med), minima, maxima, classic = dip_check(plant)
    print("  local maxima of |G| in %g-%g Hz: %s" % (BAND[0], BAND[1], ", ".join(
        "%.1f Hz (%.2f dB)" % m for m in maxima)))
    print("  local minima of |G| in %g-%g Hz: %s" % (BAND[0], BAND[1], ", ".join(
        "%.1f Hz (%.2f dB)" % m for m in minima)))
    print("  worst dip below one-octave running median: %.2f dB at %.1f Hz "
          "(|G| %.2f dB vs median %.2f dB)" % (depth, fdip, mdip, med))
    print("  notch depth below the lower adjacent peak: %s" % ", ".join(
        "%.1f Hz: %.2f dB" % c for c in classic))
    if depth > MAX_DIP_DB or any(c[1] > MAX_DIP_DB for c in classic):
        raise SystemExit("truth plant has an anti-resonance deeper than %g dB" % MAX_DIP_DB)

    # --- simulator, checked against a dense simulation and against the block cascade
    run = compile_simulator(plant)
    chk_u, _ = make_input(12345, 5000)
    y_fast = run(chk_u)
    y_dense = simulate_dense(plant, chk_u)
    sig = chk_u
    for b in blocks:
        sig = simulate_dense(b, sig)
    err_dense = max(abs(a - b) for a, b in zip(y_fast, y_dense))
    err_casc = max(abs(a - b) for a, b in zip(y_fast, sig))
    print("  simulator check (5000 samples): max |y_fast - y_dense| = %.3g, "
          "max |y_fast - y_cascade| = %.3g" % (err_dense, err_casc))
    if err_dense > 1e-9 or err_casc > 1e-9:
        raise SystemExit("simulator check failed")

    # --- noise model
    noise_lp, noise_coef = butter2_lowpass(NOISE_LP_HZ, "NLP")
    noise_run = compile_simulator(noise_lp)
    imp = noise_run([1.0] + [0.0] * 49999)
    var_v0_exact = sum(h * h for h in imp) + NOISE_FLOOR ** 2

    # --- records
    results = {}
    g_scale = None
    for name, n in (("ident", N_IDENT), ("validate", N_VALIDATE)):
        sd = SEEDS[name]
        t0 = time.time()
        us, nclip = make_input(sd["u"], n)
        yc = run(us)
        v0 = make_unscaled_noise(noise_run, sd["e1"], sd["e2"], n)
        if g_scale is None:
            g_scale = math.sqrt(variance(yc) / (10 ** (SNR_DB / 10) * variance(v0)))
        v = [g_scale * a for a in v0]
        ys = [a + b for a, b in zip(yc, v)]
        snr = db10(variance(yc) / variance(v))
        results[name] = dict(var_v0=variance(v0), n=n, clipped=nclip, var_u=variance(us), std_y=variance(yc) ** 0.5,
                             std_v=variance(v) ** 0.5, snr=snr, us=us, ys=ys, seeds=sd)
        print("%s: %d samples, %d clipped inputs, std(u) = %.5f, std(y_clean) = %.5f, "
              "std(v) = %.6f, SNR = %.3f dB (%.1f s)"
              % (name, n, nclip, variance(us) ** 0.5, results[name]["std_y"],
                 results[name]["std_v"], snr, time.time() - t0))

    (snr_min, f_snr_min), snr_vals = local_snr(plant, noise_lp, g_scale, results["ident"]["var_u"])
    snr_max = max(snr_vals, key=lambda p: p[1])
    print("noise: L = Butterworth LP %g Hz, floor %g, scale g = %r (same for both records); "
          "var of unscaled noise: exact %.6f, ident sample %.6f"
          % (NOISE_LP_HZ, NOISE_FLOOR, g_scale, var_v0_exact, results["ident"]["var_v0"]))
    print("local SNR |G|^2 var(u) / Phi_v over %g-%g Hz: min %.2f dB at %.1f Hz, max %.2f dB "
          "at %.1f Hz" % (BAND[0], BAND[1], snr_min, f_snr_min, snr_max[1], snr_max[0]))
    for f in sorted(REPORT_HZ + tuple(round(m[0], 1) for m in minima)):
        s = db10(abs(plant.freq(f)) ** 2 * results["ident"]["var_u"] /
                 (g_scale ** 2 * (abs(noise_lp.freq(f)) ** 2 + NOISE_FLOOR ** 2)))
        print("  local SNR at %6.0f Hz: %.2f dB" % (f, s))
    if snr_min < MIN_LOCAL_SNR_DB:
        raise SystemExit("local SNR below %g dB: adjust the noise filter" % MIN_LOCAL_SNR_DB)

    # --- write
    provenance = {
        "synthetic": True,
        "description": "SYNTHETIC truth plant for flapkit sample data (not measured). "
                       "Series connection P4 -> M1 -> M2 -> AAF -> DLY, states in that order.",
        "generator": "scripts/gen_sample_data.py",
        "sample_rate_hz": 10000,
        "order": plant.n,
        "blocks": [
            {"name": "P4", "states": "0-3",
             "what": "seed paper Appendix 4th-order plant (A_P, B_P, C_P, D_P as printed), "
                     "C_P divided by its DC gain %r to give unit DC gain" % p4_dc_raw},
            {"name": "M1", "states": "4-5",
             "what": "structural mode, pole mapping z = exp(sT): poles %g Hz zeta %g, zeros "
                     "%g Hz zeta %g, unit DC gain" % (MODE1_POLE_HZ, MODE1_POLE_ZETA,
                                                      MODE1_ZERO_HZ, MODE1_ZERO_ZETA),
             "b0_b1_b2_a1_a2": list(m1_coef)},
            {"name": "M2", "states": "6-7",
             "what": "structural mode, ZOH discretisation of w^2/(s^2+2 zeta w s+w^2), "
                     "%g Hz zeta %g (poles exp(sT), one sampling zero), unit DC gain"
                     % (MODE2_POLE_HZ, MODE2_POLE_ZETA),
             "b0_b1_b2_a1_a2": list(m2_coef)},
            {"name": "AAF", "states": "8-9",
             "what": "anti-alias filter: 2nd-order Butterworth low-pass %g Hz, bilinear with "
                     "prewarping, unit DC gain" % AAF_HZ,
             "b0_b1_b2_a1_a2": list(aaf_coef)},
            {"name": "DLY", "states": "10-11", "what": "pure delay of %d samples" % DELAY_SAMPLES},
        ],
        "biquad_realisation": "(b0 z^2+b1 z+b2)/(z^2+a1 z+a2) -> A=[[-a1,1],[-a2,0]], "
                              "B=[b1-a1 b0, b2-a2 b0], C=[1,0], D=b0",
        "series_connection": "A=[[A1,0],[B2 C1,A2]], B=[B1;B2 D1], C=[D2 C1,C2], D=D2 D1",
        "dc_gain": dc,
        "peak_hz": round(fpk, 3),
        "peak_abs": mpk,
        "abs_G": {("%g Hz" % f): abs(resp[f]) for f in REPORT_HZ},
        "records": "ident.csv and validate.csv were simulated with exactly these matrices; "
                   "see PROVENANCE.md",
        "paper": "N. O. Perez-Arancibia, J. P. Whitney, R. J. Wood, Lift force control of "
                 "flapping-wing microrobots using adaptive feedforward schemes, "
                 "IEEE/ASME Trans. Mechatronics, 2013 (seed paper)",
    }
    write_plant_json(os.path.join(args.out, "truth_plant.json"), plant, provenance)
    for name in ("ident", "validate"):
        r = results[name]
        comments = ["u: white Gaussian std %g clipped to [-%g, %g]; y = truth(u) from zero state "
                    "+ coloured noise, SNR %.2f dB" % (U_STD, U_LIMIT, U_LIMIT, r["snr"])]
        write_csv(os.path.join(args.out, name + ".csv"), name, r["seeds"], r["us"], r["ys"],
                  comments)
    for fn in ("truth_plant.json", "ident.csv", "validate.csv"):
        p = os.path.join(args.out, fn)
        print("wrote %s (%d bytes)" % (p, os.path.getsize(p)))
    print("total run time %.1f s" % (time.time() - t_start))


if __name__ == "__main__":
    main()
