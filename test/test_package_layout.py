# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The ament_python layout a colcon build and `ros2 run` rely on, config files that match the nodes, and the
shipped package apart from the test and benchmark code (imports checked with ``ast``)."""

from __future__ import annotations

import ast
import configparser
import re
import sys
from importlib.metadata import entry_points, packages_distributions

import pytest
import yaml
from lxml import etree
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

from rgbd_human_ssm.nodes import camera_ingest_node, mesh_recovery_node, robot_twin_node, separation_monitor_node

from conftest import REPO

pytestmark = pytest.mark.unit

NODES = {
    "robot_twin": robot_twin_node,
    "camera_ingest": camera_ingest_node,
    "mesh_recovery": mesh_recovery_node,
    "separation_monitor": separation_monitor_node,
}


def test_package_xml_format3_with_dependencies():
    root = etree.parse(str(REPO / "package.xml")).getroot()
    assert root.tag == "package" and root.get("format") == "3"
    assert root.findtext("name") == "rgbd_human_ssm"
    assert root.find("export/build_type").text == "ament_python"
    exec_deps = {e.text for e in root.findall("exec_depend")}
    for dep in (
        "rclpy",
        "sensor_msgs",
        "geometry_msgs",
        "visualization_msgs",
        "diagnostic_msgs",
        "std_msgs",
        "xacro",
        "python3-numpy",
        "python3-scipy",
        "python3-lxml",
    ):
        assert dep in exec_deps, dep
    assert {e.text for e in root.findall("test_depend")} >= {"python3-pytest"}
    assert "rviz2" in exec_deps  # launch/ssm.launch.py rviz:=true


#: The python3-* rosdep keys package.xml may use: each checked against rosdistro's rosdep/python.yaml (a key
#: that is not there makes `rosdep install` fail). A new one is checked there first, then added here.
ROSDEP_PYTHON_KEYS = {
    "python3-numpy",
    "python3-scipy",
    "python3-lxml",
    "python3-yaml",
    "python3-trimesh-pip",
    "python3-yourdfpy-pip",
    "python3-torch",
    "python3-numba",
    "python3-rosbags-pip",
    "python3-opencv",
    "python3-matplotlib",
    "python3-tqdm",
    "python3-psutil",
    "python3-pytest",
    "python3-hypothesis",
    "python3-pytest-timeout",
    "python3-ruff-pip",
}


def test_package_xml_python_keys_exist_in_rosdep():
    root = etree.parse(str(REPO / "package.xml")).getroot()
    keys = [e.text for tag in ("depend", "exec_depend", "build_depend", "test_depend") for e in root.findall(tag)]
    python_keys = {k for k in keys if k.startswith("python")}
    assert python_keys <= ROSDEP_PYTHON_KEYS, (
        f"not checked against rosdep/python.yaml: {python_keys - ROSDEP_PYTHON_KEYS}"
    )
    # the keys that never existed (`rosdep install` stopped on them)
    assert not {"python3-pytorch-kinematics-pip", "python3-fcl-pip", "ruff"} & set(keys)


def _setup_py_literal(name: str):
    """A literal assigned at the top of setup.py (INSTALL_REQUIRES, EXTRAS_REQUIRE), without running it."""
    for node in ast.parse((REPO / "setup.py").read_text()).body:
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == name for t in node.targets):
            return ast.literal_eval(node.value)
    raise AssertionError(f"setup.py assigns no {name}")


def _pins(path) -> dict[str, Requirement]:
    reqs = {}
    for line in (REPO / path).read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line and not line.startswith("-"):
            req = Requirement(line)
            reqs[canonicalize_name(req.name)] = req
    return reqs


def test_install_requires_ranges_hold_the_pinned_releases():
    """setup.py's ranges admit the exact releases requirements*.txt pin (what `make setup` and CI install)."""
    runtime, optional = _pins("requirements.txt"), _pins("requirements-optional.txt")
    groups = [(r, runtime) for r in _setup_py_literal("INSTALL_REQUIRES")]
    groups += [(r, optional) for extra in _setup_py_literal("EXTRAS_REQUIRE").values() for r in extra]
    for spec, pins in groups:
        req = Requirement(spec)
        name = canonicalize_name(req.name)
        assert name in pins, f"{req.name} is in setup.py but not pinned in its requirements file"
        pinned = pins[name]
        assert pinned.extras == req.extras, spec
        (version,) = [s.version for s in pinned.specifier if s.operator == "=="]
        assert req.specifier.contains(version, prereleases=True), f"{spec} excludes the pinned {version}"
    assert "mediapipe" in _pins("requirements-nodeps.txt")
    assert not any(Requirement(r).name == "mediapipe" for r in _setup_py_literal("INSTALL_REQUIRES"))
    # each requirements file pins (==) every line, and no package is in two of them
    seen: dict[str, str] = {}
    for path in sorted(REPO.glob("requirements*.txt")):
        for name, req in _pins(path.name).items():
            assert [s.operator for s in req.specifier] == ["=="], f"{path.name}: {req} is not pinned"
            assert name not in seen, f"{req.name} is in {seen.get(name)} and {path.name}"
            seen[name] = path.name


