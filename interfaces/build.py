# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Build the ROS 2 interface subsets in ``interfaces/`` into this Python's prefix, where the real ones are missing.

``ssm_bridge`` speaks ``control_msgs/msg/SpeedScalingFactor`` (the stock joint_trajectory_controller's speed
scaling input) and ``ur_msgs/srv/SetSpeedSliderFraction`` (the UR driver's speed slider). Neither package is on
the package index. On a full ROS install they come from the distribution, and this script does nothing for them
(a package that imports and has the type is left alone: nothing is shadowed; colcon skips ``interfaces/``, whose
packages carry a COLCON_IGNORE). In a pip-only venv (ROS 2 from PyPI's ``ros-jazzy-*`` wheels), each missing
package is generated from its definition here (the upstream text, so the same RIHS01 type hash on the wire) by
the wheels' own rosidl generators, with plain CMake:

    cmake -S interfaces/<pkg> -B <build>/<pkg> -DCMAKE_PREFIX_PATH=<prefix> -DPython3_EXECUTABLE=<python>
          -DCMAKE_INSTALL_PREFIX=<prefix>;  cmake --build;  cmake --install

The one gotcha: the wheels' ``share/*/cmake/export_*__rosidl_generator_pyExport.cmake`` hard-code the wheel
builder's Python and numpy include directories (``/opt/python/cp311-cp311/...``), and CMake stops at generate
time on a missing include directory. They are rewritten first (:func:`fix_exported_includes`) to this
Python's and numpy's own (idempotent: a file that names them already is left as it is).

    python interfaces/build.py [--prefix PREFIX] [--build-dir DIR] [--force] [--check]

``--check`` only says which packages would be built. Exit status 0 when every package imports afterwards.
Needs ``cmake`` and a C/C++ compiler, and these wheels (requirements-interfaces.txt): ros-jazzy-ament-cmake,
-ament-cmake-python, -ament-cmake-ros, -ament-package, -ament-cmake-include-directories,
-rosidl-default-generators, -rosidl-default-runtime, -rosidl-core-generators, -python-cmake-module,
-ament-cmake-gmock, -ament-cmake-gtest, -ament-cmake-pytest and catkin-pkg.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import sysconfig
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
#: package -> (its interface module, the type the bridge needs)
PACKAGES: dict[str, tuple[str, str]] = {
    "control_msgs": ("control_msgs.msg", "SpeedScalingFactor"),
    "ur_msgs": ("ur_msgs.srv", "SetSpeedSliderFraction"),
}
#: the wheel builder's include directories that the wheels' exported CMake files name
_BUILDER_INCLUDE = re.compile(r"/opt/python/cp\d+-cp\d+/include/python[0-9.]+")
_BUILDER_NUMPY = re.compile(r"/opt/python/cp\d+-cp\d+/lib/python[0-9.]+/site-packages/numpy/(?:_core|core)/include")


def has_type(package: str) -> bool:
    """Whether ``package``'s interface module imports in a fresh interpreter and holds the type the bridge needs
    (a fresh one: this process may have imported an earlier state)."""
    module, name = PACKAGES[package]
    code = f"import importlib, sys; sys.exit(0 if hasattr(importlib.import_module({module!r}), {name!r}) else 1)"
    return subprocess.run([sys.executable, "-c", code], capture_output=True).returncode == 0


def fix_exported_includes(prefix: Path) -> list[Path]:
    """Rewrite the wheel builder's Python and numpy include directories in ``prefix``'s exported rosidl
    Python CMake files to this interpreter's; returns the files changed."""
    import numpy

    py_inc = sysconfig.get_paths()["include"]
    np_inc = numpy.get_include()
    changed = []
    for f in sorted(prefix.glob("share/*/cmake/export_*__rosidl_generator_pyExport.cmake")):
        text = f.read_text()
        new = _BUILDER_NUMPY.sub(np_inc, _BUILDER_INCLUDE.sub(py_inc, text))
        if new != text:
            f.write_text(new)
            changed.append(f)
    return changed


def build(package: str, prefix: Path, build_dir: Path) -> None:
    """Configure, build and install one interface package into ``prefix`` (CalledProcessError on failure, with
    CMake's output on stderr)."""
    src, out = HERE / package, build_dir / package
    env = dict(os.environ, AMENT_PREFIX_PATH=str(prefix), CMAKE_PREFIX_PATH=str(prefix))
    cmds = [
        [
            "cmake", "-S", str(src), "-B", str(out), f"-DCMAKE_PREFIX_PATH={prefix}",
            f"-DCMAKE_INSTALL_PREFIX={prefix}", f"-DPython3_EXECUTABLE={sys.executable}",
            "-DBUILD_TESTING=OFF", "-DCMAKE_BUILD_TYPE=Release",
        ],
        ["cmake", "--build", str(out), "--parallel", str(os.cpu_count() or 2)],
        ["cmake", "--install", str(out)],
    ]  # fmt: skip
    for cmd in cmds:
        r = subprocess.run(cmd, env=env, capture_output=True, text=True)
        if r.returncode != 0:
            sys.stderr.write(r.stdout[-4000:] + r.stderr[-4000:])
            raise subprocess.CalledProcessError(r.returncode, cmd)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--prefix", default=sys.prefix, help="where the ROS wheels are and the packages go (the venv)")
    ap.add_argument("--build-dir", default=None, help="CMake's build trees (default: PREFIX/build-interfaces)")
    ap.add_argument("--force", action="store_true", help="build even where the package imports already")
    ap.add_argument("--check", action="store_true", help="only say which packages are missing")
    args = ap.parse_args(argv)
    prefix = Path(args.prefix).resolve()
    build_dir = Path(args.build_dir) if args.build_dir else prefix / "build-interfaces"
    todo = [p for p in PACKAGES if args.force or not has_type(p)]
    for p in PACKAGES:
        print(f"{p}: {'to build' if p in todo else 'present (not built: the installed one is used)'}")
    if args.check or not todo:
        return 0
    t0 = time.monotonic()
    fixed = fix_exported_includes(prefix)
    if fixed:
        print(f"rewrote the wheel builder's include directories in {len(fixed)} exported CMake files")
    for p in todo:
        t = time.monotonic()
        build(p, prefix, build_dir)
        print(f"{p}: built and installed into {prefix} in {time.monotonic() - t:.1f} s")
    missing = [p for p in todo if not has_type(p)]
    if missing:
        print(f"built, but still not importable: {', '.join(missing)}", file=sys.stderr)
        return 1
    print(f"interfaces ready in {time.monotonic() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
