# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""No code execution from data, and data only from where it should come.

- The package source never calls ``eval``/``exec``, never unpickles (except the SMPL loader's explicit
  ``allow_pickle`` opt-in), never ``yaml.load``s without the safe loader and never runs a shell: a scan of
  the source tree (so a new call site fails here and must be argued for).
- A ``robot_description`` (which arrives over DDS) cannot read local files through XML external entities,
  and the meshes it names are read only if they are mesh files.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from rgbd_human_ssm.core.robot_model import URDFError, load_robot_model

from conftest import REPO

SOURCES = sorted(
    p
    for d in ("rgbd_human_ssm", "benchmarks", "launch")
    for p in (REPO / d).rglob("*.py")
    if "__pycache__" not in p.parts
)
# (file, call) pairs that are allowed, each with its reason
ALLOWED = {
    ("rgbd_human_ssm/core/smpl_body.py", "pickle.load"): "SMPL .pkl only with allow_pickle=True (refused otherwise)",
}


def _calls(path: Path) -> list[tuple[str, int]]:
    """Dotted names of every call in a file, with line numbers; plus ``shell=True`` keyword uses."""
    tree = ast.parse(path.read_text(), str(path))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            f, parts = node.func, []
            while isinstance(f, ast.Attribute):
                parts.append(f.attr)
                f = f.value
            if isinstance(f, ast.Name):
                parts.append(f.id)
            out.append((".".join(reversed(parts)), node.lineno))
            for kw in node.keywords:
                if kw.arg == "shell" and isinstance(kw.value, ast.Constant) and kw.value.value is True:
                    out.append(("shell=True", node.lineno))
                if kw.arg == "allow_pickle" and not (isinstance(kw.value, ast.Constant) and kw.value.value is False):
                    out.append(("allow_pickle", node.lineno))
    return out


FORBIDDEN = {
    "eval",
    "exec",
    "compile",
    "__import__",
    "pickle.load",
    "pickle.loads",
    "torch.load",
    "yaml.load",
    "yaml.unsafe_load",
    "os.system",
    "os.popen",
    "shell=True",
    "allow_pickle",
    "marshal.loads",
}


@pytest.mark.unit
def test_no_code_execution_from_data_in_the_source():
    assert len(SOURCES) > 30
    found = []
    for path in SOURCES:
        rel = path.relative_to(REPO).as_posix()
        for name, line in _calls(path):
            if name in FORBIDDEN and (rel, name) not in ALLOWED:
                found.append(f"{rel}:{line}: {name}")
    assert not found, "calls that can run code from data:\n" + "\n".join(found)


@pytest.mark.graph
def test_the_scan_finds_what_it_looks_for(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text(
        "import pickle, subprocess, numpy\n"
        "eval('1')\npickle.loads(b'')\nsubprocess.run('ls', shell=True)\nnumpy.load('x', allow_pickle=True)\n"
    )
    names = {n for n, _ in _calls(bad)}
    assert {"eval", "pickle.loads", "shell=True", "allow_pickle"} <= names


@pytest.mark.unit
def test_robot_description_cannot_read_local_files_through_entities(tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("TOPSECRET")
    xml = (
        f'<?xml version="1.0"?><!DOCTYPE robot [<!ENTITY x SYSTEM "file://{secret}">]>'
        '<robot name="r&x;"><link name="base"/></robot>'
    )
    try:
        model = load_robot_model(robot_description=xml)
    except URDFError as exc:  # refusing the document outright is as good
        assert "TOPSECRET" not in str(exc)
    else:
        assert "TOPSECRET" not in model.name and "TOPSECRET" not in model.urdf_xml


@pytest.mark.unit
@pytest.mark.parametrize(
    ("target", "message"),
    [("/etc/hostname", "not a mesh file"), ("/dev/zero", "not found")],
)
def test_meshes_named_by_a_description_must_be_mesh_files(target, message):
    if not Path(target).exists():
        pytest.skip(f"{target} does not exist here")
    xml = (
        '<robot name="r"><link name="base"><collision><geometry>'
        f'<mesh filename="file://{target}"/></geometry></collision></link></robot>'
    )
    with pytest.raises(URDFError, match=message):
        load_robot_model(robot_description=xml)
