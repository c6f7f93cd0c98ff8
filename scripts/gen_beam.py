#!/usr/bin/env python3
"""Generate a SYNTHETIC large sparse descriptor model: a clamped-free Euler-Bernoulli beam.

The model stands for the bimorph piezoelectric actuator of a flapping-wing microrobot seen as a
cantilever. It is synthetic: the geometry and material numbers below are chosen so that the
first bending mode is near 120 Hz (close to the resonance of the identified plant in data/)
and nothing was measured. It exists to exercise flapkit's sparse reduction (issue 8,
docs/sparse.md) at sizes from 1,000 to 200,000 states.

Model (SI units)
----------------
Beam of length L [m], bending stiffness EI [N m^2], mass per length rho_a [kg/m], clamped at
x = 0, free at x = L, split into `elements` equal Hermite-cubic elements (2 DOF per node:
deflection w [m] and rotation theta [rad], stored as le * theta [m]); node 0 is clamped, so q has 2 * elements DOF.
Consistent mass matrix M and stiffness matrix K, Rayleigh damping Cd = a M + b K with a, b
giving the damping ratio `zeta` (2 %) at the first two natural frequencies of the continuous
beam, omega_i = (beta_i L)^2 sqrt(EI / (rho_a L^4)), beta_1 L = 1.8751, beta_2 L = 4.6941:
    a = 2 zeta w1 w2 / (w1 + w2),   b = 2 zeta / (w1 + w2).
Input u: a tip force of (3 EI / L^3) u newtons, so that the static tip deflection per unit
input is exactly 1 (Hermite cubics reproduce a tip-loaded cantilever exactly). Output y: the
tip deflection w(L) [m].

First-order form, state x = [q; v] (4 * elements states):
    Ec x' = Ac x + Bc u,  Ec = [I 0; 0 M],  Ac = [0 I; -K -Cd],  Bc = [0; f],  y = [c 0] x.
Discretised with the backward (implicit) Euler step h = 1 / fs:
    E x(k+1) = A x(k) + B u(k),  E = Ec - h Ac,  A = Ec,  B = h Bc,  C = [c 0],  D = 0,
so E and A stay sparse (no inverse is formed) and the stiff high-frequency modes of the fine
mesh (|h s| >> 1) go to z = 1 / (1 - h s) ~ 0. The bilinear (Tustin) map would keep the model
just as sparse but sends those stiff modes to z ~ -1, onto the unit circle, which makes the
Gramians ill-conditioned and the reduction needlessly hard; backward Euler damps them instead.
It preserves the DC gain exactly (G(1) = -C Ac^{-1} Bc = 1).

Strips (--strips S > 1): the bimorph is a plate, 3.5 mm wide; a single beam refined to 10^5
elements is not a better model of it, and in double precision it is a worse one (its stiffness
matrix has a condition number ~ elements^4, 6e14 at 5,000 elements, and even its own static
response then loses three digits). With --strips S the actuator is a grillage: S parallel
strips of `elements` elements each (states = 4 S elements), strip j with bending stiffness
EI (1 + taper (j / (S - 1) - 1/2)) / S (the laminate tapers across the width, taper 0.4) and mass
rho_a / S, neighbouring strips joined at every node by a transverse shear spring k_c on the
deflection DOF (k_c = 40 (3 EI / L^3) / (S elements): stiff enough that the strips move
nearly together, soft enough that the twisting modes stay near the bending ones). The tip force
is shared equally by the strips and the output is the mean tip deflection (a displacement
sensor's spot across the width). The mesh along each strip stays coarse, so the model stays
well conditioned at any size; the static gain is close to, not exactly, 1 (the taper).

Outputs: PREFIX_E.mtx, PREFIX_A.mtx, PREFIX_B.mtx, PREFIX_C.mtx (Matrix Market, coordinate real
general, 1-based, values with repr() for an exact round trip) and PREFIX_info.json (the
parameters, the first natural frequencies, fs). Python 3 standard library only; deterministic.

Usage
-----
    python3 scripts/gen_beam.py PREFIX [--states N | --elements N] [--strips S] [--fs HZ]
                                       [--zeta Z]

    --states N    number of states, rounded to a multiple of 4 (at least 4); default 20000
    --elements N  number of beam elements per strip (states = 4 S N); overrides --states
    --strips S    parallel strips (default 1: one beam); with --states, elements per strip =
                  round(N / (4 S))
    --fs HZ       sample rate (default 10000)
    --zeta Z      Rayleigh damping ratio at the first two modes (default 0.02)
    --f1 HZ       first natural frequency of the continuous beam (default 120)
"""

