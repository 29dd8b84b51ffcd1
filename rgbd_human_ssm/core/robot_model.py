# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Robot model: a URDF (or xacro) turned into joints, limits and collision shapes.

Everything here is ROS-free. Lengths are metres, angles radians. A shape's ``origin`` is the 4x4 transform
``T_link_shape`` from its URDF ``<collision><origin>``; the shape's own frame follows the URDF convention
(box centred, cylinder and capsule along their z axis and centred, mesh vertices in the mesh's frame, already
multiplied by the URDF ``scale``).

Order contract (what consumers of ``/robot/collision_poses`` rely on): ``RobotModel.collision_shapes`` lists
the links in URDF document order and, within a link, its ``<collision>`` elements in document order. The
``robot_twin`` node publishes one pose per shape in exactly this order, and publishes the URDF it parsed on
``/robot_description``, so a consumer that parses that string with :func:`load_robot_model` gets the same
list.

One parser: this module is the package's only URDF reader. The kinematics build their chain from the parsed model
(``kinematics.build_chain``); they no longer hand the text to pytorch-kinematics' own reader, which cost 6.2-6.6 ms
a shipped robot against 1.3-1.4 ms for the chain from the model (median; the measurement below).

Why not yourdfpy (measured with yourdfpy 0.0.60, ``python benchmarks/bench_urdf_parse.py``, 2026-12-18, on the
2-core development machine; ``benchmarks/results/urdf_parse.json``): of 19 single edits that break the shipped
UR5e, ``yourdfpy.URDF.load(build_scene_graph=False, load_meshes=False)`` followed by ``validate()`` accepts 14
without a word: a description cut off after a joint (``load`` retries a failed XML parse with ``recover=True``; a
robot_description can arrive truncated over DDS), a ``<model>`` root, a second root, a cycle, a duplicate link, a
joint whose parent does not exist, a floating joint, inverted limits, a mimic of an unknown joint, an all-zero
axis, a negative radius, a missing mesh file (loading meshes, it logs a warning), and an ``<origin xyz>`` of four
numbers (it keeps three) or with a ``nan`` (a matrix of NaNs). It refuses 5, naming the joint or link in none: four
with exceptions from its internals (``could not broadcast input array from shape (2,) into shape (3,)``,
``'NoneType' object is not subscriptable``, ...), one with ``validate()``'s ``The <limit> of a (prismatic,
revolute) joint is missing.`` It refuses a whole description for one ``<capsule>`` (``Unknown tag: capsule``) and
reads no xacro. This parser refuses all 19, each with the element named where there is one. A layer over yourdfpy
giving these messages would have to read the same attributes again (the origins it truncates, the capsules it
refuses): a second parser beside it. yourdfpy reads faster (UR5e 1.3 against 2.1 ms median, without those checks):
under a millisecond, once per robot description.
"""

from __future__ import annotations

import io
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
from lxml import etree
from numpy.typing import NDArray

from .transforms import rpy_to_matrix

__all__ = [
    "CollisionShape",
    "Joint",
    "Mimic",
    "RobotModel",
    "URDFError",
    "expand_xacro",
    "load_robot_model",
    "read_robot_description",
]

ShapeKind = Literal["box", "cylinder", "sphere", "capsule", "mesh"]
JointType = Literal["revolute", "continuous", "prismatic", "fixed"]
_SUPPORTED_JOINTS = ("revolute", "continuous", "prismatic", "fixed")


class URDFError(ValueError):
    """A robot description that cannot be used; the message names the file/element and the problem."""


@dataclass(frozen=True)
class Mimic:
    """``position = multiplier * position(joint) + offset``."""

    joint: str
    multiplier: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True)
class Joint:
    """One URDF joint. ``lower``/``upper`` are -inf/+inf for continuous joints; ``velocity`` in rad/s or m/s."""

    name: str
    type: JointType
    parent: str
    child: str
    origin: NDArray[np.float64]
    axis: NDArray[np.float64]
    lower: float = -math.inf
    upper: float = math.inf
    velocity: float = math.inf
    mimic: Mimic | None = None


@dataclass(frozen=True)
class CollisionShape:
    """One ``<collision>`` element.

    Attributes:
        index: position in ``RobotModel.collision_shapes`` (the order contract).
        link: name of the link it belongs to.
        name: the element's ``name`` attribute, or ``"<link>/<k>"`` for the k-th unnamed element.
        kind: box | cylinder | sphere | capsule | mesh.
        origin: (4, 4) ``T_link_shape``.
        size: (3,) box edge lengths, m (box only).
        radius: m (cylinder, sphere, capsule).
        length: m, the cylinder's length, or the capsule's cylindrical part (between the centres of its caps).
        vertices: (V, 3) mesh vertices in the shape frame, m, scale applied (mesh only).
        faces: (F, 3) vertex indices of the triangles (mesh only).
    """

    index: int
    link: str
    name: str
    kind: ShapeKind
    origin: NDArray[np.float64]
    size: NDArray[np.float64] | None = None
    radius: float = 0.0
    length: float = 0.0
    vertices: NDArray[np.float64] | None = None
    faces: NDArray[np.int64] | None = None

    def bounding_radius(self) -> float:
        """Radius of a sphere about the shape's origin that encloses it (m)."""
        if self.kind == "box":
            assert self.size is not None
            return float(np.linalg.norm(self.size) / 2.0)
        if self.kind == "sphere":
            return self.radius
        if self.kind == "cylinder":
            return float(math.hypot(self.radius, self.length / 2.0))
        if self.kind == "capsule":
            return self.radius + self.length / 2.0
        assert self.vertices is not None
        return float(np.max(np.linalg.norm(self.vertices, axis=1)))


