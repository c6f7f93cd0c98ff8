#!/usr/bin/python3
"""Writes the MAT-file fixtures of tests/data/mat/ (issue 19; tests/apps/mat_cli_test.cc,
tests/python/test_mat.py), independently of matio, which flapkit reads them with:
  - v5 files with scipy.io.savemat (Debian python3-scipy);
  - the v7.3 file with h5py (Debian python3-h5py): MATLAB's v7.3 format is HDF5 with a 512-byte
    user block that starts with the 116-byte text header, version 0x0200 and the endian mark
    "IM" at bytes 124-127 (as MATLAB writes it), each variable a dataset with the attribute
    MATLAB_class, stored transposed (HDF5 is row-major, MATLAB column-major). scipy cannot write
    v7.3.
The record: 1,000 samples at 10 kHz of the seed paper's Appendix plant
(data/reference/appendix_plant_4th_order.json) driven by white noise (seed 19), simulated with
scipy.signal.dlsim; record.csv holds the same numbers (repr round trip), so that identify must
give the same model from the CSV and from each MAT file.
Run: /usr/bin/python3 scripts/gen_mat_fixtures.py   (rewrites tests/data/mat/)
"""
import json
import pathlib

import h5py
import numpy as np
import scipy.io
import scipy.signal

ROOT = pathlib.Path(__file__).resolve().parents[1]
OUT = ROOT / "tests" / "data" / "mat"
FS = 10000.0
N = 1000


def record():
    p = json.loads((ROOT / "data/reference/appendix_plant_4th_order.json").read_text())
    sys = scipy.signal.StateSpace(np.array(p["A"]), np.array(p["B"]), np.array(p["C"]),
                                  np.array(p["D"]), dt=1 / FS)
    u = np.random.default_rng(19).standard_normal(N)
    _, y, _ = scipy.signal.dlsim(sys, u)
    t = np.arange(N) / FS
    return t, u, y.ravel()


def write_v73(path, variables):
    with h5py.File(path, "w", userblock_size=512) as f:
        for name, value in variables.items():
            a = np.atleast_2d(np.asarray(value, dtype=float))  # MATLAB: 1 x N or N x 1
            d = f.create_dataset(name, data=a.T)  # HDF5 holds the transpose
            # As MATLAB writes it: a fixed-length, NUL-terminated ASCII string of 6 characters,
            # written with that type in memory too (no conversion: converting from numpy's
            # NUL-padded "S6" would keep 5 characters, "doubl", which matio cannot read).
            tid = h5py.h5t.C_S1.copy()
            tid.set_size(6)
            tid.set_strpad(h5py.h5t.STR_NULLTERM)
            attr = h5py.h5a.create(d.id, b"MATLAB_class", tid, h5py.h5s.create(h5py.h5s.SCALAR))
            attr.write(np.array(b"double", dtype="S6"), mtype=tid)
    header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: fixture, HDF5 schema 1.00 ."
    block = header.ljust(116, b" ") + b"\0" * 8 + b"\x00\x02" + b"IM"
    with open(path, "r+b") as f:
        f.write(block.ljust(512, b"\0"))


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    t, u, y = record()
    with open(OUT / "record.csv", "w") as f:
        f.write("# tests/data/mat fixture (scripts/gen_mat_fixtures.py): SYNTHETIC, the Appendix "
                "plant driven by white noise\nt,u,y\n")
        for k in range(N):
            f.write(f"{t[k]!r},{u[k]!r},{y[k]!r}\n")
    # u a column, y a row (both are vectors), t a column; v5 (scipy's default format).
    scipy.io.savemat(OUT / "record_v5.mat", {"u": u.reshape(-1, 1), "y": y.reshape(1, -1),
                                             "t": t.reshape(-1, 1)})
    # Other names and no time vector: --input-var volts --output-var tip --fs 10000.
    scipy.io.savemat(OUT / "record_names_v5.mat", {"volts": u, "tip": y}, oned_as="column")
    write_v73(OUT / "record_v73.mat", {"u": u.reshape(-1, 1), "y": y.reshape(-1, 1),
                                       "t": t.reshape(-1, 1)})
    # Bad files, one problem each.
    scipy.io.savemat(OUT / "bad_complex.mat", {"u": u[:50] + 1j, "y": y[:50], "t": t[:50]})
    scipy.io.savemat(OUT / "bad_char.mat", {"u": "not samples", "y": y[:50], "t": t[:50]})
    scipy.io.savemat(OUT / "bad_matrix.mat", {"u": u[:100].reshape(2, 50), "y": y[:50],
                                              "t": t[:50]})
    scipy.io.savemat(OUT / "bad_int.mat", {"u": np.arange(50, dtype=np.int16), "y": y[:50],
                                           "t": t[:50]})
    scipy.io.savemat(OUT / "bad_lengths.mat", {"u": u[:50], "y": y[:49], "t": t[:50]})
    scipy.io.savemat(OUT / "bad_time.mat", {"u": u[:50], "y": y[:50],
                                            "t": np.concatenate([t[:25], t[25:50] + 0.5e-4])})
    scipy.io.savemat(OUT / "bad_nan.mat", {"u": np.where(np.arange(50) == 7, np.nan, u[:50]),
                                           "y": y[:50], "t": t[:50]})
    whole = (OUT / "record_v5.mat").read_bytes()
    (OUT / "bad_truncated.mat").write_bytes(whole[: len(whole) // 2])
    (OUT / "bad_not_mat.mat").write_text("t,u,y\n0,1,2\n")


if __name__ == "__main__":
    main()
