# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""`pip install` of the package into a fresh venv gives nodes that run: setup.py's install_requires is enough.

The wheel is built from a copy of the source tree and installed into a new venv with pip's ``--no-index``, from
the wheelhouse that ``make setup`` fills with requirements.txt's wheels (``.venv/wheelhouse``) and the machine's
own ``find-links``: no network, and only the releases requirements.txt pins. From that venv: every module
imports, ``rgbd-ssm describe`` and ``robot_twin`` run on the URDF the wheel installed (the node comes up and
stops cleanly on SIGINT), and ``mesh_recovery`` names the mediapipe it lacks, then, after ``pip install
--no-deps mediapipe==0.10.14`` (as the README says), comes up on DDS.

Slow (``-m "not slow"`` leaves it out): about 1.5 minutes here, 35 s of it pip unpacking torch and the ROS wheels.
The phases' times are printed (``-rP`` shows them).
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import threading
import time
import zipfile
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from conftest import REPO, spin_until

pytestmark = [pytest.mark.graph, pytest.mark.slow, pytest.mark.timeout(900)]

WHEELHOUSE = Path(sys.prefix) / "wheelhouse"  # `make setup`: .venv/wheelhouse
PIP_QUIET = ["--disable-pip-version-check", "-q"]


@dataclass
class FreshVenv:
    root: Path
    env: dict[str, str]
    times: dict[str, float] = field(default_factory=dict)
    wheel: Path | None = None

    @property
    def bin(self) -> Path:
        return self.root / "bin"

    @property
    def share(self) -> Path:
        return self.root / "share" / "rgbd_human_ssm"

    def pip_install(self, *args: str) -> None:
        # --no-compile: byte-compiling every module of torch and the ROS wheels took half of the install (74 s
        # against 35 s here); the modules the test imports are compiled when imported
        cmd = [str(self.bin / "python"), "-m", "pip", "install", *PIP_QUIET, "--no-index", "--no-compile", *args]
        _run(cmd, self.env, 600)


def _run(cmd: list[str], env: dict[str, str] | None = None, timeout: float = 120, **kw) -> str:
    res = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout, **kw)
    assert res.returncode == 0, f"{' '.join(cmd)} exited {res.returncode}:\n{res.stdout}\n{res.stderr}"
    return res.stdout


def _timed(times: dict[str, float], name: str, fn, *args, **kw):
    t0 = time.monotonic()
    out = fn(*args, **kw)
    times[name] = time.monotonic() - t0
    return out


