# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""One separation-monitor evaluation (ROS-free): the people's meshes against the robot's posed shapes, the
speeds toward each other, and the SSM state machine. The ``separation_monitor`` node and the offline
``rgbd-ssm evaluate`` both run this code.

Inputs are in ``world``: shape poses ``T`` (S, 4, 4) at the robot stamp, the previous poses (for the robot's
speed), the last mesh (:class:`HumanMesh`: (V, 3) vertices with its stamp, per-vertex body part, support and
person: every person's vertices one contiguous block that the triangles :class:`MeshFaces` index), the
measured layers (:class:`PointLayer`, the person's points with their person), the people's velocities (3,)
m/s by person id. Between camera frames each person's mesh is moved by its own velocity to the robot stamp
and its age enters Z_d.

**Several people.** Every person is a candidate of its own: its mesh's distance, its velocity, its closest
body part's velocity from its own meshes' history, its support, its reuse cache; so is each person's share of
``person_points`` (moved by that person's velocity; the unattributed points, ``-1``, by none: the margin of an
unpredicted layer); ``unknown_points`` is one candidate as before. The candidate that allows the least robot
speed is acted on (:attr:`Evaluation.person` names it). What is kept per person is keyed on its id and dropped
when the id leaves the mesh, so no part velocity is measured across two people. A mesh without ``person`` is
one person, id 0, and is evaluated exactly as before the people existed.

**What is kept between evaluations, and why it is keyed on versions.** The monitor evaluates one camera
frame's human data at every robot state (100 Hz against ~30 Hz), so the evaluator keeps what depends on the
human data alone (the triangles' paddings and support masks, the closest vertex of a measured point, a
layer's last exact distance for reuse, the measured layers' history). The human inputs are immutable value
objects (:class:`HumanMesh`, :class:`MeshFaces`, :class:`PointLayer`): their arrays are private read-only
copies, and each object has a ``version`` unique in the process (a counter, never reused, unlike ``id()``
of a freed array), assigned when it is built, i.e. once per message. Those caches are keyed on the
versions: a hit costs an integer comparison, and a cached result can neither outlive its data (the key
names no memory address that a new array could take) nor go stale under it (the arrays cannot be written).
Hashing the content instead would cost ~0.1-0.4 ms per evaluation for a 13,718-vertex mesh, more than a
reused evaluation. The per-triangle part paddings also compare the parts' content (13,718 bytes), so that a
new message with the same parts keeps them. The evaluator owns the state machine it steps
(:class:`~rgbd_human_ssm.core.ssm.SSMMonitor`, given to its constructor): a caller that keeps one latch
across robot models (the node) builds each evaluator with its own long-lived monitor.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .contracts import (
    BODY_PARTS,
    UNATTRIBUTED,
    BodyPart,
    Support,
    decode_body_parts,
    decode_person,
    decode_support,
)
from .distance import DistanceResult, RobotGeometry
from .robot_model import CollisionShape
from .ssm import SSMMonitor, SSMOutput, allowed_speed, human_speed

__all__ = ["Evaluation", "HumanMesh", "MeshFaces", "PointLayer", "SeparationEvaluator"]

#: A body part's velocity is its displacement over about this long (s): the oldest kept mesh at most this old
#: (the T_r + T_s horizon over which S_h counts the person's travel; over one frame, the mesh's jitter of a few
#: cm would read as 0.5 m/s); none older than it, or only one mesh: no part velocity.
PART_VELOCITY_WINDOW = 0.3


@dataclass
class Evaluation:
    """One evaluation: the SSM output, the distance result (None without a person or on a fault), the
    closest link and body part, the human estimate's age (s), the layer and the person acted on.

    ``detail``: ``layer_distance_m`` {layer: m} (each layer's nearest person's distance), ``person_distance_m``
    {person id: m} (each person's nearest layer), ``mesh_seen`` (the nearest mesh's closest triangle was
    measured: margin ``Z_d_seen``; absent without support)."""

    out: SSMOutput
    result: DistanceResult | None = None
    closest_link: str = ""
    closest_body_part: str = ""
    human_age_s: float = float("nan")
    layer: str = "mesh"  # the layer that was closest (mesh, person_points, unknown_points)
    detail: dict[str, Any] = field(default_factory=dict)
    person: int | None = None  # the acted-on person's id; None: unknown occupancy, unattributed points, nobody


class _Candidate(NamedTuple):
    """One person's layer (or unknown occupancy) in an evaluation."""

    allowed: float  # the robot speed it allows (m/s)
    distance: float  # m
    layer: str  # mesh, person_points, unknown_points
    res: DistanceResult
    v_h: float | None  # the human speed toward the robot (m/s; None: not measured)
    v_r: float  # the robot's speed toward it (m/s)
    age: float  # s
    part: str  # the closest body part's label (measured, unknown for the points layers)
    z_d: float  # its margin (m), v_h age included where no velocity predicts it
    person: int | None  # its person's id (UNATTRIBUTED: a person's point no mesh explains; None: unknown)
    seen: bool | None = None  # a mesh's closest triangle was measured (None: no support)


#: The versions of the human inputs: unique in the process, increasing (``next`` is atomic under the GIL).
_VERSIONS = itertools.count(1)


def _next_version() -> int:
    return next(_VERSIONS)


def _read_only(a: ArrayLike, dtype: Any, shape: tuple[int | None, ...], what: str) -> NDArray[Any]:
    """A private read-only copy of ``a`` as ``dtype`` (C order); ValueError unless its shape is ``shape``
    (None: any length on that axis)."""
    out = np.array(a, dtype=dtype, order="C", copy=True)
    if out.ndim != len(shape) or any(n is not None and n != m for n, m in zip(shape, out.shape, strict=True)):
        raise ValueError(f"{what} must be {shape}, got {out.shape}")
    out.flags.writeable = False
    return out


@dataclass(frozen=True, eq=False)
class HumanMesh:
    """The people's meshes of one camera frame (``human/mesh``), immutable, with its own ``version``.

    Attributes:
        stamp_ns: the camera frame's stamp, ns.
        vertices: (V, 3) float64, world, m (read-only copy); V = 0: nobody in view.
        parts: (V,) int8 :class:`~rgbd_human_ssm.core.contracts.BodyPart` values
            (``contracts.decode_body_parts``), or None: no body parts.
        support: (V,) int8 :class:`~rgbd_human_ssm.core.contracts.Support` values (what the frame's depth
            said of each vertex), or None: no support (every triangle has the mesh's margin ``Z_d``).
        person: (V,) int32 track ids (``contracts.decode_person``: integers >= 0), each person's vertices one
            contiguous block (ValueError otherwise), or None: one person, id 0.
        version: unique in the process, assigned at construction: what the evaluator's caches are keyed on.
    """

    stamp_ns: int
    vertices: NDArray[np.float64]
    parts: NDArray[np.int8] | None = None
    support: NDArray[np.int8] | None = None
    person: NDArray[np.int32] | None = None
    version: int = field(default_factory=_next_version, init=False)
    #: (person id, first vertex, end) per block, in the mesh's order
    _runs: tuple[tuple[int, int, int], ...] = field(default=(), init=False, repr=False)
    _people: tuple[int, ...] = field(default=(), init=False, repr=False)

    def __post_init__(self) -> None:
        V = _read_only(self.vertices, np.float64, (None, 3), "vertices")
        object.__setattr__(self, "vertices", V)
        for name, values, decode in (
            ("parts", self.parts, decode_body_parts),
            ("support", self.support, decode_support),
        ):
            if values is not None:
                try:  # the contract's one rule for the values (on the values as given: no int8 wrap first)
                    decoded = decode(values)
                except ValueError as exc:
                    raise ValueError(f"{name}: {exc}") from exc
                object.__setattr__(self, name, _read_only(decoded, np.int8, (len(V),), name))
        runs: tuple[tuple[int, int, int], ...] = ((0, 0, len(V)),) if len(V) else ()
        if self.person is not None:
            pid = _read_only(decode_person(self.person), np.int32, (len(V),), "person")  # (ValueError: "person: ")
            object.__setattr__(self, "person", pid)
            cut = np.flatnonzero(pid[1:] != pid[:-1]) + 1
            starts, ends = np.concatenate([[0], cut]), np.concatenate([cut, [len(pid)]])
            ids = pid[starts] if len(pid) else pid[:0]
            uniq, counts = np.unique(ids, return_counts=True)
            if (counts > 1).any():
                dup = int(uniq[np.argmax(counts > 1)])
                raise ValueError(f"person: the vertices of person {dup} are not one contiguous block")
            runs = tuple((int(i), int(a), int(b)) for i, a, b in zip(ids, starts, ends, strict=True))
        object.__setattr__(self, "_runs", runs)
        object.__setattr__(self, "_people", tuple(r[0] for r in runs))

    @classmethod
    def nobody(cls, stamp_ns: int) -> HumanMesh:
        """An empty mesh: nobody in view at ``stamp_ns``."""
        return cls(stamp_ns, np.zeros((0, 3)))

    @property
    def people(self) -> tuple[int, ...]:
        """The people's ids, in the mesh's order (``(0,)`` for a mesh without ``person``; ``()``: nobody)."""
        return self._people

    def blocks(self, n_vertices: int) -> tuple[tuple[int, slice], ...]:
        """Each person's (id, slice of :attr:`vertices`), in the mesh's order, for triangles that index
        ``n_vertices`` vertices of a person (``MeshFaces.n_vertices``).

        Raises:
            ValueError: a person's block has fewer vertices than that (the faces would index another person's
                or beyond the mesh)."""
        for pid, a, b in self._runs:
            if b - a < n_vertices:
                if self.person is None:
                    raise ValueError(f"the faces index {n_vertices} vertices, the mesh has {b - a}")
                raise ValueError(f"person {pid} has {b - a} vertices, the faces index {n_vertices}")
        return tuple((pid, slice(a, b)) for pid, a, b in self._runs)


@dataclass(frozen=True, eq=False)
class MeshFaces:
    """The body mesh's triangles (``human/faces``), immutable, with its own ``version``.

    Attributes:
        faces: (F, 3) int64 vertex indices (read-only copy), F >= 1, all >= 0.
        n_vertices: the vertices they index (``faces.max() + 1``).
        version: unique in the process, assigned at construction.
    """

    faces: NDArray[np.int64]
    n_vertices: int = field(init=False)
    version: int = field(default_factory=_next_version, init=False)

    def __post_init__(self) -> None:
        F = _read_only(self.faces, np.int64, (None, 3), "faces")
        if len(F) == 0 or F.min() < 0:
            raise ValueError("faces must be a non-empty (F, 3) array of vertex indices >= 0")
        object.__setattr__(self, "faces", F)
        object.__setattr__(self, "n_vertices", int(F.max()) + 1)


@dataclass(frozen=True, eq=False)
class PointLayer:
    """One measured layer of one camera frame (``human/points``, ``scene/unknown_points``), immutable.

    Attributes:
        stamp_ns: the camera frame's stamp, ns.
        points: (N, 3) float64, world, m (read-only copy).
        rays: (N, 3) float64 unit viewing directions camera -> point (read-only copy).
        person: (N,) int32: the person whose mesh explains each point, or ``contracts.UNATTRIBUTED`` (-1; a
            person's point no mesh explains), validated by ``contracts.decode_person``; None: the points of the
            mesh's one person (unattributed when the mesh has several). Only ``person_points`` reads it.
        version: unique in the process, assigned at construction.
    """

    stamp_ns: int
    points: NDArray[np.float64]
    rays: NDArray[np.float64]
    person: NDArray[np.int32] | None = None
    version: int = field(default_factory=_next_version, init=False)

    def __post_init__(self) -> None:
        P = _read_only(self.points, np.float64, (None, 3), "points")
        object.__setattr__(self, "points", P)
        object.__setattr__(self, "rays", _read_only(self.rays, np.float64, (len(P), 3), "rays"))
        if self.person is not None:
            pid = decode_person(self.person, allow_unattributed=True)
            object.__setattr__(self, "person", _read_only(pid, np.int32, (len(P),), "person"))


#: A cache slot: a layer's name (one candidate: unknown occupancy, a person_points layer without ``person``) or
#: (layer, person id) for a person's own candidate.
_Slot = str | tuple[str, int]


class SeparationEvaluator:
    """Distance + SSM for one robot: the robot's ``shapes``, the state machine ``monitor`` it steps (its
    ``p`` are the SSM parameters; the evaluator owns it from here on), ``link_padding`` / ``part_padding``:
    name -> m (body parts by :attr:`BodyPart.label`), ``reuse_tolerance`` m (see :meth:`_reusable`).
    What it keeps between evaluations: the module docstring."""

    def __init__(
        self,
        shapes: list[CollisionShape],
        monitor: SSMMonitor,
        link_padding: dict[str, float] | None = None,
        part_padding: dict[str, float] | None = None,
        reuse_tolerance: float = 0.0,
    ) -> None:
        monitor.p.validate()
        if not (np.isfinite(reuse_tolerance) and 0.0 <= reuse_tolerance <= 0.2):
            raise ValueError(f"reuse_tolerance must be within [0, 0.2] m, got {reuse_tolerance}")
        unknown = sorted(set(part_padding or {}) - set(BODY_PARTS))
        if unknown:
            raise ValueError(f"unknown body parts {unknown} (known: {', '.join(BODY_PARTS)})")
        self.geometry = RobotGeometry(shapes)
        self.links = [s.link for s in shapes]
        self.shape_pad = np.array([(link_padding or {}).get(link, 0.0) for link in self.links])
        self.part_pad = np.array([(part_padding or {}).get(part.label, 0.0) for part in BodyPart])  # (14,) m
        self.monitor = monitor
        # per person id: (stamp ns, its vertices) of the last 0.3 s (the body parts' velocities)
        self._meshes: dict[int, list[tuple[int, NDArray[np.float64]]]] = {}
        self._people_of = 0  # the version of the mesh whose people the per-person state was last pruned to
        # a layer's last exact distance is reused, lowered by how far the robot (and the predicted person) can
        # have moved since, while that is at most reuse_tolerance (m; 0: every evaluation exact)
        self.reuse_tolerance = float(reuse_tolerance)
        self._radius = np.array([sh.bounding_radius() for sh in shapes], dtype=np.float64) * (1 + 1e-9) + 1e-12
        self._exact: dict[_Slot, tuple[Any, ...]] = {}  # slot -> (key, poses, shift, (result, extra))
        self.reused = 0  # evaluations (per candidate) answered from a bound rather than an exact distance
        self._clouds: dict[_Slot, list[tuple[Any, ...]]] = {}  # slot -> [(PointLayer, poses, d, v)] kept
        # person_points split by person, per layer name: (layer version, ((id, slot, its PointLayer), ...))
        self._split: dict[str, tuple[int, tuple[tuple[int, _Slot, PointLayer], ...]]] = {}
        # (faces version, parts (V,) int8, (F,) m): the body parts' paddings per triangle
        self._face_pad: tuple[int, NDArray[np.int8], NDArray[np.float64]] | None = None
        # per person: ((mesh, faces) versions, (mask or None, seen)): the triangles that count and those measured
        self._support_of: dict[int, tuple[tuple[int, int], tuple[NDArray[np.bool_] | None, NDArray[np.bool_]]]] = {}
        self._nearest_of: dict[int, tuple[int, NDArray[np.float64], int, float]] = {}  # id -> (mesh version, q, k, d2)
        # ((mesh, faces) versions, the velocity object, {id: vertices}, {id: velocity}): the last mesh's people
        self._people_in: tuple[tuple[int, int], Any, dict[int, slice], dict[int, NDArray[np.float64]]] | None = None

    def evaluate(
        self,
        now_s: float,
        robot: tuple[int, NDArray[np.float64]],
        prev_robot: tuple[int, NDArray[np.float64]] | None,
        mesh: HumanMesh | None,
        faces: MeshFaces | None,
        velocity: tuple[int, NDArray[np.float64] | Mapping[int, NDArray[np.float64]]] | None = None,
        fault: str | None = None,
        points: dict[str, PointLayer] | None = None,
    ) -> Evaluation:
        """Evaluate at ``now_s`` (the caller's monotonic or bag clock, s). ``robot`` / ``prev_robot``: (stamp
        ns, shape poses (S, 4, 4) world). ``mesh`` None or with no vertices: nobody in view (safe, unless a
        points layer has points); ``faces``: the triangles of one person's block of it; ``velocity``: (stamp
        ns, velocities m/s world), used when it is the mesh's frame's: ``{person id: (3,)}`` (a person absent
        from it has no trusted velocity), or one (3,) for a mesh of one person (ValueError with more).
        ``fault``: stop with that reason.

        Every person of the mesh is a candidate (:meth:`HumanMesh.blocks`; ValueError for a block smaller than
        the faces index), with its own velocity. ``points``: the measured layers by name: ``person_points``
        (the people's foreground pixels; each person's share moves with that person's velocity, the
        unattributed ones with none) and ``unknown_points`` (foreground no person explains: a person at the
        unknown speed). Each layer gives its distance (the points with ``body_thickness`` of occupied space
        behind each along its ray) and its own margin (``Z_d``, ``Z_d_points``, ``Z_d_unknown``, plus ``v_h
        age`` where the layer is not predicted by a velocity); the candidate (person and layer) that allows the
        least speed is the one the monitor acts on (ties: the nearer).

        The mesh's ``support`` (what the depth said of each vertex, :class:`~.contracts.Support`): a triangle
        the camera saw through at all three corners is not there and is left out (unless that is all of its
        person's); one measured at all three corners has the measured surface's margin ``Z_d_seen``; the rest
        (hidden, unmeasured) the mesh's ``Z_d``. None: every triangle ``Z_d``."""
        if fault is not None:
            return Evaluation(self.monitor.step(now_s, fault=fault))
        st_robot, T = robot
        cands: list[_Candidate] = []
        has_mesh = mesh is not None and len(mesh.vertices) > 0
        if mesh is not None and mesh.version != self._people_of:
            self._forget(mesh.people)  # the people who left the mesh take their history with them
            self._people_of = mesh.version
        blocks: dict[int, slice] = {}
        vels: dict[int, NDArray[np.float64]] = {}
        mesh_stamp: int | None = None  # the stamp of the mesh with people in it
        if has_mesh:
            assert mesh is not None
            if faces is None:
                return Evaluation(self.monitor.step(now_s, fault="human/mesh without human/faces"))
            blocks, vels = self._people_inputs(mesh, faces, velocity)
            mesh_stamp = mesh.stamp_ns
            age = max(0.0, (st_robot - mesh.stamp_ns) * 1e-9)
            whole = len(blocks) == 1
            for pid, sl in blocks.items():
                cands.append(
                    self._mesh_candidate(pid, sl, whole, mesh, faces, vels.get(pid), age, T, prev_robot, st_robot)
                )
        for name, layer in (points or {}).items():
            if len(layer.points) == 0:
                continue
            age = max(0.0, (st_robot - layer.stamp_ns) * 1e-9)
            # the person's points move with that person's velocity of the same frame
            same_frame = name == "person_points" and layer.stamp_ns == mesh_stamp
            for pid, slot, share in self._shares(name, layer, mesh if has_mesh else None):
                v = vels.get(pid) if same_frame and pid is not None else None
                cands.append(
                    self._points_candidate(name, slot, pid, share, v, age, T, prev_robot, st_robot, mesh, blocks)
                )
        if not cands:
            return Evaluation(self.monitor.step(now_s, no_person=True))
        best = min(cands, key=lambda c: (c.allowed, c.distance))  # the least robot speed (ties: the nearer)
        res = best.res
        out = self.monitor.step(
            now_s, distance=res.distance, v_h_toward=best.v_h, v_r_toward=best.v_r, age=best.age, z_d=best.z_d
        )
        per_layer: dict[str, float] = {}  # each layer's nearest person's distance (m), for the accounting
        per_person: dict[int, float] = {}  # each person's nearest layer's distance (m)
        nearest_mesh: _Candidate | None = None
        for c in cands:
            if c.layer not in per_layer or c.distance < per_layer[c.layer]:
                per_layer[c.layer] = c.distance
                if c.layer == "mesh":
                    nearest_mesh = c
            if (
                c.person is not None
                and c.person >= 0
                and (c.person not in per_person or c.distance < per_person[c.person])
            ):
                per_person[c.person] = c.distance
        detail: dict[str, Any] = {"layer_distance_m": per_layer, "person_distance_m": per_person}
        if nearest_mesh is not None and nearest_mesh.seen is not None:
            detail["mesh_seen"] = nearest_mesh.seen  # the mesh's closest triangle was measured (Z_d_seen)
        person = best.person if best.person is not None and best.person >= 0 else None
        return Evaluation(out, res, self.links[res.shape_index], best.part, best.age, best.layer, detail, person)

    def _people_inputs(
        self,
        mesh: HumanMesh,
        faces: MeshFaces,
        velocity: tuple[int, NDArray[np.float64] | Mapping[int, NDArray[np.float64]]] | None,
    ) -> tuple[dict[int, slice], dict[int, NDArray[np.float64]]]:
        """The mesh's people ({id: its vertices}, :meth:`HumanMesh.blocks`) and their trusted velocities ((3,)
        m/s world by id, of the mesh's frame: none of another stamp, a new track has none yet), kept while the
        mesh, the faces and the velocity object stay the same (the monitor evaluates them at every robot
        state)."""
        last = self._people_in
        if last is not None and last[0] == (mesh.version, faces.version) and last[1] is velocity:
            return last[2], last[3]
        blocks = dict(mesh.blocks(faces.n_vertices))
        vels: dict[int, NDArray[np.float64]] = {}
        if velocity is not None:
            st, v = velocity
            if isinstance(v, np.ndarray) or not isinstance(v, Mapping):  # one (3,): the mesh's one person's
                people = mesh.people
                if len(people) != 1:
                    raise ValueError(f"one velocity for a mesh of {len(people)} people: give {{person id: velocity}}")
                v = {people[0]: v}
            if st == mesh.stamp_ns:
                vels = {int(k): np.asarray(x, dtype=np.float64).reshape(3) for k, x in v.items()}
        self._people_in = ((mesh.version, faces.version), velocity, blocks, vels)
        return blocks, vels

    def _shares(
        self, name: str, layer: PointLayer, mesh: HumanMesh | None
    ) -> tuple[tuple[int | None, _Slot, PointLayer], ...]:
        """A layer's candidates: (person id, cache slot, its points). ``person_points`` with a ``person`` field:
        one per person (and one for the unattributed points, id -1), split once per message; without it: all
        of them the mesh's one person's (unattributed with several or none). Any other layer: one, no person."""
        if name != "person_points":
            return ((None, name, layer),)
        if layer.person is None:
            people = mesh.people if mesh is not None else ()
            return ((people[0] if len(people) == 1 else UNATTRIBUTED, name, layer),)
        last = self._split.get(name)
        if last is None or last[0] != layer.version:
            ids = layer.person
            shares = []
            for pid in np.unique(ids).tolist():
                m = ids == pid
                shares.append((int(pid), (name, int(pid)), PointLayer(layer.stamp_ns, layer.points[m], layer.rays[m])))
            last = self._split[name] = (layer.version, tuple(shares))
        return last[1]

    def _forget(self, people: tuple[int, ...]) -> None:
        """Drop what is kept of the people not in ``people`` (their meshes, clouds, caches)."""
        keep = set(people)

        def gone(slot: _Slot) -> bool:
            return isinstance(slot, tuple) and slot[1] >= 0 and slot[1] not in keep

        for d in (self._meshes, self._support_of, self._nearest_of):
            for pid in [k for k in d if k not in keep]:
                del d[pid]
        for slots in (self._exact, self._clouds):
            for slot in [k for k in slots if gone(k)]:
                del slots[slot]

    def _mesh_candidate(
        self,
        pid: int,
        sl: slice,
        whole: bool,
        mesh: HumanMesh,
        faces: MeshFaces,
        vel: NDArray[np.float64] | None,
        age: float,
        T: NDArray[np.float64],
        prev_robot: tuple[int, NDArray[np.float64]] | None,
        st_robot: int,
    ) -> _Candidate:
        """Person ``pid``'s mesh (vertices ``sl`` of ``mesh``; ``whole``: all of them) as a candidate: its exact
        distance (or the reused bound), moved by its velocity ``vel`` (m/s, None: not predicted) over ``age``
        s; its closest body part and that part's velocity from the person's kept meshes."""
        p = self.monitor.p
        V = mesh.vertices if whole else mesh.vertices[sl]
        parts = mesh.parts if whole or mesh.parts is None else mesh.parts[sl]
        F = faces.faces
        shift = None if vel is None else vel * age  # the mesh predicted to the robot state's time
        rkey = (("mesh", pid), mesh.version, faces.version)
        shift_v = np.zeros(3) if shift is None else shift
        hit = self._reusable(rkey, T, shift_v)
        if hit is not None:
            res, (z_d_mesh, part, seen_closest) = hit
        else:
            part_face_pad = None  # (F,) the body parts' paddings per triangle (m); only an exact distance needs it
            if parts is not None and self.part_pad.any():
                part_face_pad = self._part_face_pad(parts, faces)
            face_pad, face_mask, seen, z_d_mesh = part_face_pad, None, None, p.Z_d
            if mesh.support is not None:
                face_mask, seen_faces = self._support_faces(pid, sl, whole, mesh, faces)
                if p.Z_d_seen < p.Z_d:  # measured triangles: the smaller margin, the rest padded by the gap
                    seen, z_d_mesh = seen_faces, p.Z_d_seen
                    extra = np.where(seen, 0.0, p.Z_d - p.Z_d_seen)
                    face_pad = extra if face_pad is None else face_pad + extra
            res = self.geometry.distance(V, F, T, self.shape_pad, face_pad, face_mask, shift)
            seen_closest = bool(seen[res.face_index]) if seen is not None and res.face_index >= 0 else None
            if seen is not None and res.face_index >= 0 and not seen[res.face_index]:
                # a hidden triangle: its distance without the margin difference, and the mesh's own margin
                pad = self.shape_pad[res.shape_index] + (
                    part_face_pad[res.face_index] if part_face_pad is not None else 0.0
                )
                gap = float(np.linalg.norm(res.point_human - res.point_robot))
                d = max(0.0, gap - pad) if res.distance > 0 else 0.0
                res = replace(res, distance=d)
                z_d_mesh = p.Z_d
            # the closest triangle's body part (its first vertex's), decoded into a BodyPart
            part = (
                BodyPart(int(parts[F[res.face_index, 0]])).label
                if parts is not None and res.face_index >= 0
                else "unknown"
            )
            self._store(rkey, T, shift_v, res, (z_d_mesh, part, seen_closest))
        self._remember_mesh(pid, mesh.stamp_ns, V)
        v_part = self._part_velocity(pid, F[res.face_index]) if res.face_index >= 0 else None
        return self._candidate(
            "mesh", res, vel, age, z_d_mesh, T, prev_robot, st_robot, part, v_part, None, pid, seen_closest
        )

    def _points_candidate(
        self,
        name: str,
        slot: _Slot,
        pid: int | None,
        layer: PointLayer,
        v: NDArray[np.float64] | None,
        age: float,
        T: NDArray[np.float64],
        prev_robot: tuple[int, NDArray[np.float64]] | None,
        st_robot: int,
        mesh: HumanMesh | None,
        blocks: dict[int, slice],
    ) -> _Candidate:
        """A measured layer's candidate (its points ``layer``; person ``pid``'s share for ``person_points``),
        moved by the person's velocity ``v`` while its own mesh explains its closest point."""
        p = self.monitor.p
        P, rays = layer.points, layer.rays
        shift_p = v * age if v is not None else np.zeros(3)
        rkey = (slot, layer.version)
        hit = self._reusable(rkey, T, shift_p)
        unshifted = None  # this cloud's exact distance to the robot as it stands, when computed here
        if hit is not None:
            res, measured = hit
        else:
            r = self.geometry.points_distance(P + shift_p, T, self.shape_pad, rays, p.body_thickness)
            res = DistanceResult(r.distance, r.point, r.point_robot, r.shape_index, -1, 0)
            measured = P[r.point_index]  # the measured point whose hidden segment was closest (frame time)
            self._store(rkey, T, shift_p, res, measured)
            if not shift_p.any():
                unshifted = r.distance
        v_meas = self._approach(slot, layer, T, unshifted)
        z_d = p.Z_d_points if name == "person_points" else p.Z_d_unknown
        part = "unknown" if name == "unknown_points" else "measured"
        v_part = None
        if v is not None:  # the body part of its person nearest the measured point, its velocity
            sl = blocks.get(pid) if pid is not None else None
            if sl is None or mesh is None or pid is None:  # no mesh of its own explains it
                v = None
            else:
                k, d2k = self._nearest_vertex(pid, sl, mesh, measured)
                if d2k > p.points_explained**2:  # its mesh does not explain it: neither its velocity nor parts
                    v = None
                else:
                    v_part = self._part_velocity(pid, np.array([k]))
        return self._candidate(name, res, v, age, z_d, T, prev_robot, st_robot, part, v_part, v_meas, pid)

    def _nearest_vertex(self, pid: int, sl: slice, mesh: HumanMesh, q: NDArray[np.float64]) -> tuple[int, float]:
        """The vertex of person ``pid``'s block ``sl`` of ``mesh`` nearest point ``q`` (3,) world m (its index in
        the block) and its squared distance (m²), kept while both stay the same (the mesh's version, ``q``'s
        value: the monitor evaluates one mesh and cloud at every robot state)."""
        last = self._nearest_of.get(pid)
        if last is not None and last[0] == mesh.version and np.array_equal(last[1], q):
            return last[2], last[3]
        d2 = np.sum((mesh.vertices[sl] - q) ** 2, axis=1)
        k = int(np.argmin(d2))
        self._nearest_of[pid] = (mesh.version, q.copy(), k, float(d2[k]))
        return k, float(d2[k])

    def _part_face_pad(self, parts: NDArray[np.int8], faces: MeshFaces) -> NDArray[np.float64]:
        """(F,) m: each triangle's body-part padding (the largest of its corners' parts'), kept while the
        faces (their version) and the parts (their content: each message decodes its own, the same for one
        body model and for every person of it) stay the same."""
        last = self._face_pad
        if last is None or last[0] != faces.version or not np.array_equal(last[1], parts):
            last = self._face_pad = (faces.version, parts, self.part_pad[parts][faces.faces].max(axis=1))
        return last[2]

    def _approach(
        self,
        slot: _Slot,
        layer: PointLayer,
        T: NDArray[np.float64],
        d_now: float | None = None,
    ) -> float | None:
        """The measured cloud's own approach speed toward the robot (m/s, positive = closer), from the clouds
        of its ``slot`` (its layer, or one person's share of it) of the last ``PART_VELOCITY_WINDOW`` s: the
        oldest kept cloud's distance to the robot as it stood then, minus this cloud's distance to that same
        robot pose, over the time between them (the robot's own motion left out; measured, whatever the
        fitted mesh says). None without an older cloud in the window. Computed once per cloud (two more
        distances, one when ``d_now``, the cloud's exact distance at ``T``, is given), kept for its
        evaluations (keyed on the cloud's version)."""
        hist = self._clouds.setdefault(slot, [])
        if hist and hist[-1][0].version == layer.version:
            return hist[-1][3]
        p = self.monitor.p
        stamp_ns, P, rays = layer.stamp_ns, layer.points, layer.rays
        if hist and stamp_ns <= hist[-1][0].stamp_ns:
            hist.clear()  # a clock reset
        while hist and (stamp_ns - hist[0][0].stamp_ns) * 1e-9 > PART_VELOCITY_WINDOW:
            hist.pop(0)
        if d_now is None:
            d_now = self.geometry.points_distance(P, T, self.shape_pad, rays, p.body_thickness).distance
        v = None
        if hist:
            old, T0, d0, _ = hist[0]
            d1 = self.geometry.points_distance(P, T0, self.shape_pad, rays, p.body_thickness).distance
            v = (d0 - d1) / ((stamp_ns - old.stamp_ns) * 1e-9)
        hist.append((layer, T.copy(), d_now, v))
        return v

    def _reusable(
        self, key: tuple[Any, ...], T: NDArray[np.float64], shift: NDArray[np.float64]
    ) -> tuple[DistanceResult, Any] | None:
        """The candidate's last exact result for the same data (``key``), lowered by a bound on how far any
        robot surface point and the predicted person have moved since: for a shape within radius r of its
        origin, ``|t - t0| + ||R - R0||_F r``; the largest over the shapes plus ``|shift - shift0|``. Every
        distance of the candidate then is at least the old minimum minus that, so the result never exceeds the
        exact one (its points follow: the robot point with its shape, the person point by the shift). None when
        the data changed (``key``: the candidate's slot and its inputs' versions), the bound exceeds
        ``reuse_tolerance``, or reuse is off."""
        if self.reuse_tolerance <= 0.0:
            return None
        last = self._exact.get(key[0])
        if last is None or last[0] != key:
            return None
        _, T0, shift0, (res0, extra) = last
        move = np.linalg.norm(T[:, :3, 3] - T0[:, :3, 3], axis=1)
        move += np.linalg.norm(T[:, :3, :3] - T0[:, :3, :3], axis=(1, 2)) * self._radius
        bound = float(move.max(initial=0.0)) + float(np.linalg.norm(shift - shift0))
        if bound > self.reuse_tolerance:
            return None
        k = res0.shape_index
        local = np.linalg.solve(T0[k], np.append(res0.point_robot, 1.0))
        res = replace(
            res0,
            distance=max(0.0, res0.distance - bound),
            point_robot=(T[k] @ local)[:3],
            point_human=res0.point_human + (shift - shift0),
            candidates=0,
        )
        self.reused += 1
        return res, extra

    def _store(
        self,
        key: tuple[Any, ...],
        T: NDArray[np.float64],
        shift: NDArray[np.float64],
        res: DistanceResult,
        extra: Any,
    ) -> None:
        """Remember a candidate's exact result under ``key`` (its slot, then its inputs' versions)."""
        if self.reuse_tolerance > 0.0:
            self._exact[key[0]] = (key, T.copy(), shift.copy(), (res, extra))

    def _support_faces(
        self, pid: int, sl: slice, whole: bool, mesh: HumanMesh, faces: MeshFaces
    ) -> tuple[NDArray[np.bool_] | None, NDArray[np.bool_]]:
        """Person ``pid``'s (vertices ``sl``) triangles that count ((F,) bool; None: all; those seen through at
        all three corners do not, unless all are) and those measured at all three corners ((F,) bool), for this
        mesh (kept while its and the faces' versions are: the monitor evaluates one mesh at every robot
        state)."""
        key = (mesh.version, faces.version)
        last = self._support_of.get(pid)
        if last is None or last[0] != key:
            assert mesh.support is not None
            sf = (mesh.support if whole else mesh.support[sl])[faces.faces]
            free = (sf == Support.FREE).all(axis=1)
            mask = None if free.all() or not free.any() else ~free
            last = self._support_of[pid] = (key, (mask, (sf == Support.SEEN).all(axis=1)))
        return last[1]

    def _remember_mesh(self, pid: int, stamp_ns: int, V: NDArray[np.float64]) -> None:
        """Keep person ``pid``'s meshes of the last ``PART_VELOCITY_WINDOW`` s, one per stamp (as published)."""
        hist = self._meshes.setdefault(pid, [])
        if hist and hist[-1][0] == stamp_ns:
            return
        if hist and (stamp_ns < hist[-1][0] or V.shape != hist[-1][1].shape):
            hist.clear()  # a clock reset, another body model
        hist.append((stamp_ns, V))
        while len(hist) > 2 and (stamp_ns - hist[0][0]) * 1e-9 > PART_VELOCITY_WINDOW:
            hist.pop(0)

    def _part_velocity(self, pid: int, vertices: NDArray[np.int64]) -> NDArray[np.float64] | None:
        """The mean velocity (m/s, world) of these vertices of person ``pid``'s mesh from its oldest kept mesh
        (at most ``PART_VELOCITY_WINDOW`` s old) to the newest; None without two such meshes."""
        hist = self._meshes.get(pid)
        if hist is None or len(hist) < 2:
            return None
        (s0, V0), (s1, V1) = hist[0], hist[-1]
        dt = (s1 - s0) * 1e-9
        if not (0 < dt <= PART_VELOCITY_WINDOW + 1e-6):
            return None
        return np.mean(V1[vertices] - V0[vertices], axis=0) / dt

    def _candidate(
        self,
        layer: str,
        res: DistanceResult,
        vel: NDArray[np.float64] | None,
        age: float,
        z_d: float,
        T: NDArray[np.float64],
        prev_robot: tuple[int, NDArray[np.float64]] | None,
        st_robot: int,
        part: str,
        v_part: NDArray[np.float64] | None = None,
        v_measured: float | None = None,
        person: int | None = None,
        seen: bool | None = None,
    ) -> _Candidate:
        """One candidate (:class:`_Candidate`); its margin is ``z_d`` plus ``v_h age`` when no velocity predicts
        it. The human speed is the person's velocity toward the robot, or the closest body part's (``v_part``,
        from the person's kept meshes: a swinging hand moves faster than the body) when that is larger, or the
        measured layer's own approach (``v_measured``, m/s) when that is larger still. Without a velocity (no
        trusted track, or a measured point its mesh does not explain) the person's points move at their
        measured approach alone, unknown occupancy at no less than the unknown speed; with neither, the
        unknown speed."""
        p = self.monitor.p
        n = res.point_human - res.point_robot
        norm = float(np.linalg.norm(n))
        n = n / norm if norm > 1e-9 else np.zeros(3)
        v_h = None if vel is None else (float(-(vel @ n)) if norm > 1e-9 else float(np.linalg.norm(vel)))
        if v_part is not None and norm > 1e-9:
            v_h = max(p.v_h_unknown if v_h is None else v_h, float(-(v_part @ n)))
        if v_measured is not None:  # the measured surface's own approach (points layers)
            if v_h is not None:
                v_h = max(v_h, v_measured)
            elif layer == "person_points":  # the person's own surface, its speed measured: no mesh needed
                v_h = v_measured
            else:  # unknown occupancy: at least the unknown speed, as commercial 3D SSM systems treat it
                v_h = max(p.v_h_unknown, v_measured)
        v_used = human_speed(v_h, p)
        if vel is None:
            z_d += v_used * age  # not predicted: the person may have come this much closer since the frame
        v_r = 0.0
        if prev_robot is not None and norm > 1e-9:
            dt = (st_robot - prev_robot[0]) * 1e-9
            if 0 < dt < 1.0:
                k = res.shape_index
                local = np.linalg.inv(T[k]) @ np.append(res.point_robot, 1.0)
                prev = prev_robot[1][k] @ local
                v_r = max(0.0, float(((res.point_robot - prev[:3]) / dt) @ n))
        allowed = allowed_speed(res.distance, v_used, p, age, z_d)
        return _Candidate(allowed, res.distance, layer, res, v_h, v_r, age, part, z_d, person, seen)