import argparse
import json
import math
import sys

BETA_L = (1.8751040687, 4.6940911330, 7.8547574382)  # clamped-free: cos(bL) cosh(bL) = -1


def element_matrices(le, ei, rho_a):
    """Hermite cubic beam element: stiffness and consistent mass (DOF w1, t1, w2, t2)."""
    k = ei / le ** 3
    ke = [[12 * k, 6 * le * k, -12 * k, 6 * le * k],
          [6 * le * k, 4 * le * le * k, -6 * le * k, 2 * le * le * k],
          [-12 * k, -6 * le * k, 12 * k, -6 * le * k],
          [6 * le * k, 2 * le * le * k, -6 * le * k, 4 * le * le * k]]
    m = rho_a * le / 420.0
    me = [[156 * m, 22 * le * m, 54 * m, -13 * le * m],
          [22 * le * m, 4 * le * le * m, 13 * le * m, -3 * le * le * m],
          [54 * m, 13 * le * m, 156 * m, -22 * le * m],
          [-13 * le * m, -3 * le * le * m, -22 * le * m, 4 * le * le * m]]
    # Rotation DOF in length units (le * theta): every entry of a matrix then has the same
    # physical scale (K ~ EI / le^3, M ~ rho_a le), which keeps the pencil far better
    # conditioned on fine meshes (the raw rotation columns are smaller by le^2).
    sc = [1.0, 1.0 / le, 1.0, 1.0 / le]
    ke = [[ke[a][b] * sc[a] * sc[b] for b in range(4)] for a in range(4)]
    me = [[me[a][b] * sc[a] * sc[b] for b in range(4)] for a in range(4)]
    return ke, me


def assemble(elements, ke, me):
    """Global K and M (clamped node 0 removed) as dicts {(row, col): value}, 0-based DOF."""
    kg, mg = {}, {}
    for e in range(elements):
        # Element e joins nodes e and e+1; node j >= 1 has DOF 2(j-1), 2(j-1)+1.
        dofs = [2 * (e - 1), 2 * (e - 1) + 1, 2 * e, 2 * e + 1]
        for a in range(4):
            ra = dofs[a]
            if ra < 0:
                continue
            for b in range(4):
                cb = dofs[b]
                if cb < 0:
                    continue
                key = (ra, cb)
                kg[key] = kg.get(key, 0.0) + ke[a][b]
                mg[key] = mg.get(key, 0.0) + me[a][b]
    return kg, mg


def write_mtx(path, rows, cols, entries, comment):
    """entries: list of (row0, col0, value) (0-based); written 1-based."""
    out = ["%%MatrixMarket matrix coordinate real general\n",
           "% " + comment + "\n",
           "%d %d %d\n" % (rows, cols, len(entries))]
    out.extend("%d %d %r\n" % (i + 1, j + 1, v) for i, j, v in entries)
    with open(path, "w") as f:
        f.write("".join(out))