@dataclass(frozen=True)
class RobotModel:
    """A parsed robot description.

    Attributes:
        name: the ``<robot name>``.
        root_link: the link no joint has as child.
        links: every link, in URDF document order.
        joints: every joint, in URDF document order.
        actuated_joint_names: the joints whose positions come from ``/joint_states``: revolute, continuous
            and prismatic joints that do not mimic another joint, in URDF document order.
        collision_shapes: see the module's order contract.
        urdf_xml: the URDF as parsed (xacro expanded, prefix applied); published on ``/robot_description``.
        source: where it came from (file path or ``"<robot_description>"``), for messages.
    """

    name: str
    root_link: str
    links: tuple[str, ...]
    joints: tuple[Joint, ...]
    actuated_joint_names: tuple[str, ...]
    collision_shapes: tuple[CollisionShape, ...]
    urdf_xml: str
    source: str = "<robot_description>"
    _joint_map: dict[str, Joint] = field(default_factory=dict, repr=False, compare=False)

    def joint(self, name: str) -> Joint:
        """The joint called ``name`` (KeyError if none)."""
        return self._joint_map[name]

    @property
    def actuated_joints(self) -> tuple[Joint, ...]:
        return tuple(self._joint_map[n] for n in self.actuated_joint_names)

    @property
    def mimic_joints(self) -> tuple[Joint, ...]:
        return tuple(j for j in self.joints if j.mimic is not None)

    def limits(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(lower, upper) arrays (n_actuated,) of the actuated joints' position limits."""
        lo = np.array([j.lower for j in self.actuated_joints], dtype=np.float64)
        hi = np.array([j.upper for j in self.actuated_joints], dtype=np.float64)
        return lo, hi

    def velocity_limits(self) -> NDArray[np.float64]:
        """(n_actuated,) velocity limits, rad/s or m/s (inf where the URDF gives none)."""
        return np.array([j.velocity for j in self.actuated_joints], dtype=np.float64)

    def joint_origin_chain(self, tip_link: str) -> list[str]:
        """Names of the joints from the root to ``tip_link``, root first."""
        by_child = {j.child: j for j in self.joints}
        chain: list[str] = []
        link = tip_link
        while link in by_child:
            j = by_child[link]
            chain.append(j.name)
            link = j.parent
        return chain[::-1]


# --------------------------------------------------------------------------------------------------
# Reading: file / xacro / string
# --------------------------------------------------------------------------------------------------


def expand_xacro(path: str | os.PathLike[str], mappings: Mapping[str, str] | None = None) -> str:
    """Expand a ``.xacro`` file to URDF XML with the given ``name:=value`` arguments."""
    import xacro

    try:
        doc = xacro.process_file(str(path), mappings=dict(mappings or {}))
    except Exception as exc:  # xacro raises XacroException, XML errors, IOError, NameError ...
        raise URDFError(f"{path}: xacro expansion failed: {exc}") from exc
    return doc.toxml()


def parse_xacro_args(args: Sequence[str]) -> dict[str, str]:
    """``["name:=value", ...]`` to a dict; raises URDFError on a malformed item."""
    out: dict[str, str] = {}
    for item in args:
        if not item:
            continue
        if ":=" not in item:
            raise URDFError(f"xacro argument {item!r} is not of the form name:=value")
        key, value = item.split(":=", 1)
        if not key.strip():
            raise URDFError(f"xacro argument {item!r} has an empty name")
        out[key.strip()] = value
    return out


def resolve_package_path(path: str) -> Path:
    """``package://<pkg>/<rel>`` to a file of that package's share folder; other paths as they are.

    ``package://rgbd_human_ssm/...`` also resolves in a source checkout or pip install (no ament index).
    """
    if not path.startswith("package://"):
        return Path(path).expanduser()
    pkg, _, rel = path[len("package://") :].partition("/")
    from .. import PACKAGE_NAME, share_dir

    if pkg == PACKAGE_NAME:
        return share_dir() / rel
    try:
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory(pkg)) / rel
    except Exception as exc:
        raise URDFError(f"{path}: package {pkg!r} not found in the ament index ({exc})") from exc


