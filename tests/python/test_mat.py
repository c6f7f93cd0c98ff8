"""MAT files written by the flapkit program, read back with scipy.io.loadmat (independent of the
matio library flapkit writes them with): `load model.mat; sys = ss(A, B, C, D, Ts)` needs A, B,
C, D and Ts of the right shapes and values (issue 19, docs/cli.md "MAT files")."""
import json
import subprocess

import numpy as np
import scipy.io

import flapkit


def run(binary, *args):
    r = subprocess.run([binary, *map(str, args)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return r


def test_identify_writes_the_model_as_mat(root, tmp_path, flapkit_binary):
    rec = root / "tests/data/mat/record_v5.mat"
    run(flapkit_binary, "identify", rec, "--order", 4, "-o", tmp_path / "m.mat")
    run(flapkit_binary, "identify", rec, "--order", 4, "-o", tmp_path / "m.json")
    ref = flapkit.StateSpace.load(str(tmp_path / "m.json"))
    m = scipy.io.loadmat(tmp_path / "m.mat", squeeze_me=False)
    assert m["A"].shape == (4, 4) and m["B"].shape == (4, 1) and m["C"].shape == (1, 4)
    assert m["D"].shape == (1, 1) and m["Ts"].shape == (1, 1)
    np.testing.assert_array_equal(m["A"], ref.A)
    np.testing.assert_array_equal(m["B"], ref.B)
    np.testing.assert_array_equal(m["C"], ref.C)
    assert m["D"][0, 0] == ref.D and m["Ts"][0, 0] == 1 / 10000
    prov = m["provenance"][0, 0]
    assert str(prov["method"][0]) == "cva"
    assert prov["order"][0, 0] == 4.0
    assert str(prov["source"][0]).endswith("record_v5.mat")
    assert prov["fit_percent"][0, 0] == ref.provenance["fit_percent"]


def test_reduce_and_analyze_write_mat(root, tmp_path, flapkit_binary):
    plant = root / "data/reference/appendix_plant_4th_order.json"
    run(flapkit_binary, "reduce", plant, "--order", 2, "-o", tmp_path / "r.mat")
    run(flapkit_binary, "reduce", plant, "--order", 2, "-o", tmp_path / "r.json")
    r = scipy.io.loadmat(tmp_path / "r.mat")
    np.testing.assert_array_equal(r["A"], flapkit.StateSpace.load(str(tmp_path / "r.json")).A)
    run(flapkit_binary, "analyze", "--plant", plant, "--afc", root / "data/afc/case2_afc.json",
        "--loop-out", tmp_path / "loop.mat")
    run(flapkit_binary, "analyze", "--plant", plant, "--afc", root / "data/afc/case2_afc.json",
        "--loop-out", tmp_path / "loop.json")
    loop = scipy.io.loadmat(tmp_path / "loop.mat")
    ref = json.load(open(tmp_path / "loop.json"))
    np.testing.assert_array_equal(loop["A"], np.array(ref["A"]))
    assert str(loop["provenance"][0, 0]["afc"][0]).endswith("case2_afc.json")
