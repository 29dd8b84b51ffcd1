# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""SMPL loading through smplx, on a small SMPL-format file the test writes (no licensed data here)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from rgbd_human_ssm.core.smpl_body import SMPLBody, SMPLFileError

pytestmark = pytest.mark.unit

PARENTS = np.r_[-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21]


def _smpl_arrays(seed: int = 0) -> dict[str, np.ndarray]:
    """Arrays of SMPL's layout (6890 vertices, 24 joints, 10 shape and 207 pose blend shapes), random values."""
    rng = np.random.default_rng(seed)
    V, J = 6890, 24
    jr = rng.random((J, V))
    w = rng.random((V, J))
    return {
        "v_template": rng.normal(0, 0.3, (V, 3)),
        "shapedirs": rng.normal(0, 0.01, (V, 3, 10)),
        "posedirs": np.zeros((V, 3, 207)),
        "J_regressor": jr / jr.sum(1, keepdims=True),
        "weights": w / w.sum(1, keepdims=True),
        "kintree_table": np.vstack([PARENTS, np.arange(J)]).astype(np.int64),
        "f": rng.integers(0, V, (100, 3)),
    }


@pytest.fixture(scope="module")
def npz_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("smpl") / "SMPL_NEUTRAL.npz"
    np.savez_compressed(path, **_smpl_arrays())
    return path


def test_loads_npz_and_poses(npz_file):
    body = SMPLBody(npz_file)
    d = _smpl_arrays()
    rest = body.forward()
    assert rest["vertices"].shape == (6890, 3)
    assert np.allclose(rest["vertices"], d["v_template"], atol=1e-5)  # zero shape and pose: the template
    betas = np.zeros(10)
    betas[0] = 1.0
    shaped = body.forward(betas=betas)
    assert np.allclose(shaped["vertices"], d["v_template"] + d["shapedirs"][:, :, 0], atol=1e-5)
    # a global rotation of 90 deg about y turns the whole body about the root joint
    moved = body.forward(global_orient=[0.0, np.pi / 2, 0.0], transl=[1.0, 0.0, 0.0])
    root = rest["joints"][0]
    R = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    expected = (rest["vertices"] - root) @ R.T + root + [1.0, 0.0, 0.0]
    assert np.allclose(moved["vertices"], expected, atol=1e-4)


def test_pickle_refused_without_opt_in(tmp_path):
    path = tmp_path / "SMPL_NEUTRAL.pkl"
    with path.open("wb") as fh:
        pickle.dump(_smpl_arrays(), fh)
    with pytest.raises(SMPLFileError, match="refusing to unpickle"):
        SMPLBody(path)
    assert SMPLBody(path, allow_pickle=True).forward()["vertices"].shape == (6890, 3)


def test_bad_files(tmp_path):
    with pytest.raises(SMPLFileError, match="no such"):
        SMPLBody(tmp_path / "missing.npz")
    bad = tmp_path / "bad.npz"
    arrays = _smpl_arrays()
    del arrays["weights"]
    np.savez(bad, **arrays)
    with pytest.raises(SMPLFileError, match="missing arrays"):
        SMPLBody(bad)
    obj = tmp_path / "obj.npz"
    np.savez(obj, v_template=np.array([{"a": 1}], dtype=object))
    with pytest.raises(SMPLFileError, match="not a readable"):
        SMPLBody(obj)