def read_robot_description(
    urdf_path: str | os.PathLike[str] | None = None,
    robot_description: str | None = None,
    xacro_args: Sequence[str] = (),
) -> tuple[str, str, Path | None]:
    """Return ``(xml, source, base_dir)`` from a file path (URDF or xacro) or a description string.

    Exactly one of the two must be given. ``base_dir`` is the file's folder (for relative mesh paths).
    """
    has_path = bool(urdf_path) and str(urdf_path).strip() != ""
    has_desc = bool(robot_description) and str(robot_description).strip() != ""
    if has_path == has_desc:
        raise URDFError(
            f"give exactly one of urdf_path and robot_description (got {'both' if has_path else 'neither'})"
        )
    if has_desc:
        assert robot_description is not None
        return robot_description, "<robot_description>", None
    path = resolve_package_path(str(urdf_path))
    if not path.is_file():
        raise URDFError(f"{path}: no such URDF file")
    path = path.resolve()
    mappings = parse_xacro_args(xacro_args)
    if path.suffix == ".xacro" or path.name.endswith(".urdf.xacro"):
        return expand_xacro(path, mappings), str(path), path.parent
    return path.read_text(encoding="utf-8"), str(path), path.parent


# --------------------------------------------------------------------------------------------------
# Parsing
# --------------------------------------------------------------------------------------------------


def _floats(text: str | None, n: int, default: Sequence[float], where: str) -> NDArray[np.float64]:
    if text is None:
        return np.asarray(default, dtype=np.float64)
    try:
        vals = np.array([float(v) for v in text.split()], dtype=np.float64)
    except ValueError as exc:
        raise URDFError(f"{where}: {text!r} is not a list of numbers") from exc
    if vals.shape != (n,):
        raise URDFError(f"{where}: expected {n} numbers, got {text!r}")
    if not np.all(np.isfinite(vals)):
        raise URDFError(f"{where}: numbers must be finite, got {text!r}")
    return vals


def _float_attr(el: etree._Element, attr: str, where: str, default: float | None = None) -> float:
    text = el.get(attr)
    if text is None:
        if default is None:
            raise URDFError(f"{where}: missing attribute {attr!r}")
        return default
    try:
        val = float(text)
    except ValueError as exc:
        raise URDFError(f"{where}: attribute {attr}={text!r} is not a number") from exc
    if not math.isfinite(val):
        raise URDFError(f"{where}: attribute {attr}={text!r} must be finite")
    return val


def _origin(el: etree._Element | None, where: str) -> NDArray[np.float64]:
    T = np.eye(4)
    if el is None:
        return T
    T[:3, 3] = _floats(el.get("xyz"), 3, (0, 0, 0), f"{where} <origin xyz>")
    T[:3, :3] = rpy_to_matrix(_floats(el.get("rpy"), 3, (0, 0, 0), f"{where} <origin rpy>"))
    return T


def _apply_prefix(root: etree._Element, prefix: str) -> None:
    """Prepend ``prefix`` to every link and joint name and to the references to them."""
    if not prefix:
        return
    for el in root.iter("link"):
        if el.getparent() is root:
            el.set("name", prefix + el.get("name", ""))
    for el in root.iter("joint"):
        if el.getparent() is root:
            el.set("name", prefix + el.get("name", ""))
            for tag in ("parent", "child"):
                ref = el.find(tag)
                if ref is not None and ref.get("link") is not None:
                    ref.set("link", prefix + ref.get("link", ""))
            mimic = el.find("mimic")
            if mimic is not None and mimic.get("joint") is not None:
                mimic.set("joint", prefix + mimic.get("joint", ""))


