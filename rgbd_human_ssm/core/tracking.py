# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Multi-person tracking (ROS-free): which detection of a frame is which person.

Each frame's detections (a rough 3D position in the camera optical frame, m, from the depth at their
keypoints, and a 2D box in pixels) are assigned to the live tracks by the Hungarian algorithm
(:func:`scipy.optimize.linear_sum_assignment`) on a cost that combines the 3D distance to the track's predicted
position and the image overlap with the track's last box (:func:`assignment_cost`); pairs beyond both gates
are not allowed.

The rules of a track's life (:class:`TrackRegistry`, tested in test/test_tracking.py):

* **birth**: a detection no live track takes first tries the *ghosts* (tracks that died within
  ``reid_window`` s, or that died inside the image, unaccounted for); the feasible ghost of least cost takes
  it back with its old id (re-identification: a person who reappears after being hidden keeps their id).
  Feasible: the detection is within ``reid_gate + reid_speed * (time since the ghost was last seen)`` of the
  ghost's last position. Otherwise a new track is born with the next id (ids are never reused). A new track
  goes out in the frame it is born (a detected person not placed is withheld instead: the monitor stops);
  the caller may refute a new detection (depth says nobody is there), and then no track is born.
* **death**: a track with no detection coasts (its filters predict) up to ``max_gap`` s (the caller's
  filters decide, :meth:`TrackRegistry.kill`); then it dies and becomes a ghost. A ghost last placed clear
  of the image border is *unaccounted* (the person vanished inside the image: hidden or missed): while any
  such ghost exists the frame's people cannot all be accounted for, and the caller withholds the frame (the
  monitor's human data goes stale and it stops), until the ghost is re-identified, or until a live track that
  is not known to be someone else is within the ghost's walking reach (``reid_gate + reid_speed * dt``: the
  vanished person may be that track; :meth:`TrackRegistry.account_for_ghosts`). Not known to be someone
  else: born or re-identified after the ghost was last seen, or never detected in one frame with the ghost's
  track (:meth:`TrackRegistry.detected_together`): two tracks never detected together may be one person (who
  jumped between two places while the track at the old one coasted; withholding every frame for the one
  that died would stop the robot for good). A ghost seen leaving (last placed at the border) is accounted
  for and forgotten after ``reid_window`` s.
* a clock that goes back (a bag loop) ends every track and ghost.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Generic, TypeVar

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linear_sum_assignment

__all__ = [
    "Assignment",
    "Ghost",
    "Track",
    "TrackRegistry",
    "TrackerConfig",
    "assign",
    "assignment_cost",
    "box_iou",
]

#: the cost of a pair that is not allowed (finite: linear_sum_assignment needs a feasible full assignment)
INFEASIBLE = 1e6