class OutputWatch:
    """Reads a process's stderr line by line on a thread; ``wait_for(text)`` returns when a line holds it, or
    False when the process ends or the timeout passes first."""

    def __init__(self, proc: subprocess.Popen) -> None:
        self.proc = proc
        self.lines: list[str] = []
        self._cond = threading.Condition()
        self._done = False
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self) -> None:
        assert self.proc.stderr is not None
        for line in self.proc.stderr:
            with self._cond:
                self.lines.append(line)
                self._cond.notify_all()
        with self._cond:
            self._done = True
            self._cond.notify_all()

    def wait_for(self, text: str, timeout: float) -> bool:
        def seen() -> bool:
            return any(text in line for line in self.lines)

        with self._cond:
            self._cond.wait_for(lambda: self._done or seen(), timeout)
            return seen()

    def wait_exit(self, timeout: float) -> bool:
        """True when the process ended (its stderr read to the end) within ``timeout``."""
        with self._cond:
            return self._cond.wait_for(lambda: self._done, timeout) and self.proc.wait(timeout=5) is not None

    def stop(self, timeout: float = 15.0) -> tuple[int, str]:
        """SIGINT, then the exit code and everything the process wrote to stderr."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            pytest.fail(f"{self.proc.args[0]} did not exit within {timeout} s of SIGINT:\n{self.text}")
        self._thread.join(timeout=5)
        return self.proc.returncode, self.text

    @property
    def text(self) -> str:
        with self._cond:
            return "".join(self.lines)


def _start(venv: FreshVenv, script: str, *ros_args: str, cwd: Path) -> OutputWatch:
    proc = subprocess.Popen(
        [str(venv.bin / script), "--ros-args", *ros_args],
        cwd=cwd,
        env=venv.env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    return OutputWatch(proc)


@pytest.fixture(scope="module")
def venv(tmp_path_factory) -> Iterator[FreshVenv]:
    if not (WHEELHOUSE.is_dir() and any(WHEELHOUSE.glob("torch-*.whl"))):
        pytest.fail(f"no wheelhouse at {WHEELHOUSE}: `make setup` fills it with requirements.txt's wheels")
    tmp = tmp_path_factory.mktemp("install")
    times: dict[str, float] = {}
    t_all = time.monotonic()
    # a copy of the source tree (as a clean clone has it), built into a wheel with this venv's setuptools
    src = tmp / "src"
    ignore = shutil.ignore_patterns(".venv", ".git", "build", "install", "log", "out", "__pycache__", "*.egg-info")
    shutil.copytree(REPO, src, ignore=ignore)
    dist = tmp / "dist"
    wheel_cmd = [sys.executable, "-m", "pip", "wheel", *PIP_QUIET, "--no-index", "--no-deps", "--no-build-isolation"]
    _timed(times, "build the wheel", _run, [*wheel_cmd, "-w", str(dist), str(src)], None, 300)
    (wheel,) = dist.glob("rgbd_human_ssm-*.whl")
    root = tmp / "venv"
    _timed(times, "create the venv", _run, [sys.executable, "-m", "venv", str(root)], None, 120)
    # the nodes' environment: nothing of this venv (no PYTHONPATH, no ament index: the share folder is found
    # beside the fresh venv's sys.prefix); the DDS settings of conftest (loopback, a domain of this test
    # process), with the Fast DDS profile the wheel installed
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    env.pop("AMENT_PREFIX_PATH", None)
    env["PATH"] = f"{root / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    fresh = FreshVenv(root, env, times, wheel)
    _timed(times, "pip install the wheel", fresh.pip_install, "--find-links", str(WHEELHOUSE), str(wheel))
    env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(fresh.share / "config" / "fastdds.xml")
    times["total (fixture)"] = time.monotonic() - t_all
    yield fresh
    print("fresh-venv install, s: " + ", ".join(f"{k} {v:.1f}" for k, v in times.items()))
    shutil.rmtree(tmp, ignore_errors=True)  # 3 GB; pytest would keep the last three runs' temporary folders


def test_installed_package_is_the_wheel_and_every_module_imports(venv, tmp_path):
    code = (
        "import importlib, importlib.util, pkgutil\n"
        "import anny, fcl, pytorch_kinematics, rclpy, torch\n"  # imported inside functions by the package
        "import rgbd_human_ssm\n"
        "mods = [m.name for m in pkgutil.walk_packages(rgbd_human_ssm.__path__, 'rgbd_human_ssm.')]\n"
        "for name in mods:\n"
        "    importlib.import_module(name)\n"
        "assert importlib.util.find_spec('ssm_testkit') is None  # the test and benchmark support: not shipped\n"
        "print(rgbd_human_ssm.__file__, rgbd_human_ssm.share_dir(), len(mods), torch.__version__)\n"
    )
    out = _timed(
        venv.times, "import every module", _run, [str(venv.bin / "python"), "-c", code], venv.env, 300, cwd=tmp_path
    )
    module_file, share, n_modules, torch_version = out.split()
    assert Path(module_file).is_relative_to(venv.root), module_file  # not the source tree, not .venv's
    assert Path(share) == venv.share
    assert int(n_modules) > 40
    assert torch_version.startswith("2.13.0")  # the wheelhouse's torch, not a CUDA build
    assert venv.wheel is not None
    with zipfile.ZipFile(venv.wheel) as whl:  # the product only: rgbd_human_ssm (with simulation/), its data
        tops = {n.split("/")[0] for n in whl.namelist()}
        assert "rgbd_human_ssm/simulation/synth.py" in whl.namelist()
    assert not tops & {"ssm_testkit", "test", "benchmarks"}, sorted(tops)
    for rel in ("package.xml", "urdf/ur5e.urdf", "config/robot_twin.yaml", "launch/ssm.launch.py"):
        assert (venv.share / rel).is_file(), rel
    assert (venv.root / "share" / "ament_index" / "resource_index" / "packages" / "rgbd_human_ssm").is_file()


def test_describe_and_robot_twin_run_from_the_fresh_venv(venv, tmp_path):
    out = _run([str(venv.bin / "rgbd-ssm"), "describe"], venv.env, 120, cwd=tmp_path)
    urdf = venv.share / "urdf" / "ur5e.urdf"
    assert str(urdf) in out and "shoulder_pan_joint" in out, out

    t0 = time.monotonic()
    twin = _start(
        venv,
        "robot_twin",
        "-p",
        "urdf_path:=package://rgbd_human_ssm/urdf/ur5e.urdf",
        "-p",
        "marker_rate:=0.0",
        cwd=tmp_path,
    )
    try:
        up = twin.wait_for("robot 'ur5e' from", timeout=120)
        venv.times["robot_twin up"] = time.monotonic() - t0
    finally:
        code, err = twin.stop()
    assert up, f"robot_twin never reported its robot:\n{err}"
    assert f"from {urdf}" in err, err  # the URDF that the wheel installed into the venv's share folder
    assert code == 0, err


def test_mesh_recovery_names_mediapipe_then_runs_once_it_is_installed(venv, tmp_path, rclpy_context):
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor

    # skeleton mode: no body model (its cache is the set-up's job); the pose network is what needs mediapipe
    args = ("-p", "mode:=skeleton", "-r", "__node:=install_test_mesh_recovery")
    missing = _start(venv, "mesh_recovery", *args, cwd=tmp_path)
    ended = missing.wait_exit(timeout=120)
    code, err = missing.stop()
    assert ended, f"mesh_recovery without mediapipe kept running:\n{err}"
    assert code == 1 and "pip install --no-deps mediapipe==0.10.14" in err, f"exit {code}:\n{err}"
    assert len([ln for ln in err.splitlines() if "error" in ln.lower()]) == 1 and "Traceback" not in err, err

    # as the README says after `pip install .`, from the same wheelhouse (mediapipe's wheel is there too)
    _timed(
        venv.times,
        "pip install mediapipe",
        venv.pip_install,
        "--find-links",
        str(WHEELHOUSE),
        "--no-deps",
        "mediapipe==0.10.14",
    )
    node = rclpy.create_node("install_test_peer", context=rclpy_context)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(node)
    seen: list[str] = []
    node.create_subscription(DiagnosticArray, "/diagnostics", lambda m: seen.extend(s.name for s in m.status), 10)
    t0 = time.monotonic()
    mesh = _start(venv, "mesh_recovery", *args, "-p", "diagnostics_period:=0.2", cwd=tmp_path)
    try:
        up = spin_until(
            ex,
            lambda: any(n.startswith("install_test_mesh_recovery:") for n in seen) or mesh.proc.poll() is not None,
            120.0,
        )
        up = up and mesh.proc.poll() is None
        venv.times["mesh_recovery up"] = time.monotonic() - t0
    finally:
        code, err = mesh.stop()
        ex.shutdown()
        node.destroy_node()
    assert up, f"mesh_recovery published no /diagnostics (exit {mesh.proc.returncode}):\n{err}"
    assert code == 0, err