# A robot_description may come over DDS (the separation monitor subscribes to it): the meshes it names are
# read only if they are regular files of a mesh type and of a sane size, so a hostile or broken description
# cannot make a node read /dev/zero, a device or an arbitrary file as a mesh.
MESH_SUFFIXES = (".stl", ".dae", ".obj", ".ply", ".off", ".glb", ".gltf")
MAX_MESH_BYTES = 200_000_000


class _MeshResolver:
    """Maps URDF mesh filenames (``package://``, ``file://``, relative, absolute) to files on disk."""

    def __init__(self, base_dir: Path | None, search_paths: Sequence[str | os.PathLike[str]]) -> None:
        self.base_dir = base_dir
        self.search_paths = [Path(p).expanduser() for p in search_paths if str(p)]

    def __call__(self, filename: str, where: str) -> Path:
        candidates: list[Path] = []
        if filename.startswith("package://"):
            rest = filename[len("package://") :]
            pkg, _, rel = rest.partition("/")
            try:
                candidates.append(resolve_package_path(filename))
            except URDFError:  # package not in the ament index: try the search paths
                pass
            for sp in self.search_paths:
                candidates += [sp / pkg / rel, sp / rel]
            if self.base_dir is not None:
                candidates += [self.base_dir / rel, self.base_dir.parent / rel]
        else:
            path = Path(filename[len("file://") :] if filename.startswith("file://") else filename)
            if path.is_absolute():
                candidates.append(path)
            else:
                if self.base_dir is not None:
                    candidates.append(self.base_dir / path)
                candidates += [sp / path for sp in self.search_paths]
        for c in candidates:
            if c.is_file():
                c = c.resolve()
                if c.suffix.lower() not in MESH_SUFFIXES:
                    raise URDFError(
                        f"{where}: mesh {filename!r} resolves to {c}, not a mesh file ({', '.join(MESH_SUFFIXES)})"
                    )
                if c.stat().st_size > MAX_MESH_BYTES:
                    raise URDFError(
                        f"{where}: mesh {c} is {c.stat().st_size / 1e6:.0f} MB, over {MAX_MESH_BYTES / 1e6:.0f} MB"
                    )
                return c
        tried = ", ".join(str(c) for c in candidates) or "no candidate paths"
        raise URDFError(f"{where}: mesh {filename!r} not found (tried {tried})")


def _load_mesh(path: Path, scale: NDArray[np.float64], where: str) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    import trimesh

    try:
        loaded = trimesh.load(str(path), force="mesh", process=False)
    except Exception as exc:
        raise URDFError(f"{where}: cannot read mesh {path}: {exc}") from exc
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise URDFError(f"{where}: mesh {path} has no triangles")
    vertices = np.asarray(loaded.vertices, dtype=np.float64) * scale
    faces = np.asarray(loaded.faces, dtype=np.int64)
    if not np.all(np.isfinite(vertices)):
        raise URDFError(f"{where}: mesh {path} has non-finite vertices")
    return vertices, faces


def _parse_geometry(geom: etree._Element | None, where: str, resolve: _MeshResolver) -> dict[str, object]:
    if geom is None:
        raise URDFError(f"{where}: missing <geometry>")
    kids = [k for k in geom if isinstance(k.tag, str)]
    if len(kids) != 1:
        raise URDFError(f"{where}: <geometry> must hold exactly one shape, found {len(kids)}")
    g = kids[0]
    w = f"{where} <{g.tag}>"
    if g.tag == "box":
        size = _floats(g.get("size"), 3, (), f"{w} size") if g.get("size") else None
        if size is None:
            raise URDFError(f"{w}: missing attribute 'size'")
        if np.any(size <= 0):
            raise URDFError(f"{w}: size must be positive, got {size.tolist()}")
        return {"kind": "box", "size": size}
    if g.tag in ("cylinder", "capsule"):
        r = _float_attr(g, "radius", w)
        length = _float_attr(g, "length", w)
        if r <= 0 or length < 0 or (g.tag == "cylinder" and length <= 0):
            raise URDFError(f"{w}: radius and length must be positive, got radius={r}, length={length}")
        return {"kind": g.tag, "radius": r, "length": length}
    if g.tag == "sphere":
        r = _float_attr(g, "radius", w)
        if r <= 0:
            raise URDFError(f"{w}: radius must be positive, got {r}")
        return {"kind": "sphere", "radius": r}
    if g.tag == "mesh":
        filename = g.get("filename")
        if not filename:
            raise URDFError(f"{w}: missing attribute 'filename'")
        scale_text = g.get("scale")
        if scale_text is not None and len(scale_text.split()) == 1:
            scale_text = " ".join([scale_text] * 3)
        scale = _floats(scale_text, 3, (1, 1, 1), f"{w} scale")
        vertices, faces = _load_mesh(resolve(filename, w), scale, w)
        return {"kind": "mesh", "vertices": vertices, "faces": faces}
    raise URDFError(f"{where}: unsupported geometry <{g.tag}>")