@dataclass(frozen=True)
class TrackerConfig:
    """Gates and weights (m, s, m/s; the overlap is an IoU in [0, 1]).

    A detection and a track may pair when the 3D distance is at most ``gate`` OR their boxes overlap by at
    least ``min_iou`` (the 3D position of a detection can be missing or wrong under occlusion, the image
    overlap of two people crossing is ambiguous: either alone admits a pair, the cost ranks them)."""

    gate: float = 0.8  # m
    min_iou: float = 0.3
    w_distance: float = 1.0  # cost per gate of 3D distance
    w_overlap: float = 1.0  # cost of no overlap (1 - IoU)
    reid_window: float = 3.0  # s, a ghost seen leaving is forgotten after this
    reid_gate: float = 1.0  # m
    reid_speed: float = 1.6  # m/s, how far a hidden person can have walked (ISO 13855's walking speed)
    # a person the network missed is looked for where the depth shows unexplained foreground
    # (``SceneSegmentation.foreground_regions``; the multi-person network's ``detect_in``)
    search_foreground: bool = True
    search_min_height: float = 0.5  # m above the floor a region reaches (a person, or the visible part of one)
    search_max_regions: int = 2  # landmark passes a frame on such regions
    # a placed track no detection matches is looked for where it is predicted (multi_recovery's step 2)
    search_tracks: bool = True
    search_max_tracks: int = 2  # landmark passes a frame at such tracks
    # the landmark model's pose presence that counts there: lower than a detection's own (0.5), as the track
    # says someone is there; what is found must still be the track's by its measured position
    search_tracks_presence: float = 0.3

    def __post_init__(self) -> None:
        for name in ("search_max_regions", "search_max_tracks"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        for name in ("gate", "w_distance", "w_overlap", "reid_window", "reid_gate", "reid_speed", "search_min_height"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {v}")
        for name in ("min_iou", "search_tracks_presence"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"{name} must be within [0, 1], got {getattr(self, name)}")


def box_iou(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    """Intersection over union of two boxes (u0, v0, u1, v1), pixels; 0 for an empty union."""
    iw = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    ih = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = iw * ih
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return float(inter / union) if union > 0 else 0.0


def assignment_cost(
    track_pos: NDArray[np.float64],
    track_box: NDArray[np.float64],
    det_pos: NDArray[np.float64],
    det_box: NDArray[np.float64],
    cfg: TrackerConfig,
) -> NDArray[np.float64]:
    """(T, D) cost of pairing track i with detection j: ``w_distance |p_i - p_j| / gate + w_overlap (1 - IoU)``,
    :data:`INFEASIBLE` where the distance exceeds ``gate`` and the IoU is below ``min_iou``. Positions (T, 3) /
    (D, 3) camera frame, m (a NaN row: unknown; only the overlap then counts, at the full distance cost);
    boxes (T, 4) / (D, 4) pixels."""
    T, D = len(track_pos), len(det_pos)
    cost = np.full((T, D), INFEASIBLE)
    for i in range(T):
        for j in range(D):
            d = float(np.linalg.norm(track_pos[i] - det_pos[j]))
            iou = box_iou(track_box[i], det_box[j])
            near = np.isfinite(d) and d <= cfg.gate
            if not (near or iou >= cfg.min_iou):
                continue
            dist_cost = cfg.w_distance * (min(d, cfg.gate) / cfg.gate if np.isfinite(d) else 1.0)
            cost[i, j] = dist_cost + cfg.w_overlap * (1.0 - iou)
    return cost


@dataclass(frozen=True)
class Assignment:
    """The result of :func:`assign`: matched (row, column) pairs and the rows / columns left over."""

    pairs: list[tuple[int, int]]
    unmatched_rows: list[int]
    unmatched_cols: list[int]


def assign(cost: NDArray[np.float64], max_cost: float = INFEASIBLE) -> Assignment:
    """The minimum-cost one-to-one assignment of rows (tracks) to columns (detections) by the Hungarian
    algorithm; a pair whose cost is at least ``max_cost`` (default: :data:`INFEASIBLE`) is not made. Rows and
    columns may differ in number (either may be 0)."""
    cost = np.asarray(cost, dtype=np.float64)
    if cost.ndim != 2:
        raise ValueError(f"cost must be 2-D, got {cost.shape}")
    if not np.isfinite(cost).all():
        raise ValueError("cost must be finite (use INFEASIBLE for a pair that is not allowed)")
    R, C = cost.shape
    pairs = []
    if R and C:
        rows, cols = linear_sum_assignment(cost)
        pairs = [(int(r), int(c)) for r, c in zip(rows, cols, strict=True) if cost[r, c] < max_cost]
    used_r = {r for r, _ in pairs}
    used_c = {c for _, c in pairs}
    return Assignment(pairs, [r for r in range(R) if r not in used_r], [c for c in range(C) if c not in used_c])


S = TypeVar("S")  # a track's own state (the caller's filters: mesh_recovery's per-person MeshRecovery)


@dataclass
class Track(Generic[S]):
    """A live person: ``id`` (never reused), the caller's ``state``, the last box (pixels) and position
    (camera frame, m), when it was last detected (ns) and born (ns)."""

    id: int
    state: S
    box: NDArray[np.float64]
    position: NDArray[np.float64]
    last_seen_ns: int
    born_ns: int
    seen_with: set[int] = field(default_factory=set)  # ids of the tracks detected in a frame with this one


@dataclass
class Ghost(Generic[S]):
    """A track that died: its id and state (to be taken back on re-identification), last box and position,
    when last seen (ns), whether it is unaccounted for (died inside the image) and the tracks it was detected
    with."""

    id: int
    state: S
    box: NDArray[np.float64]
    position: NDArray[np.float64]
    last_seen_ns: int
    unaccounted: bool
    seen_with: set[int] = field(default_factory=set)


@dataclass
class TrackRegistry(Generic[S]):
    """The live tracks and the ghosts, with the birth / death rules of the module docstring."""

    cfg: TrackerConfig = field(default_factory=TrackerConfig)
    tracks: list[Track[S]] = field(default_factory=list)
    ghosts: list[Ghost[S]] = field(default_factory=list)
    next_id: int = 0
    last_ns: int | None = None

    def __iter__(self) -> Iterator[Track[S]]:
        return iter(list(self.tracks))

    def clock(self, stamp_ns: int) -> bool:
        """Advance to ``stamp_ns``; a clock that goes back ends every track and ghost (True then). Ghosts
        seen leaving that are older than ``reid_window`` are forgotten."""
        reset = self.last_ns is not None and stamp_ns < self.last_ns
        if reset:
            self.tracks.clear()
            self.ghosts.clear()
        self.last_ns = stamp_ns
        self.ghosts = [
            g for g in self.ghosts if g.unaccounted or (stamp_ns - g.last_seen_ns) * 1e-9 <= self.cfg.reid_window
        ]
        known = {t.id for t in self.tracks} | {g.id for g in self.ghosts}
        for x in (*self.tracks, *self.ghosts):  # (bounded by the tracks and ghosts that exist)
            x.seen_with &= known
        return reset

    def match(
        self, predicted: NDArray[np.float64], det_pos: NDArray[np.float64], det_box: NDArray[np.float64]
    ) -> Assignment:
        """Assign detections (D, 3) / (D, 4) to the live tracks, in ``self.tracks`` order, whose predicted
        positions are ``predicted`` (T, 3) (camera frame, m)."""
        boxes = np.array([t.box for t in self.tracks]).reshape(-1, 4)
        return assign(assignment_cost(predicted.reshape(-1, 3), boxes, det_pos.reshape(-1, 3), det_box, self.cfg))

    def reidentify(self, position: NDArray[np.float64], box: NDArray[np.float64], stamp_ns: int) -> Ghost[S] | None:
        """The feasible ghost of least cost for a detection no live track took (removed from the ghosts), or
        None. Feasible: within ``reid_gate + reid_speed * dt`` of the ghost's last position (dt since it was
        last seen), or overlapping its last box by ``min_iou`` when the detection's position is unknown; the
        unaccounted ghosts first (a hidden person reappearing), then by distance."""
        best, best_key = None, None
        for g in self.ghosts:
            dt = max(0.0, (stamp_ns - g.last_seen_ns) * 1e-9)
            d = float(np.linalg.norm(position - g.position))
            if np.isfinite(d):
                if d > self.cfg.reid_gate + self.cfg.reid_speed * dt:
                    continue
            elif box_iou(box, g.box) < self.cfg.min_iou:
                continue
            key = (not g.unaccounted, d if np.isfinite(d) else np.inf)
            if best_key is None or key < best_key:
                best, best_key = g, key
        if best is not None:
            self.ghosts.remove(best)
        return best

    def birth(self, state: S, position: NDArray[np.float64], box: NDArray[np.float64], stamp_ns: int) -> Track[S]:
        """A new track with the next id."""
        t = Track(self.next_id, state, box, position, stamp_ns, stamp_ns)
        self.next_id += 1
        self.tracks.append(t)
        return t

    def revive(
        self, ghost: Ghost[S], position: NDArray[np.float64], box: NDArray[np.float64], stamp_ns: int
    ) -> Track[S]:
        """The ghost live again, with its id and state."""
        t = Track(ghost.id, ghost.state, box, position, stamp_ns, stamp_ns, ghost.seen_with)
        self.tracks.append(t)
        return t

    def seen(self, track: Track[S], position: NDArray[np.float64], box: NDArray[np.float64], stamp_ns: int) -> None:
        """A detection was assigned to ``track``."""
        track.box, track.last_seen_ns = box, stamp_ns
        if np.isfinite(position).all():
            track.position = position

    def detected_together(self, tracks: list[Track[S]]) -> None:
        """The ``tracks`` were all detected in one frame: they are different people."""
        ids = {t.id for t in tracks}
        for t in tracks:
            t.seen_with |= ids - {t.id}

    def kill(self, track: Track[S], unaccounted: bool) -> Ghost[S]:
        """``track`` dies (its filters gave up: ``max_gap`` without a detection) and becomes a ghost."""
        self.tracks.remove(track)
        g = Ghost(track.id, track.state, track.box, track.position, track.last_seen_ns, unaccounted, track.seen_with)
        self.ghosts.append(g)
        return g

    def discard(self, track: Track[S]) -> None:
        """Remove a track without a ghost (a birth the depth refuted: nobody was there)."""
        self.tracks.remove(track)

    def account_for_ghosts(self, stamp_ns: int) -> list[tuple[int, int]]:
        """Unaccounted ghosts that a live track not known to be someone else can be: (re)born after the ghost
        was last seen, or never detected in a frame with it (:meth:`detected_together`), and within
        ``reid_gate + reid_speed * (stamp_ns - last seen)`` of the ghost's last position (the vanished person
        could have walked there). Such a ghost is accounted for (kept for re-identification until
        ``reid_window``). Returns (ghost id, track id) pairs."""
        out = []
        for g in self.unaccounted:
            dt = max(0.0, (stamp_ns - g.last_seen_ns) * 1e-9)
            reach = self.cfg.reid_gate + self.cfg.reid_speed * dt
            for t in self.tracks:
                d = float(np.linalg.norm(t.position - g.position))
                maybe = t.born_ns > g.last_seen_ns or t.id not in g.seen_with
                if maybe and np.isfinite(d) and d <= reach:
                    g.unaccounted = False
                    g.last_seen_ns = stamp_ns  # (forgotten reid_window from now)
                    out.append((g.id, t.id))
                    break
        return out

    @property
    def unaccounted(self) -> list[Ghost[S]]:
        """The ghosts that died inside the image: people who cannot be accounted for."""
        return [g for g in self.ghosts if g.unaccounted]
