# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Mesh recovery of every person in view (ROS-free): detections, tracks, one :class:`MeshRecovery` per track.

Per frame:

1. The pose network finds every person (``detect_all``: :class:`~.multi_pose.BlazePoseMulti`; a single-person
   network, ``detect`` only, gives at most one).
2. With a :class:`~.depth_scene.DepthScene`, the frame's depth is explained once, with the union of the people's
   masks (the robot's pixels, the learned background, the foreground). With a learned background, foreground
   that no mask explains and that is tall enough to be a person is looked at again
   (``SceneSegmentation.foreground_regions``, the network's ``detect_in``): a person the detector missed or
   merged with a neighbour is found there. Then a placed track that none of the detections matches is looked
   for where its position filter predicts it (one landmark pass, ``detect_in``, in an upright person's box
   there, tighter than a detection's region so that the person it is centred on fills it): a person the
   detector lost while they stand partly behind another is found in their own place. Such a result counts only
   when its measured position is that track's (within ``gate``, nearer to it than to any other track's). The
   frame is explained again with the masks of whom the searches found.
3. Each detection gets a rough 3D position (camera optical frame, m: the median of its fit keypoints' depth,
   back-projected, inside its own mask) and a 2D box (its visible keypoints); they are assigned to the live
   tracks by the Hungarian algorithm on 3D distance and image overlap (:mod:`.tracking`, which states the
   rules of a track's birth, death and re-identification).
4. Each live track runs its own :class:`~.mesh_recovery.MeshRecovery` on its detection (or none: it coasts
   up to ``max_gap``, then dies): its own filters (position, pose, shape), gap handling, velocity, girth and
   the single-person rules (a new detection the depth refutes is nobody; a detected person who cannot be
   placed is withheld).
5. The measured clouds are explained by all the meshes at once (:func:`~.mesh_recovery.explain_by_meshes`):
   unknown foreground near a person's mesh is that person's, and every person point is attributed to the
   nearest person (``SceneSegmentation.person_track``).
6. The frame is withheld (nothing may go out: the monitor's human data goes stale and it stops) when any live
   track is withheld, or when a track died inside the image and has not been re-identified or accounted for
   (a person hidden or missed, not seen leaving: :mod:`.tracking`), or in skeleton mode with anyone in view.

Frames: camera optical frame (x right, y down, z forward) and ``world``; metres, seconds, nanosecond stamps.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from .body_model import AnnyBody
from .camera import CameraIntrinsics
from .depth_scene import DepthScene, ForegroundRegion, SceneSegmentation
from .keypoint_depth import sample_keypoint_depth
from .mesh_recovery import (
    COCO_FROM_BLAZEPOSE,
    FIT_KEYPOINTS,
    HumanEstimate,
    MeshRecovery,
    MeshRecoveryConfig,
    explain_by_meshes,
    refuted_by_depth,
)
from .multi_pose import same_person
from .pose_network import PoseDetection, PoseNetwork
from .tracking import Track, TrackerConfig, TrackRegistry, assign, assignment_cost

__all__ = [
    "FrameEstimate",
    "MultiMeshRecovery",
    "MultiPoseNetwork",
    "detection_anchor",
    "standing_box",
    "SAME_PLACE",
    "SEEN_THROUGH",
    "track_owns",
    "upright_box",
]


class MultiPoseNetwork(Protocol):
    """A pose estimator that finds every person of an (H, W, 3) uint8 RGB image."""

    def detect_all(self, rgb: NDArray[np.uint8]) -> list[PoseDetection]: ...

    def close(self) -> None: ...


@dataclass
class FrameEstimate:
    """One frame's people.

    Attributes:
        stamp_ns: the frame's stamp.
        people: (track id, estimate) of every live track, in id order; those with ``est.vertices`` (mesh
            mode) or ``est.keypoints`` are placed (tracked, tracked_2d or predicted).
        scene: the measured layers explained by all the meshes (with a depth scene), else None.
        withheld: why nothing may go out for this frame ("" = it may); names the person.
        detections: people the network found; refuted: of them, new ones the depth refuted.
        found_in_foreground: of the detections, those found in unexplained foreground (not by the detector).
        found_at_tracks: of the detections, those found where a placed track that no other detection matched
            was predicted (not by the detector, nor in the foreground).
        born, died, reidentified: track ids that started, ended, or came back this frame.
        accounted: (ghost id, track id): people lost inside the image that a track born since can be.
        timings_ms: network, search_tracks (the landmark passes at unmatched tracks), scene, fit (all people),
            total.
    """

    stamp_ns: int
    people: list[tuple[int, HumanEstimate]] = field(default_factory=list)
    scene: SceneSegmentation | None = None
    withheld: str = ""
    detections: int = 0
    refuted: int = 0
    found_in_foreground: int = 0
    found_at_tracks: int = 0
    born: list[int] = field(default_factory=list)
    died: list[int] = field(default_factory=list)
    reidentified: list[int] = field(default_factory=list)
    accounted: list[tuple[int, int]] = field(default_factory=list)
    timings_ms: dict[str, float] = field(default_factory=dict)

    @property
    def placed(self) -> list[tuple[int, HumanEstimate]]:
        """The people with a mesh (mesh mode) or keypoints (skeleton mode) this frame, in id order."""
        return [(i, e) for i, e in self.people if e.vertices is not None or e.keypoints is not None]

    @property
    def status(self) -> str:
        """The least settled person's status (lost, predicted, tracked_2d, tracked), or no_person."""
        states = [e.status for _, e in self.people]
        return min(states, key=lambda x: STATUS_ORDER.index(x) if x in STATUS_ORDER else 0) if states else "no_person"

    def mesh_arrays(
        self, parts: NDArray[np.int8]
    ) -> tuple[NDArray[np.float64], NDArray[np.int8], NDArray[np.int8] | None, NDArray[np.int32]] | None:
        """The people with a mesh as ``human/mesh`` holds them: (P V, 3) world vertices, every person's block in
        id order; their body parts (``parts`` (V,) tiled); their support (None unless every person has it);
        their track ids (P V,). None: nobody with a mesh."""
        meshes = [(i, e) for i, e in self.placed if e.vertices is not None]
        if not meshes:
            return None
        V = np.concatenate([e.vertices for _, e in meshes])  # type: ignore[misc]
        sup = None
        if all(e.support is not None for _, e in meshes):
            sup = np.concatenate([e.support for _, e in meshes])  # type: ignore[misc]
        who = np.repeat(np.array([i for i, _ in meshes], dtype=np.int32), len(parts))
        return V, np.tile(parts, len(meshes)), sup, who


#: Per-person statuses, least settled first (``FrameEstimate.status``).
STATUS_ORDER = ("lost", "predicted", "tracked_2d", "tracked")
_FIT_BP = [COCO_FROM_BLAZEPOSE[n] for n in FIT_KEYPOINTS]


def detection_anchor(
    det: PoseDetection,
    depth_m: NDArray[np.float32],
    camera: CameraIntrinsics,
    cfg: MeshRecoveryConfig,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """A detection's rough 3D position (3,) in the camera optical frame, m (the median of its visible fit
    keypoints' depth points, sampled inside its own mask; NaN without any) and its 2D box (u0, v0, u1, v1)
    pixels (of the visible keypoints; all of them when none is visible)."""
    uv = det.keypoints_2d[_FIT_BP]
    vis = det.visibility[_FIT_BP] >= cfg.min_visibility
    mask = det.mask > cfg.mask_threshold if det.mask is not None else None
    kd = sample_keypoint_depth(depth_m, uv, camera, mask, cfg.window, cfg.depth_range, keypoint_valid=vis)
    ok = kd.valid & vis
    pos = np.median(kd.points[ok], axis=0) if ok.any() else np.full(3, np.nan)
    pts = det.keypoints_2d[det.visibility >= cfg.min_visibility]
    if len(pts) < 2:
        pts = det.keypoints_2d
    box = np.array([pts[:, 0].min(), pts[:, 1].min(), pts[:, 0].max(), pts[:, 1].max()], dtype=np.float64)
    return pos.astype(np.float64), box


#: The upright body a foreground region may be (:func:`standing_box`): m, its height and its width.
STANDING_HEIGHT, STANDING_WIDTH = 1.9, 0.7
#: The landmark model's ROI at a track's predicted place, times the upright box's longer side (its height):
#: tighter than a detection's (1.25), so that the person the box is centred on fills it and a neighbour
#: overlapping in the image does not take the pass (measured on the multi-person scenes' overlapping pairs:
#: at the true position 2-3 px keypoint error at 1.0, 6-12 px at 1.25, and the neighbour found at 1.55)
TRACK_ROI_SCALE = 1.0


def upright_box(
    x: float, y: float, top: float, camera: CameraIntrinsics, T_world_camera: NDArray[np.float64]
) -> NDArray[np.float64] | None:
    """The image box (u0, v0, u1, v1) px of an upright prism :data:`STANDING_WIDTH` wide about world (``x``,
    ``y``) m, from the floor (world z = 0) to ``top`` m, projected; None when any corner is behind the camera."""
    w = STANDING_WIDTH / 2
    corners = np.array([[x + dx, y + dy, z] for dx in (-w, w) for dy in (-w, w) for z in (0.0, top)])
    T = np.asarray(T_world_camera, dtype=np.float64)
    pc = (corners - T[:3, 3]) @ T[:3, :3]
    if not (pc[:, 2] > 0.1).all():
        return None
    uv = camera.project(pc)
    return np.array([*uv.min(axis=0), *uv.max(axis=0)], dtype=np.float64)


def standing_box(
    region: ForegroundRegion, camera: CameraIntrinsics, T_world_camera: NDArray[np.float64]
) -> NDArray[np.float64] | None:
    """The image box (u0, v0, u1, v1) px of a person standing on the floor (world z = 0) where ``region``'s points
    are: an upright prism :data:`STANDING_WIDTH` wide, from the floor to :data:`STANDING_HEIGHT` (or the region's
    top, if higher), about the region's median point, projected (:func:`upright_box`), joined with the region's
    own box. The measured blob is often part of a body (a torso, the legs without depth), and the landmark model
    needs the whole person in its region. None when the prism is behind the camera."""
    x, y, _ = (float(c) for c in region.centre)
    box = upright_box(x, y, max(STANDING_HEIGHT, region.top), camera, T_world_camera)
    if box is None:
        return None
    return np.concatenate([np.minimum(box[:2], region.box[:2]), np.maximum(box[2:], region.box[2:])])


#: Two people's measured positions (the median of their keypoints' depth points) are never closer than this, m: a
#: torso is ~0.25 m deep, and people side by side or one behind the other are ~0.5 m apart.
SAME_PLACE = 0.3
#: A person found at a track's predicted place whose measured position is farther from the camera than the
#: prediction by more than this (m, along the ray) is not there: the depth sees through where the track should
#: stand. A landmark pass in a box with nobody in it can still return a pose (its presence over
#: ``search_tracks_presence``); its keypoints' depth is then the background behind (measured on the fault rig:
#: 0.7 m behind, after the person jumped away; taken, it kept a phantom track alive that then died inside the
#: image and withheld every frame). The people found in the multi-person scenes were at most 0.30 m behind
#: (almost all in front: an occluder's surface, or the person's own, nearer than the pelvis).
SEEN_THROUGH = 0.35


def track_owns(
    position: NDArray[np.float64],
    track: int,
    predicted: NDArray[np.float64],
    detected: NDArray[np.float64],
    gate: float,
) -> bool:
    """Whether a person found at a track's predicted place is that track's: the found ``position`` (3,) is measured
    (finite), within ``gate`` of the track's ``predicted[track]`` and nearer to it than to any other track's
    prediction (``predicted`` (T, 3)), not more than :data:`SEEN_THROUGH` farther from the camera than that
    prediction (the depth would see through the place), and at least :data:`SAME_PLACE` from every person
    ``detected`` (D, 3) this frame (that person is already someone's detection). Camera frame, m."""
    p = np.asarray(position, dtype=np.float64)
    if not np.isfinite(p).all():
        return False
    pred = np.asarray(predicted, dtype=np.float64).reshape(-1, 3)
    dist = np.linalg.norm(pred - p, axis=1)
    if not (np.isfinite(dist[track]) and dist[track] <= gate and int(np.nanargmin(dist)) == track):
        return False
    if np.linalg.norm(p) - np.linalg.norm(pred[track]) > SEEN_THROUGH:
        return False
    d = np.linalg.norm(np.asarray(detected, dtype=np.float64).reshape(-1, 3) - p, axis=1)
    return not bool((d < SAME_PLACE).any())


class MultiMeshRecovery:
    """Every person's mesh (the module docstring). ``network``: :class:`MultiPoseNetwork` (or a single-person
    :class:`~.pose_network.PoseNetwork`); ``config``: each track's :class:`MeshRecoveryConfig`; ``tracker``:
    the assignment gates and the re-identification rules."""

    def __init__(
        self,
        camera: CameraIntrinsics,
        T_world_camera: NDArray[np.float64],
        network: MultiPoseNetwork | PoseNetwork,
        body: AnnyBody | None = None,
        config: MeshRecoveryConfig | None = None,
        scene: DepthScene | None = None,
        tracker: TrackerConfig | None = None,
    ) -> None:
        self.camera = camera
        self.network = network
        self.cfg = config or MeshRecoveryConfig()
        if self.cfg.mode not in ("mesh", "skeleton"):
            raise ValueError(f"mode must be mesh or skeleton, got {self.cfg.mode!r}")
        self.body = body if body is not None or self.cfg.mode == "skeleton" else AnnyBody()
        self._T = np.asarray(T_world_camera, dtype=np.float64)
        self._scene = scene
        self.tracker = tracker or TrackerConfig()
        self.registry: TrackRegistry[MeshRecovery] = TrackRegistry(self.tracker)
        self._shapes: dict[int, tuple[object, ...]] = {}  # track id -> its body's last shape (persists across re-id)

    # the camera pose and the depth scene reach every track's recovery (the node updates them)
    @property
    def T_world_camera(self) -> NDArray[np.float64]:
        return self._T

    @T_world_camera.setter
    def T_world_camera(self, T: NDArray[np.float64]) -> None:
        self._T = np.asarray(T, dtype=np.float64)
        for rec in self._recoveries():
            rec.T_world_camera = self._T

    @property
    def scene(self) -> DepthScene | None:
        return self._scene

    @scene.setter
    def scene(self, scene: DepthScene | None) -> None:
        self._scene = scene
        for rec in self._recoveries():
            rec.scene = scene

    def _recoveries(self) -> list[MeshRecovery]:
        return [t.state for t in self.registry.tracks] + [g.state for g in self.registry.ghosts]

    def _new_recovery(self) -> MeshRecovery:
        return MeshRecovery(self.camera, self._T, self.network, self.body, self.cfg, self._scene)  # type: ignore[arg-type]

    def detect(self, rgb: NDArray[np.uint8]) -> list[PoseDetection]:
        """Every person the network finds in the image."""
        if hasattr(self.network, "detect_all"):
            return list(self.network.detect_all(rgb))
        det = self.network.detect(rgb)  # type: ignore[union-attr]
        return [] if det is None else [det]

    def reset(self) -> None:
        """Forget every track and ghost (ids keep counting)."""
        self.registry.tracks.clear()
        self.registry.ghosts.clear()
        self.registry.last_ns = None
        self._shapes.clear()

    def _union_mask(self, dets: list[PoseDetection]) -> NDArray[np.bool_] | None:
        """(H, W) the union of the detections' masks; None when any has none (or nobody is detected)."""
        masks = [d.mask > self.cfg.mask_threshold for d in dets if d.mask is not None]
        return np.logical_or.reduce(masks) if masks and len(masks) == len(dets) else None

    def _search_foreground(
        self, rgb: NDArray[np.uint8], seg: SceneSegmentation, dets: list[PoseDetection]
    ) -> list[PoseDetection]:
        """People in the frame's unexplained foreground that none of ``dets`` is (module docstring, step 2):
        only with a learned background (without one, every static object is foreground) and a network that
        can look in a region (``detect_in``), up to the network's ``max_people``."""
        tc = self.tracker
        room = getattr(self.network, "max_people", 1) - len(dets)
        if not (tc.search_foreground and tc.search_max_regions > 0 and room > 0 and hasattr(self.network, "detect_in")):
            return []
        if self._scene is None or not self._scene.background.learned:
            return []
        regions = seg.foreground_regions(self._T, tc.search_min_height, max_regions=tc.search_max_regions)
        boxes = [b for r in regions if (b := standing_box(r, self.camera, self._T)) is not None]
        if not boxes:
            return []
        found = self.network.detect_in(rgb, boxes)  # type: ignore[union-attr]
        return [d for d in found if not any(same_person(d, e) for e in dets)][:room]

    def _search_tracks(
        self,
        rgb: NDArray[np.uint8],
        depth_m: NDArray[np.float32],
        dets: list[PoseDetection],
        det_pos: NDArray[np.float64],
        det_box: NDArray[np.float64],
        predicted: NDArray[np.float64],
    ) -> list[tuple[PoseDetection, NDArray[np.float64], NDArray[np.float64]]]:
        """People looked for where the placed tracks that none of ``dets`` matches are predicted to stand (module
        docstring, step 2): one landmark pass (``detect_in``) in the upright box at the predicted position
        (:data:`TRACK_ROI_SCALE`, a pose presence of ``search_tracks_presence``), for up to ``search_max_tracks``
        tracks. A result is kept when it is none of ``dets`` (:func:`same_person`) and :func:`track_owns` its
        measured position: a neighbour found in the box is not taken for the track, nor is a person already
        detected (a second track on one person would die inside the image and withhold every frame).
        ``det_pos`` (D, 3) / ``det_box`` (D, 4): the detections' :func:`detection_anchor`; ``predicted`` (T, 3):
        every live track's :meth:`_predicted` position, in ``registry.tracks`` order. Each person found comes
        with their own anchor (position, box)."""
        tc = self.tracker
        placed = [k for k, t in enumerate(self.registry.tracks) if t.state.kf_pos.initialized]
        live = [self.registry.tracks[k] for k in placed]
        if not (tc.search_tracks and tc.search_max_tracks > 0 and live and hasattr(self.network, "detect_in")):
            return []
        c = self.cfg
        pred = np.asarray(predicted, dtype=np.float64).reshape(-1, 3)[placed]
        cost = assignment_cost(pred, np.array([t.box for t in live]).reshape(-1, 4), det_pos, det_box, tc)
        found: list[tuple[PoseDetection, NDArray[np.float64], NDArray[np.float64]]] = []
        taken = list(det_pos)  # where people were detected this frame (camera frame, m)
        for i in assign(cost).unmatched_rows[: tc.search_max_tracks]:
            w = self._T[:3, :3] @ pred[i] + self._T[:3, 3]
            box = upright_box(float(w[0]), float(w[1]), STANDING_HEIGHT, self.camera, self._T)
            if box is None:
                continue
            for d in self.network.detect_in(rgb, [box], tc.search_tracks_presence, TRACK_ROI_SCALE):  # type: ignore[union-attr]
                if any(same_person(d, e) for e in [*dets, *(f for f, _, _ in found)]):
                    continue
                pos, box_d = detection_anchor(d, depth_m, self.camera, c)
                if track_owns(pos, i, pred, np.array(taken).reshape(-1, 3), tc.gate):
                    found.append((d, pos, box_d))
                    taken.append(pos)
        return found

    @staticmethod
    def _predicted(track: Track[MeshRecovery], stamp_ns: int) -> NDArray[np.float64]:
        """The track's position predicted to ``stamp_ns`` (camera frame, m): its position filter moved by its
        velocity, or its last detection's position when it has no filter state."""
        kf = track.state.kf_pos
        if not kf.initialized or track.state._last_ns is None:
            return track.position
        dt = max(0.0, (stamp_ns - track.state._last_ns) * 1e-9)
        return kf.position + kf.velocity * dt

    def process(
        self,
        rgb: NDArray[np.uint8],
        depth_m: NDArray[np.float32],
        stamp_ns: int,
        detections: list[PoseDetection] | None | bool = False,
        robot_poses: NDArray[np.float64] | None = None,
        robot_dt: float = 0.0,
    ) -> FrameEstimate:
        """Run one frame (the module docstring). ``detections``: the network's result computed elsewhere (a
        list, None = nobody), or False to run the network here; ``robot_poses`` (S, 4, 4) ``T_world_shape`` near
        the frame's stamp, ``robot_dt`` (s) the stamp difference (see :meth:`MeshRecovery.process`)."""
        t0 = time.perf_counter()
        dets = self.detect(rgb) if detections is False else list(detections or [])
        out = FrameEstimate(stamp_ns, detections=len(dets))
        out.timings_ms["network"] = (time.perf_counter() - t0) * 1e3
        reg, c = self.registry, self.cfg
        if reg.clock(stamp_ns):  # the clock went back (a bag loop): every track and ghost ended
            self._shapes.clear()
        seg, extra = None, []
        t1 = time.perf_counter()
        if self._scene is not None:
            seg = self._scene.segment(depth_m, robot_poses, self._union_mask(dets), robot_dt)
            extra = self._search_foreground(rgb, seg, dets)
        dets += extra
        t = time.perf_counter()
        # each detection's rough position and box (step 3) and each track's predicted position, once: the track
        # search and the assignment use them (no track is born or ends in between)
        anchors = [detection_anchor(d, depth_m, self.camera, c) for d in dets]
        det_pos = np.array([a[0] for a in anchors]).reshape(-1, 3)
        det_box = np.array([a[1] for a in anchors]).reshape(-1, 4)
        live = list(reg.tracks)
        pred = np.array([self._predicted(t, stamp_ns) for t in live]).reshape(-1, 3)
        at_tracks = self._search_tracks(rgb, depth_m, dets, det_pos, det_box, pred)
        t_search = (time.perf_counter() - t) * 1e3
        if at_tracks:
            dets += [d for d, _, _ in at_tracks]
            det_pos = np.vstack([det_pos, *(p[None] for _, p, _ in at_tracks)])
            det_box = np.vstack([det_box, *(b[None] for _, _, b in at_tracks)])
        if extra or at_tracks:  # explained again, with their masks
            out.detections, out.found_in_foreground, out.found_at_tracks = len(dets), len(extra), len(at_tracks)
            if self._scene is not None:
                seg = self._scene.segment(depth_m, robot_poses, self._union_mask(dets), robot_dt)
        t_scene = (time.perf_counter() - t1) * 1e3 - t_search
        t2 = time.perf_counter()
        asg = reg.match(pred, det_pos, det_box)
        work: list[tuple[Track[MeshRecovery], PoseDetection | None, int]] = [
            (live[i], dets[j], j) for i, j in asg.pairs
        ]
        work += [(live[i], None, -1) for i in asg.unmatched_rows]
        for j in asg.unmatched_cols:  # birth: a ghost taken back, or a new person (unless the depth refutes it)
            if seg is not None and refuted_by_depth(dets[j], seg, c):
                out.refuted += 1
                continue
            ghost = reg.reidentify(det_pos[j], det_box[j], stamp_ns)
            if ghost is not None:  # its filters ended with it; its body's shape is the person's and persists
                track = reg.revive(ghost, det_pos[j], det_box[j], stamp_ns)
                if track.id in self._shapes:
                    ghost.state.restore_shape(self._shapes[track.id])
                out.reidentified.append(track.id)
            else:
                track = reg.birth(self._new_recovery(), det_pos[j], det_box[j], stamp_ns)
                out.born.append(track.id)
            work.append((track, dets[j], j))
        ests: dict[int, HumanEstimate] = {}
        for track, det, j in work:
            rec = track.state
            est = rec.process_person(depth_m, stamp_ns, det, seg)
            if rec.kf_shape.initialized:
                self._shapes[track.id] = rec.shape_state()
            if det is not None:
                reg.seen(track, det_pos[j], det_box[j], stamp_ns)
                ests[track.id] = est
            elif not rec.kf_pos.initialized:
                # no detection and no filter state left: it coasted for max_gap (its filters gave up), or it was
                # never placed; it dies, unaccounted for when last placed clear of the image border
                reg.kill(track, unaccounted=rec._last_inside)
                out.died.append(track.id)
            else:
                ests[track.id] = est  # coasting (predicted)
        reg.detected_together([track for track, det, _ in work if det is not None])  # (these are different people)
        t_fit = (time.perf_counter() - t2) * 1e3
        t3 = time.perf_counter()
        people = sorted(ests.items())
        rec_of = {t.id: t.state for t in reg.tracks}
        if seg is not None:
            learned = self._scene is not None and self._scene.background.learned
            meshes = [(i, e.vertices) for i, e in people if e.vertices is not None]
            out.scene = explain_by_meshes(seg, meshes, learned, c.mesh_explains, c.mesh_gate)  # type: ignore[arg-type]
            track_of = out.scene.person_track
            for i, e in people:
                if track_of is not None:
                    mine = track_of == i
                    rec_of[i]._estimate_girth(e, out.scene.person_points[mine], out.scene.person_rays[mine])
                e.scene = out.scene
        t_scene += (time.perf_counter() - t3) * 1e3
        # a person who vanished may be a track not known to be someone else, within walking reach
        out.accounted = reg.account_for_ghosts(stamp_ns)
        reasons = []
        for i, e in people:
            e.withheld = rec_of[i]._unaccounted(e)
            if e.withheld:
                reasons.append(f"person {i}: {e.withheld}")
        for g in reg.unaccounted:
            reasons.append(f"person {g.id} was lost inside the image (hidden or missed), not seen leaving it")
        out.withheld = "; ".join(reasons)
        out.people = people
        out.timings_ms["search_tracks"] = t_search
        out.timings_ms["scene"] = t_scene
        out.timings_ms["fit"] = t_fit
        out.timings_ms["total"] = (time.perf_counter() - t0) * 1e3
        return out

    @property
    def tracks(self) -> list[Track[MeshRecovery]]:
        """The live tracks."""
        return list(self.registry.tracks)