def _check_tree(links: list[str], joints: list[Joint], source: str) -> str:
    link_set = set(links)
    child_of: dict[str, str] = {}
    for j in joints:
        for role, name in (("parent", j.parent), ("child", j.child)):
            if name not in link_set:
                raise URDFError(f"{source}: joint {j.name!r} names {role} link {name!r}, which does not exist")
        if j.child in child_of:
            raise URDFError(
                f"{source}: link {j.child!r} is the child of two joints ({child_of[j.child]!r} and {j.name!r})"
            )
        if j.parent == j.child:
            raise URDFError(f"{source}: joint {j.name!r} has link {j.parent!r} as both parent and child")
        child_of[j.child] = j.name
    roots = [name for name in links if name not in child_of]
    if len(roots) != 1:
        if not roots:
            raise URDFError(f"{source}: the joints form a cycle: no root link")
        raise URDFError(f"{source}: the robot has {len(roots)} root links {roots}; a URDF has exactly one")
    # every link must be reachable from the root (a cycle elsewhere leaves links unreachable)
    children: dict[str, list[str]] = {}
    for j in joints:
        children.setdefault(j.parent, []).append(j.child)
    seen = {roots[0]}
    stack = [roots[0]]
    while stack:
        for c in children.get(stack.pop(), []):
            if c not in seen:
                seen.add(c)
                stack.append(c)
    unreachable = [n for n in links if n not in seen]
    if unreachable:
        raise URDFError(f"{source}: links {unreachable} are not connected to the root {roots[0]!r} (cycle)")
    return roots[0]


