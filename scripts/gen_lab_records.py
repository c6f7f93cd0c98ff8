#!/usr/bin/env python3
"""Generate SYNTHETIC short records of the kinds laboratories write (issue 15's test cases).

Nothing here was measured. A known, lightly damped 6-state plant (the "truth") is simulated
with four inputs that real identification experiments use, so that `flapkit identify` can be
checked against the exact answer on records like the public benchmark ones (a flexible arm
under a sweep, a wing with a highly coloured input, periodic multisines, short noisy runs).

Python 3 standard library only; deterministic (fixed seeds, one random.Random per sequence);
runs in well under a second.

Usage
-----
    python3 scripts/gen_lab_records.py [--out DIR] [--seed S] [--fs HZ]

    --out DIR   output folder (default: out/lab_records under the repository root)
    --seed S    another realisation of every record: 100 S is added to each seed below
                (default 0, the records the tests and the docs quote)
    --fs HZ     another sample rate (default 1000): every frequency below (the modes, the
                low-pass corner, the sweep) is scaled by HZ / 1000, so that the sampled plant,
                the inputs and the outputs are the same numbers up to rounding, and only the
                time column and the rates differ (tests/apps/identify_scan_test.cc)

Outputs (in DIR)
----------------
truth.json            the truth plant, flapkit.statespace/1 (every number with repr(): exact)
CASE_est.csv          estimation record of CASE (header t,u,y; '#' comment lines first)
CASE_val.csv          validation record of CASE: an independent experiment of the same kind
                      (other seeds; the sweep runs downwards)
for CASE in sweep, lowpass, multisine, white (table below). Rows: t = k / FS, u, y, written
with '%.17g'.

Truth plant (FS = 1000 Hz)
--------------------------
Three modes in parallel, each the exact zero-order-hold discretisation of
    g_i w_i^2 / (s^2 + 2 zeta_i w_i s + w_i^2),  w_i = 2 pi f_i:
    f = 20 Hz, zeta 0.02, g 0.5;  f = 55 Hz, zeta 0.03, g 0.3;  f = 110 Hz, zeta 0.03, g 0.2.
DC gain 1, D = 0, 6 states, poles of radius 0.9975-0.9795: lightly damped.

Cases
-----
case       samples  input                                                 output noise
sweep      1000     linear sine sweep 1 -> 250 Hz (val: 250 -> 1 Hz), amp 1  white, 30 dB SNR
lowpass    1000     white noise through a 6th-order Butterworth low-pass at  white, 30 dB SNR
                    50 Hz = 10 % of Nyquist (bilinear, prewarped; 3 cascaded
                    RBJ sections), unit RMS; the filter's first 500 samples
                    are discarded
multisine  1024     20 lines k * FS / 128 (k = 1..20, 7.8-156 Hz), equal       white, 30 dB SNR
                    amplitudes, random phases, unit RMS, 8 periods of 128;
                    simulated from 4 periods earlier (steady state, as labs
                    discard the first periods)
white      1000     white Gaussian, unit variance                          white, 10 dB SNR
The noise scale makes var(noise) = var(y_clean) / 10^(SNR/10) exactly on each record
(sample variances). Every record starts from zero plant state except the multisine's.
Seeds: case index c (sweep 0, lowpass 1, multisine 2, white 3), record r (est 0, val 1):
input 1000 + 10 c + r, noise 2000 + 10 c + r (plus 100 S with --seed S).
"""

import argparse
import json
import math
import os
import random
import sys

FS = 1000.0
T = 1.0 / FS
MODES = [(20.0, 0.02, 0.5), (55.0, 0.03, 0.3), (110.0, 0.03, 0.2)]  # (f Hz, zeta, DC gain)
CASES = ["sweep", "lowpass", "multisine", "white"]
SNR_DB = {"sweep": 30.0, "lowpass": 30.0, "multisine": 30.0, "white": 10.0}
LOWPASS_HZ = 50.0
LOWPASS_ORDER = 6
LOWPASS_DISCARD = 500
MULTISINE_PERIOD = 128
MULTISINE_LINES = 20
MULTISINE_PERIODS = 8
MULTISINE_SETTLE_PERIODS = 4
SWEEP_HZ = (1.0, 250.0)