#: Third-party modules the package imports that setup.py does not declare, and why.
UNDECLARED_IMPORTS = {
    "mediapipe": "pip install --no-deps mediapipe==0.10.14 (requirements-nodeps.txt: its declared dependencies)",
    "pyrealsense2": "camera_ingest source:=realsense only, with the device's SDK",
    "compression": "the standard library's compression.zstd from Python 3.14 (backports.zstd before)",
}


def test_every_third_party_import_is_a_declared_dependency():
    """Each module the package imports (at the top or inside a function) comes from the standard library, ROS
    (package.xml, checked above), install_requires or an extra, or is one of UNDECLARED_IMPORTS."""
    declared = {
        canonicalize_name(Requirement(r).name)
        for r in [*_setup_py_literal("INSTALL_REQUIRES"), *sum(_setup_py_literal("EXTRAS_REQUIRE").values(), [])]
    }
    ros = re.compile(r"(\w+_(msgs|srvs|interfaces)|rclpy|ament_index_python|launch(_ros)?)$")
    dists = packages_distributions()
    missing = {}
    for path in sorted((REPO / "rgbd_human_ssm").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for top in {n.split(".")[0] for n in names}:
                if top in sys.stdlib_module_names or top == "rgbd_human_ssm" or ros.match(top):
                    continue
                if top in UNDECLARED_IMPORTS:
                    continue
                if not {canonicalize_name(d) for d in dists.get(top, [top])} & declared:
                    missing.setdefault(top, path.relative_to(REPO).as_posix())
    assert not missing, (
        f"imported but not in setup.py's install_requires or extras_require: {missing} "
        "(pin it in requirements.txt or requirements-optional.txt too)"
    )


def test_every_ros_import_is_an_exec_depend():
    exec_deps = {e.text for e in etree.parse(str(REPO / "package.xml")).getroot().findall("exec_depend")}
    pattern = re.compile(
        r"^(?:from|import) (\w+_msgs|\w+_srvs|rclpy|ament_index_python|builtin_interfaces|rcl_interfaces)", re.M
    )
    used = set()
    for path in (REPO / "rgbd_human_ssm").rglob("*.py"):
        used |= set(pattern.findall(path.read_text()))
    assert used - exec_deps == set(), f"imported but not in package.xml: {used - exec_deps}"


def test_setup_cfg_script_dirs():
    cfg = configparser.ConfigParser()
    cfg.read(REPO / "setup.cfg")
    assert cfg["develop"]["script_dir"] == "$base/lib/rgbd_human_ssm"
    assert cfg["install"]["install_scripts"] == "$base/lib/rgbd_human_ssm"
    assert (REPO / "resource" / "rgbd_human_ssm").is_file()


def test_setup_installs_share_files_and_console_scripts():
    text = (REPO / "setup.py").read_text()
    for item in ("resource_index/packages", '"package.xml"', "launch/*.launch.py", "config/*.yaml", "urdf/*.urdf"):
        assert item in text, item
    # the installed distribution's console scripts: one per node, named after it, plus rgbd-ssm
    scripts = {ep.name: ep.value for ep in entry_points(group="console_scripts") if ep.value.startswith("rgbd_")}
    for node in NODES:
        assert scripts.get(node) == f"rgbd_human_ssm.nodes.{node}_node:main", scripts
    assert scripts.get("rgbd-ssm") == "rgbd_human_ssm.cli:main"
    for folder in ("config", "urdf", "launch", "test", "bags", "benchmarks", "ssm_testkit"):
        assert (REPO / folder).is_dir(), folder


@pytest.mark.parametrize("node_name", sorted(NODES))
def test_config_yaml_matches_declared_parameters(node_name):
    """Every key of config/<node>.yaml is a declared parameter, with the default's type, and has a comment."""
    path = REPO / "config" / f"{node_name}.yaml"
    data = yaml.safe_load(path.read_text())
    assert list(data) == [node_name] and list(data[node_name]) == ["ros__parameters"]
    params = data[node_name]["ros__parameters"]
    specs = {s.name: s for s in NODES[node_name].PARAMS}
    for key, value in params.items():
        assert key in specs, f"{path.name}: {key} is not a parameter of {node_name}"
        default = specs[key].default
        assert type(value) is type(default), f"{key}: YAML {type(value).__name__}, default {type(default).__name__}"
    lines = path.read_text().splitlines()
    for i, line in enumerate(lines):
        m = re.match(r"\s{4}(\w+):", line)
        if m and m.group(1) in specs:
            j = i - 1
            while j > 0 and re.match(r"\s{4}\w+:", lines[j]):  # keys sharing one comment
                j -= 1
            assert lines[j].strip().startswith("#"), f"{path.name}: {m.group(1)} has no comment (unit, meaning)"
    # the YAML's values pass the node's own checks
    for key, value in params.items():
        assert specs[key].validate(value) is None, specs[key].validate(value)


def test_rviz_config_shows_the_graphs_topics():
    """config/ssm.rviz is valid YAML, in world, and shows topics the nodes publish."""
    import yaml

    cfg = yaml.safe_load((REPO / "config" / "ssm.rviz").read_text())
    vm = cfg["Visualization Manager"]
    assert vm["Global Options"]["Fixed Frame"] == "world"
    topics = {d["Topic"]["Value"] for d in vm["Displays"] if "Topic" in d}
    assert {"/camera/color/image_raw", "/human/markers", "/robot/markers", "/ssm/closest_points"} <= topics
    launch = (REPO / "launch" / "ssm.launch.py").read_text()
    for node in NODES:
        assert f'"{node}"' in launch
    assert "use_sim_time" in launch and "namespace" in launch and "config_dir" in launch


# ------------------------------------------------------------------------- product and scaffolding apart
SHIPPED, SUPPORT = "rgbd_human_ssm", "ssm_testkit"
#: the one file that loads a benchmarks/ module (by file, not by an import statement), and why: listed so that
#: a new one is not added unnoticed
LOADS_A_BENCHMARK = {
    "test/test_readme_tables.py": "checks that the README holds what benchmarks/readme_tables.py renders",
}


def _imports(source: str, rel_path: str) -> list[tuple[int, str]]:
    """(line, absolute module name) of every import in ``source`` (the file ``rel_path`` of the repository):
    ``from a.b import c`` gives ``a.b`` and ``a.b.c`` (c may be a module); a relative import is resolved
    against the file's package."""
    package = rel_path.split("/")[:-1]
    out = []
    for node in ast.walk(ast.parse(source, rel_path)):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            module = ".".join([*base, *([node.module] if node.module else [])])
            out.append((node.lineno, module))
            out += [(node.lineno, f"{module}.{a.name}") for a in node.names if a.name != "*"]
    return out


def _path_changes(source: str) -> list[tuple[int, str]]:
    """(line, folder) of each ``sys.path.insert/append`` or ``spec_from_file_location`` that names ``test`` or
    ``benchmarks`` (the other way to reach a module of the other tree)."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)):
            continue
        f = node.func
        on_sys_path = f.attr in ("insert", "append") and isinstance(f.value, ast.Attribute) and f.value.attr == "path"
        if on_sys_path or f.attr == "spec_from_file_location":
            out += [
                (node.lineno, c.value)
                for c in ast.walk(node)
                if isinstance(c, ast.Constant) and c.value in ("test", "benchmarks")
            ]
    return out


def _layout_violations(root) -> list[str]:
    """What breaks the split in the tree at ``root``: the shipped package imports neither the support package
    nor a test or benchmark module; its core (what the nodes run) imports no simulation, tool, ROS glue, node
    or CLI; tests and benchmarks never import each other (what both need is in ssm_testkit), nor does
    ssm_testkit import either. A test or benchmark module counts by its file name too (a script's folder
    is on sys.path: ``import soak``)."""
    test_mods = {"test", *(p.stem for p in (root / "test").glob("*.py"))}
    bench_mods = {"benchmarks", *(p.stem for p in (root / "benchmarks").glob("*.py"))}
    layers = {f"{SHIPPED}.{m}" for m in ("simulation", "tools", "nodes", "ros", "cli")}
    rules = [  # (files, forbidden modules)
        (f"{SHIPPED}/**/*.py", {SUPPORT, *test_mods, *bench_mods}),
        (f"{SHIPPED}/core/**/*.py", layers),
        ("test/**/*.py", bench_mods),
        ("benchmarks/**/*.py", test_mods),
        (f"{SUPPORT}/**/*.py", test_mods | bench_mods),
    ]
    bad = []
    for pattern, forbidden in rules:
        files = sorted(root.glob(pattern))
        assert files, f"no file matches {pattern}"
        for path in files:
            rel = path.relative_to(root).as_posix()
            source = path.read_text()
            bad += [
                f"{rel}:{line} imports {name}"
                for line, name in _imports(source, rel)
                if any(name == f or name.startswith(f + ".") for f in forbidden)
            ]
            own = rel.split("/")[0]
            bad += [
                f"{rel}:{line} puts {folder}/ on the path"
                for line, folder in _path_changes(source)
                if folder != own and rel not in LOADS_A_BENCHMARK and pattern != f"{SHIPPED}/core/**/*.py"
            ]
    return bad


def test_product_test_and_benchmark_code_stay_apart():
    bad = _layout_violations(REPO)
    assert not bad, "product, test and benchmark code must stay apart (ssm_testkit/ holds what both use):\n" + (
        "\n".join(bad)
    )


def test_the_layout_check_finds_each_kind_of_violation(tmp_path):
    """The check above on a made-up tree with one violation of each rule (so that it can fail)."""
    files = {
        "rgbd_human_ssm/tools/a.py": "from ssm_testkit import faults\n",
        "rgbd_human_ssm/core/b.py": "from ..simulation import render\nfrom . import geometry\n",
        "rgbd_human_ssm/core/c.py": "from .. import tools\n",
        "test/test_x.py": "import soak\n",
        "benchmarks/soak.py": "from test_x import helper\nimport sys\nsys.path.insert(0, str(R / 'test'))\n",
        "ssm_testkit/d.py": "import benchmarks.soak\n",
    }
    for rel, text in files.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(text)
    assert sorted(_layout_violations(tmp_path)) == [
        "benchmarks/soak.py:1 imports test_x",
        "benchmarks/soak.py:1 imports test_x.helper",
        "benchmarks/soak.py:3 puts test/ on the path",
        "rgbd_human_ssm/core/b.py:1 imports rgbd_human_ssm.simulation",
        "rgbd_human_ssm/core/b.py:1 imports rgbd_human_ssm.simulation.render",
        "rgbd_human_ssm/core/c.py:1 imports rgbd_human_ssm.tools",
        "rgbd_human_ssm/tools/a.py:1 imports ssm_testkit",
        "rgbd_human_ssm/tools/a.py:1 imports ssm_testkit.faults",
        "ssm_testkit/d.py:1 imports benchmarks.soak",
        "test/test_x.py:1 imports soak",
    ]