def add_coupling(kg, strips, n_dof_strip, k_c):
    """Transverse springs k_c between the deflection DOF of neighbouring strips, every node."""
    for s in range(strips - 1):
        for d in range(0, n_dof_strip, 2):
            a, b = s * n_dof_strip + d, (s + 1) * n_dof_strip + d
            for key, v in (((a, a), k_c), ((b, b), k_c), ((a, b), -k_c), ((b, a), -k_c)):
                kg[key] = kg.get(key, 0.0) + v


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("prefix")
    p.add_argument("--states", type=int, default=20000)
    p.add_argument("--elements", type=int, default=0)
    p.add_argument("--fs", type=float, default=10000.0)
    p.add_argument("--zeta", type=float, default=0.02)
    p.add_argument("--f1", type=float, default=120.0)
    p.add_argument("--strips", type=int, default=1)
    args = p.parse_args(argv)
    if args.strips < 1:
        p.error("--strips must be 1 or more")
    strips = args.strips
    elements = (args.elements if args.elements > 0
                else max(1, int(round(args.states / (4.0 * strips)))))
    if not (args.fs > 0 and args.zeta > 0 and args.f1 > 0):
        p.error("--fs, --zeta and --f1 must be positive")
    n_dof_strip = 2 * elements
    n_dof = strips * n_dof_strip
    n = 2 * n_dof

    # Physical parameters (synthetic bimorph: 20 mm long, 3.5 mm wide, ~0.6 mm thick PZT/
    # carbon-fibre laminate). rho_a fixed, EI chosen so that the first mode is at f1.
    length = 0.020
    rho_a = 0.0255  # kg/m (7,300 kg/m^3 x 3.5 mm x 1 mm, rounded)
    w1 = 2 * math.pi * args.f1
    ei = rho_a * length ** 4 * (w1 / BETA_L[0] ** 2) ** 2
    omegas = [(bl ** 2) * math.sqrt(ei / (rho_a * length ** 4)) for bl in BETA_L]
    w2 = omegas[1]
    ray_a = 2 * args.zeta * w1 * w2 / (w1 + w2)
    ray_b = 2 * args.zeta / (w1 + w2)
    force_scale = 3 * ei / length ** 3  # static tip deflection per unit input = 1
    h = 1.0 / args.fs

    kg, mg = {}, {}
    taper = 0.4 if strips > 1 else 0.0
    for j in range(strips):
        frac = j / (strips - 1) - 0.5 if strips > 1 else 0.0
        ke, me = element_matrices(length / elements, ei * (1 + taper * frac) / strips,
                                  rho_a / strips)
        kj, mj = assemble(elements, ke, me)
        off = j * n_dof_strip
        for (r, c), v in kj.items():
            kg[(off + r, off + c)] = v
        for (r, c), v in mj.items():
            mg[(off + r, off + c)] = v
    k_c = 40.0 * force_scale / (strips * elements)
    if strips > 1:
        add_coupling(kg, strips, n_dof_strip, k_c)
    keys = sorted(kg, key=lambda rc: (rc[1], rc[0]))
    # Deflection DOF of the last node of each strip.
    tips = [j * n_dof_strip + n_dof_strip - 2 for j in range(strips)]

    # E = [I, -h I; h K, M + h Cd],  A = [I 0; 0 M]  (blocks of size n_dof).
    e_entries = []
    a_entries = []
    for i in range(n_dof):
        e_entries.append((i, i, 1.0))
        a_entries.append((i, i, 1.0))
    for i in range(n_dof):
        e_entries.append((i, n_dof + i, -h))
    for (r, c) in keys:
        e_entries.append((n_dof + r, c, h * kg[(r, c)]))
    for (r, c) in keys:
        m = mg.get((r, c), 0.0)
        e_entries.append((n_dof + r, n_dof + c, m + h * (ray_a * m + ray_b * kg[(r, c)])))
        if m != 0.0:
            a_entries.append((n_dof + r, n_dof + c, m))
    pre = args.prefix
    note = ("SYNTHETIC clamped-free beam, %d strip(s) of %d elements, %d states, fs %r Hz "
            "(scripts/gen_beam.py)" % (strips, elements, n, args.fs))
    write_mtx(pre + "_E.mtx", n, n, e_entries, note)
    write_mtx(pre + "_A.mtx", n, n, a_entries, note)
    write_mtx(pre + "_B.mtx", n, 1, [(n_dof + t, 0, h * force_scale / strips) for t in tips],
              note)
    write_mtx(pre + "_C.mtx", 1, n, [(0, t, 1.0 / strips) for t in tips], note)
    info = {
        "synthetic": True,
        "generator": "scripts/gen_beam.py",
        "model": "clamped-free Euler-Bernoulli beam, Hermite cubic elements, consistent mass, "
                 "Rayleigh damping, backward Euler at fs; input tip force (scaled), output tip "
                 "deflection",
        "elements": elements,
        "strips": strips,
        "strip_taper": taper,
        "coupling_N_per_m": k_c if strips > 1 else None,
        "states": n,
        "sample_rate_hz": args.fs,
        "length_m": length,
        "EI_N_m2": ei,
        "rho_a_kg_per_m": rho_a,
        "zeta": args.zeta,
        "rayleigh_a_per_s": ray_a,
        "rayleigh_b_s": ray_b,
        "tip_force_per_unit_input_N": force_scale,
        "natural_frequencies_hz_continuous_beam": [w / (2 * math.pi) for w in omegas],
        "static_tip_deflection_per_unit_input": 1.0 if strips == 1 else "about 1 (taper)",
    }
    with open(pre + "_info.json", "w") as f:
        json.dump(info, f, indent=2)
        f.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