def set_rate(fs_hz):
    """--fs: scale every frequency with the sample rate (the sampled records stay the same)."""
    global FS, T, MODES, LOWPASS_HZ, SWEEP_HZ
    k = fs_hz / FS
    FS, T = fs_hz, 1.0 / fs_hz
    MODES = [(f * k, z, g) for f, z, g in MODES]
    LOWPASS_HZ *= k
    SWEEP_HZ = (SWEEP_HZ[0] * k, SWEEP_HZ[1] * k)


def zoh_mode(f_hz, zeta, gain):
    """Exact ZOH discretisation of gain w^2 / (s^2 + 2 zeta w s + w^2), state (position,
    velocity): returns (Phi 2x2, Gamma 2, C 2)."""
    w = 2.0 * math.pi * f_hz
    wd = w * math.sqrt(1.0 - zeta * zeta)
    a = zeta * w
    e = math.exp(-a * T)
    c, s = math.cos(wd * T), math.sin(wd * T)
    phi = [[e * (c + a / wd * s), e * s / wd],
           [-e * w * w / wd * s, e * (c - a / wd * s)]]
    # Gamma = A^{-1} (Phi - I) B with A = [[0, 1], [-w^2, -2 a]], B = [0, gain w^2]:
    # A^{-1} = [[-2a / w^2, -1 / w^2], [1, 0]].
    m00, m01 = phi[0][0] - 1.0, phi[0][1]
    m10, m11 = phi[1][0], phi[1][1] - 1.0
    bv = gain * w * w
    v0, v1 = m01 * bv, m11 * bv  # (Phi - I) B
    gamma = [(-2.0 * a * v0 - v1) / (w * w), v0]
    return phi, gamma, [1.0, 0.0]


def truth_plant():
    n = 2 * len(MODES)
    A = [[0.0] * n for _ in range(n)]
    B = [0.0] * n
    C = [0.0] * n
    for i, (f, z, g) in enumerate(MODES):
        phi, gamma, c = zoh_mode(f, z, g)
        for r in range(2):
            for q in range(2):
                A[2 * i + r][2 * i + q] = phi[r][q]
            B[2 * i + r] = gamma[r]
            C[2 * i + r] = c[r]
    return A, B, C, 0.0


def simulate(plant, us, x0=None):
    A, B, C, D = plant
    n = len(B)
    x = list(x0) if x0 else [0.0] * n
    ys = []
    for u in us:
        ys.append(sum(C[i] * x[i] for i in range(n)) + D * u)
        x = [sum(A[r][q] * x[q] for q in range(n)) + B[r] * u for r in range(n)]
    return ys, x


