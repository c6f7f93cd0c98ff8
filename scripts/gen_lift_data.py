#!/usr/bin/env python3
"""Generates data/lift/lift_lookup.csv: a SYNTHETIC lift lookup record in the spirit of Fig. 17
of [PerezArancibia2011] (average lift per wing vs. amplitude of the actuator displacement y at
f_r = 105, 120, 135, 150, 180 Hz). Never measured: see data/lift/PROVENANCE.md.

Generating model, per frequency f (lift in mg per wing, amplitude in units of y):
    lift = s_f * (a - a35_f) + 35 + noise,   noise ~ N(0, 0.6^2) mg, seed 20110601,
where a35_f (the amplitude that gives 35 mg) is chosen from the paper's Table II and the
Appendix plant P(z) (data/reference/appendix_plant_4th_order.json):
    a35_f = RMS_TableII(f) * sqrt(2) * |P(e^{j 2 pi f / f_s})|,
so that `flapkit lift --target-mg 35` computes RMS(u) = a35 / (|P| sqrt 2) = Table II's value
(up to the fitting noise). At 105 Hz (infeasible in Table II) the line is low: its largest lift
for |u| <= 1.4 is below 35 mg. Amplitudes: n_f points evenly spread over
[lo_f, 1.4 |P(f)|], rounded to 3 decimals; lift rounded to 2 decimals.

Standard library only. Usage: python3 scripts/gen_lift_data.py [OUT.csv]
"""
import cmath
import json
import math
import os
import random
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SEED = 20110601
NOISE_MG = 0.6
U_SPAN = 1.4  # amplitudes up to U_SPAN * |P(f)|

# f_hz: (slope s_f in mg per unit amplitude, Table II RMS of u or None, lowest amplitude, points)
LINES = {
    105: (12.0, None, 0.6, 6),
    120: (20.0, 0.9340, 0.8, 7),
    135: (26.0, 0.8606, 0.9, 5),
    150: (35.0, 0.7521, 0.8, 8),
    180: (45.0, 0.9408, 0.9, 6),
}
INTERCEPT_105 = -2.0  # the 105 Hz line: lift = 12 a - 2 (largest lift ~ 25 mg for |u| <= 1.4)


def plant_gain(path, hz):
    """|P(e^{j 2 pi hz / fs})| of a flapkit.statespace/1 model, by Gaussian elimination."""
    with open(path) as f:
        m = json.load(f)
    A, B, C = m["A"], [b[0] for b in m["B"]], m["C"][0]
    D = m["D"][0][0]
    n = len(A)
    z = cmath.exp(2j * math.pi * hz / m["sample_rate_hz"])
    M = [[(z if i == j else 0) - A[i][j] for j in range(n)] + [B[i]] for i in range(n)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(M[r][c]))
        M[c], M[p] = M[p], M[c]
        for r in range(n):
            if r != c:
                k = M[r][c] / M[c][c]
                M[r] = [M[r][q] - k * M[c][q] for q in range(n + 1)]
    x = [M[i][n] / M[i][i] for i in range(n)]
    return abs(D + sum(C[i] * x[i] for i in range(n)))


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "data", "lift", "lift_lookup.csv")
    plant = os.path.join(ROOT, "data", "reference", "appendix_plant_4th_order.json")
    rng = random.Random(SEED)
    rows = []
    for hz, (slope, rms, lo, points) in LINES.items():
        gain = plant_gain(plant, hz)
        if rms is None:
            intercept = INTERCEPT_105
        else:
            a35 = rms * math.sqrt(2.0) * gain
            intercept = 35.0 - slope * a35
        hi = U_SPAN * gain
        for i in range(points):
            a = round(lo + (hi - lo) * i / (points - 1), 3)
            lift = slope * a + intercept + rng.gauss(0.0, NOISE_MG)
            rows.append((hz, a, round(lift, 2)))
    with open(out, "w", newline="\n") as f:
        f.write("# SYNTHETIC lift lookup record (not measured): scripts/gen_lift_data.py, seed %d\n"
                % SEED)
        f.write("# average lift per wing (mg) vs amplitude of y, in the spirit of Fig. 17\n")
        f.write("frequency_hz,amplitude,lift_mg\n")
        for hz, a, lift in rows:
            f.write("%d,%.3f,%.2f\n" % (hz, a, lift))


if __name__ == "__main__":
    main()