def load_robot_model(
    urdf_path: str | os.PathLike[str] | None = None,
    robot_description: str | None = None,
    *,
    prefix: str = "",
    xacro_args: Sequence[str] = (),
    mesh_search_paths: Sequence[str | os.PathLike[str]] = (),
) -> RobotModel:
    """Parse a URDF file, a ``.xacro`` file, or a URDF string into a :class:`RobotModel`.

    Args:
        urdf_path: a ``.urdf`` or ``.xacro`` file (exclusive with ``robot_description``).
        robot_description: URDF XML text.
        prefix: prepended to every link and joint name (like ur_description's ``tf_prefix``).
        xacro_args: ``name:=value`` arguments for a xacro file.
        mesh_search_paths: folders to look for meshes in (``package://pkg/x`` is tried as
            ``<path>/pkg/x`` and ``<path>/x``) besides the ament index and the URDF's own folder.

    Raises:
        URDFError: with one message naming the problem (file, element and what is wrong).
    """
    xml, source, base_dir = read_robot_description(urdf_path, robot_description, xacro_args)
    parser = etree.XMLParser(remove_comments=True, resolve_entities=False, no_network=True)
    try:
        root = etree.parse(io.BytesIO(xml.encode("utf-8")), parser).getroot()
    except etree.XMLSyntaxError as exc:
        raise URDFError(f"{source}: not valid XML: {exc}") from exc
    if root.tag != "robot":
        raise URDFError(f"{source}: the root element is <{root.tag}>, expected <robot>")
    _apply_prefix(root, prefix)
    resolve = _MeshResolver(base_dir, mesh_search_paths)

    links: list[str] = []
    shapes: list[CollisionShape] = []
    for lel in root.findall("link"):
        name = lel.get("name")
        if not name:
            raise URDFError(f"{source}: a <link> has no name")
        if name in links:
            raise URDFError(f"{source}: link {name!r} is defined twice")
        links.append(name)
        for k, cel in enumerate(lel.findall("collision")):
            where = f"{source}: link {name!r} <collision> #{k}"
            geom = _parse_geometry(cel.find("geometry"), where, resolve)
            shapes.append(
                CollisionShape(
                    index=len(shapes),
                    link=name,
                    name=cel.get("name") or f"{name}/{k}",
                    origin=_origin(cel.find("origin"), where),
                    **geom,  # type: ignore[arg-type]
                )
            )
    if not links:
        raise URDFError(f"{source}: the robot has no links")

    joints: list[Joint] = []
    names: set[str] = set()
    for jel in root.findall("joint"):
        name = jel.get("name")
        if not name:
            raise URDFError(f"{source}: a <joint> has no name")
        if name in names:
            raise URDFError(f"{source}: joint {name!r} is defined twice")
        names.add(name)
        where = f"{source}: joint {name!r}"
        jtype = jel.get("type")
        if jtype not in _SUPPORTED_JOINTS:
            raise URDFError(
                f"{where}: joint type {jtype!r} is not supported (use one of {', '.join(_SUPPORTED_JOINTS)})"
            )
        parent, child = jel.find("parent"), jel.find("child")
        if parent is None or child is None or not parent.get("link") or not child.get("link"):
            raise URDFError(f"{where}: needs <parent link=...> and <child link=...>")
        axis = _floats(
            jel.find("axis").get("xyz") if jel.find("axis") is not None else None, 3, (1, 0, 0), f"{where} <axis>"
        )
        if jtype != "fixed":
            norm = float(np.linalg.norm(axis))
            if norm < 1e-9:
                raise URDFError(f"{where}: <axis> is zero")
            axis = axis / norm
        lower, upper, velocity = -math.inf, math.inf, math.inf
        lim = jel.find("limit")
        if jtype in ("revolute", "prismatic"):
            if lim is None:
                raise URDFError(f"{where}: a {jtype} joint needs a <limit>")
            lower = _float_attr(lim, "lower", f"{where} <limit>", 0.0)
            upper = _float_attr(lim, "upper", f"{where} <limit>", 0.0)
            if lower > upper:
                raise URDFError(f"{where}: <limit> lower {lower} is above upper {upper}")
        if lim is not None and jtype != "fixed" and lim.get("velocity") is not None:
            velocity = _float_attr(lim, "velocity", f"{where} <limit>")
            if velocity < 0:
                raise URDFError(f"{where}: <limit> velocity must be >= 0, got {velocity}")
        mimic = None
        mel = jel.find("mimic")
        if mel is not None and jtype != "fixed":
            if not mel.get("joint"):
                raise URDFError(f"{where}: <mimic> needs a joint attribute")
            mimic = Mimic(
                joint=mel.get("joint", ""),
                multiplier=_float_attr(mel, "multiplier", f"{where} <mimic>", 1.0),
                offset=_float_attr(mel, "offset", f"{where} <mimic>", 0.0),
            )
        joints.append(
            Joint(
                name=name,
                type=jtype,  # type: ignore[arg-type]
                parent=parent.get("link", ""),
                child=child.get("link", ""),
                origin=_origin(jel.find("origin"), where),
                axis=axis,
                lower=lower,
                upper=upper,
                velocity=velocity,
                mimic=mimic,
            )
        )
    root_link = _check_tree(links, joints, source)
    joint_map = {j.name: j for j in joints}
    for j in joints:
        if j.mimic is None:
            continue
        target = joint_map.get(j.mimic.joint)
        if target is None or target.type == "fixed":
            raise URDFError(f"{source}: joint {j.name!r} mimics {j.mimic.joint!r}, which is not a movable joint")
        # follow mimic chains to detect cycles
        seen = {j.name}
        cur = target
        while cur.mimic is not None:
            if cur.name in seen:
                raise URDFError(f"{source}: mimic joints form a cycle through {cur.name!r}")
            seen.add(cur.name)
            nxt = joint_map.get(cur.mimic.joint)
            if nxt is None:
                break
            cur = nxt
    actuated = tuple(j.name for j in joints if j.type != "fixed" and j.mimic is None)

    return RobotModel(
        name=root.get("name", ""),
        root_link=root_link,
        links=tuple(links),
        joints=tuple(joints),
        actuated_joint_names=actuated,
        collision_shapes=tuple(shapes),
        urdf_xml=etree.tostring(root, encoding="unicode"),
        source=source,
        _joint_map=joint_map,
    )