def dc_gain(plant):
    # The modes are decoupled 2 x 2 blocks: solve (I - A_i) x = B_i per block.
    A, B, C, D = plant
    total = D
    for i in range(len(B) // 2):
        a, b = 1.0 - A[2 * i][2 * i], -A[2 * i][2 * i + 1]
        c, d = -A[2 * i + 1][2 * i], 1.0 - A[2 * i + 1][2 * i + 1]
        det = a * d - b * c
        x0 = (d * B[2 * i] - b * B[2 * i + 1]) / det
        x1 = (-c * B[2 * i] + a * B[2 * i + 1]) / det
        total += C[2 * i] * x0 + C[2 * i + 1] * x1
    return total


def rms(xs):
    return math.sqrt(sum(x * x for x in xs) / len(xs))


def variance(xs):
    m = sum(xs) / len(xs)
    return sum((x - m) ** 2 for x in xs) / len(xs)


def butterworth_sections(fc_hz, order):
    """RBJ low-pass biquads at fc with the Butterworth Q of each pole pair (bilinear transform,
    prewarped at fc): their cascade is the order-`order` digital Butterworth low-pass."""
    sections = []
    w0 = 2.0 * math.pi * fc_hz / FS
    for k in range(order // 2):
        q = 1.0 / (2.0 * math.sin((2 * k + 1) * math.pi / (2 * order)))
        alpha = math.sin(w0) / (2.0 * q)
        cw = math.cos(w0)
        a0 = 1.0 + alpha
        b = [(1.0 - cw) / 2.0 / a0, (1.0 - cw) / a0, (1.0 - cw) / 2.0 / a0]
        a = [-2.0 * cw / a0, (1.0 - alpha) / a0]
        sections.append((b, a))
    return sections


def filter_biquads(sections, xs):
    for b, a in sections:
        out = []
        x1 = x2 = y1 = y2 = 0.0
        for x in xs:
            y = b[0] * x + b[1] * x1 + b[2] * x2 - a[0] * y1 - a[1] * y2
            x2, x1, y2, y1 = x1, x, y1, y
            out.append(y)
        xs = out
    return xs


def make_input(case, record, rng):
    if case == "sweep":
        n = 1000
        f0, f1 = SWEEP_HZ if record == 0 else SWEEP_HZ[::-1]
        dur = n * T
        # phase of a linear chirp f(t) = f0 + (f1 - f0) t / dur
        return [math.sin(2.0 * math.pi * (f0 * k * T + 0.5 * (f1 - f0) * (k * T) ** 2 / dur))
                for k in range(n)], None
    if case == "lowpass":
        n = 1000
        w = [rng.gauss(0.0, 1.0) for _ in range(n + LOWPASS_DISCARD)]
        u = filter_biquads(butterworth_sections(LOWPASS_HZ, LOWPASS_ORDER), w)[LOWPASS_DISCARD:]
        s = rms(u)
        return [x / s for x in u], None
    if case == "multisine":
        phases = [rng.uniform(0.0, 2.0 * math.pi) for _ in range(MULTISINE_LINES)]
        P = MULTISINE_PERIOD
        period = [sum(math.cos(2.0 * math.pi * (l + 1) * k / P + phases[l])
                      for l in range(MULTISINE_LINES)) for k in range(P)]
        s = rms(period)
        period = [x / s for x in period]
        total = MULTISINE_PERIODS + MULTISINE_SETTLE_PERIODS
        return period * total, MULTISINE_SETTLE_PERIODS * P
    if case == "white":
        return [rng.gauss(0.0, 1.0) for _ in range(1000)], None
    raise ValueError(case)


def write_csv(path, case, record, seeds, us, ys, snr):
    with open(path, "w") as f:
        f.write("# SYNTHETIC record (never measured), flapkit scripts/gen_lab_records.py\n")
        f.write("# case %s, %s record, seeds input %d noise %d, output SNR %.1f dB, fs %g Hz\n"
                % (case, "estimation" if record == 0 else "validation", seeds[0], seeds[1],
                   snr, FS))
        f.write("t,u,y\n")
        for k, (u, y) in enumerate(zip(us, ys)):
            f.write("%.17g,%.17g,%.17g\n" % (k * T, u, y))


def write_truth(path, plant):
    A, B, C, D = plant
    doc = {"format": "flapkit.statespace/1", "sample_rate_hz": FS,
           "A": A, "B": [[b] for b in B], "C": [C], "D": [[D]],
           "provenance": {"method": "truth", "generator": "scripts/gen_lab_records.py",
                          "synthetic": True,
                          "modes": [{"hz": f, "zeta": z, "dc_gain": g} for f, z, g in MODES]}}
    with open(path, "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(here, "..", "out", "lab_records"))
    ap.add_argument("--seed", type=int, default=0,
                    help="another realisation: 100 * SEED is added to every seed")
    ap.add_argument("--fs", type=float, default=FS,
                    help="sample rate in Hz; every frequency is scaled with it")
    args = ap.parse_args()
    if not (args.fs > 0 and math.isfinite(args.fs)):
        ap.error("--fs must be a positive number of Hz")
    if args.fs != FS:
        set_rate(args.fs)
    os.makedirs(args.out, exist_ok=True)
    plant = truth_plant()
    write_truth(os.path.join(args.out, "truth.json"), plant)
    print("truth: %d states at %g Hz, DC gain %.12g" % (len(plant[1]), FS, dc_gain(plant)))
    for c, case in enumerate(CASES):
        for r, tag in enumerate(["est", "val"]):
            seeds = (1000 + 10 * c + r + 100 * args.seed, 2000 + 10 * c + r + 100 * args.seed)
            u, settle = make_input(case, r, random.Random(seeds[0]))
            y, _ = simulate(plant, u)
            if settle:
                u, y = u[settle:], y[settle:]
            noise_rng = random.Random(seeds[1])
            e = [noise_rng.gauss(0.0, 1.0) for _ in y]
            g = math.sqrt(variance(y) / (10.0 ** (SNR_DB[case] / 10.0) * variance(e)))
            ys = [yk + g * ek for yk, ek in zip(y, e)]
            path = os.path.join(args.out, "%s_%s.csv" % (case, tag))
            write_csv(path, case, r, seeds, u, ys, SNR_DB[case])
            print("%-10s %s: %5d samples, rms u %.3f, rms y %.3f, noise std %.4g -> %s"
                  % (case, tag, len(u), rms(u), rms(y), g, path))
    return 0


if __name__ == "__main__":
    sys.exit(main())
