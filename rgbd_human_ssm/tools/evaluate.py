# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""``rgbd-ssm evaluate BAG``: the whole pipeline offline, deterministic and faster than real time.

The same core code as the nodes, fed from the bag without DDS: every colour + depth pair goes through
:class:`~rgbd_human_ssm.core.mesh_recovery.MeshRecovery` (the mesh method, and the skeleton baseline on the
same network result); every ``/joint_states`` message poses the robot (:class:`RobotTwin`) and is evaluated by
:class:`~rgbd_human_ssm.core.separation.SeparationEvaluator` with the latest mesh, on the bag's clock. The
bag needs the camera contract, ``/joint_states`` and a ``calibration.yaml`` (camera pose, robot URDF and
base); ground truth (``/ground_truth/*`` from ``rgbd-ssm synth``) is optional and enables the accuracy and
safety figures.

Safety figures (with ground truth), per camera frame. The true S_p uses the person's true speed toward
the robot (the ground-truth pelvis velocity along the true closest-point direction, floored like the
monitor's), the monitor's robot speed and no age. An *unsafe frame* is one where the true separation is below
it while the published speed scale is 1 (must be 0). *Time to stop*: from each time the true separation falls
below the true S_p of a still robot (a stop is due whatever the robot's speed) to the first protective stop
(0 when the stop was already on). *Distance error*: estimated minus true minimum distance at the frame
(positive = overestimated, the dangerous side).

As in the live graph, a frame whose estimate is ``withheld`` (a person in view who cannot be accounted for:
see :meth:`MeshRecovery.process`) gives the monitor no new human data, so once the last published human data
is older than ``human_timeout`` (the monitor's parameter, here on the bag's clock) every evaluation is a
protective stop, as the live monitor's; the withheld frames are counted (``RunResult.withheld_frames``).

Bad bags: missing topics (or topics of the wrong type) are named in one BagError before anything runs. A
corrupt part of the bag is reported (``report``, default: a warning line on stderr) and skipped, and the
run goes on with the rest: a corrupt mcap chunk loses its own messages (``RunResult.skipped_chunks``), a
message that does not deserialize or decode (bad CDR, an image that fails validation, a frame whose size
differs from camera_info) is counted per topic (``RunResult.skipped_messages``, the first of each kind
reported). A bag from which no camera frame (or no camera_info, or no joint state) can be read is a
BagError.
"""

from __future__ import annotations

import math
import sys
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core.body_model import AnnyBody
from ..core.camera import CameraIntrinsics, ImageError
from ..core.joint_state import JointStateRejected
from ..core.mesh_recovery import MeshRecovery, MeshRecoveryConfig
from ..core.pose_network import BlazePose
from ..core.robot_model import load_robot_model
from ..core.robot_twin import RobotTwin
from ..core.separation import SeparationEvaluator
from ..core.ssm import SSMParams, human_speed, protective_separation
from .bag_frames import TOPICS, decode_part
from .bag_io import BagError, BagMessage, BagSkip, bag_info, read_bag, read_calibration
from .evaluate_mesh import Evaluation as MeshEvaluation
from .evaluate_mesh import MethodErrors, record_frame

COLOR, DEPTH, INFO = "/camera/color/image_raw", "/camera/aligned_depth_to_color/image_raw", "/camera/color/camera_info"
JOINTS = "/joint_states"
GT_PARTS = ("keypoints", "pelvis", "separation")  # the ground truth used (bag_frames.TOPICS names)
#: The topics (and types) a bag must have.
REQUIRED_TOPICS = {
    COLOR: "sensor_msgs/msg/Image",
    DEPTH: "sensor_msgs/msg/Image",
    INFO: "sensor_msgs/msg/CameraInfo",
    JOINTS: "sensor_msgs/msg/JointState",
}


@dataclass(frozen=True)
class RunConfig:
    """What to run: the mesh-recovery and SSM parameters, paddings (m), and an optional frame limit."""

    mesh: MeshRecoveryConfig = field(default_factory=MeshRecoveryConfig)
    ssm: SSMParams = field(default_factory=SSMParams)
    link_padding: dict[str, float] = field(default_factory=dict)
    part_padding: dict[str, float] = field(default_factory=lambda: {"hand_left": 0.05, "hand_right": 0.05})
    max_frames: int | None = None
    urdf: str = ""  # overrides calibration.yaml's robot urdf
    human_timeout: float = 0.5  # s, the separation monitor's: largest age of the human data before a stop

    def __post_init__(self) -> None:
        if not (math.isfinite(self.human_timeout) and 0.01 <= self.human_timeout <= 10.0):  # the node's range
            raise ValueError(f"human_timeout must be within [0.01, 10] s, got {self.human_timeout}")


@dataclass
class RunResult:
    """Everything the report shows. Times in s from the first camera frame; lengths in m."""

    bag: str
    frames: int = 0
    detected: int = 0
    eval_t: list[float] = field(default_factory=list)  # per joint-state evaluation
    eval_distance: list[float] = field(default_factory=list)
    eval_sp: list[float] = field(default_factory=list)
    eval_scale: list[float] = field(default_factory=list)
    eval_stop: list[bool] = field(default_factory=list)
    eval_state: list[str] = field(default_factory=list)
    frame_t: list[float] = field(default_factory=list)  # per camera frame
    frame_status: list[str] = field(default_factory=list)
    frame_est_distance: list[float] = field(default_factory=list)
    frame_true_distance: list[float] = field(default_factory=list)
    frame_true_sp: list[float] = field(default_factory=list)
    frame_true_sp_still: list[float] = field(default_factory=list)  # S_p with a still robot: a stop is due
    frame_scale: list[float] = field(default_factory=list)
    frame_stop: list[bool] = field(default_factory=list)
    views: list[dict[str, Any]] = field(default_factory=list)  # a few frames for the top/front figure
    mesh_eval: MeshEvaluation | None = None
    ms_mesh: list[float] = field(default_factory=list)
    ms_network: list[float] = field(default_factory=list)
    ms_ssm: list[float] = field(default_factory=list)
    wall_s: float = 0.0
    bag_s: float = 0.0
    rejected_joint_states: int = 0
    withheld_frames: Counter[str] = field(default_factory=Counter)  # reason -> frames with no human/mesh
    has_truth: bool = False
    skipped_chunks: list[str] = field(default_factory=list)  # corrupt parts of the bag, one line each
    skipped_messages: dict[str, int] = field(default_factory=dict)  # topic -> messages that did not decode


def check_topics(bag: str | Path) -> None:
    """Raise one BagError naming every topic of :data:`REQUIRED_TOPICS` the bag lacks (or holds no message
    of, or of another type)."""
    info = bag_info(bag)
    problems = [
        f"{t} is {info.topics[t]}, expected {ty}"
        for t, ty in REQUIRED_TOPICS.items()
        if t in info.topics and info.topics[t] != ty
    ]
    missing = [t for t in REQUIRED_TOPICS if t not in info.topics or info.counts.get(t, 0) == 0]
    if missing:
        problems.insert(0, f"no messages on {', '.join(missing)}")
    if problems:
        raise BagError(f"{bag}: {'; '.join(problems)} (the bag has: {', '.join(sorted(info.topics)) or 'nothing'})")


class _Skips:
    """Counts what could not be read, per topic, and reports the first of each kind."""

    def __init__(self, res: RunResult, report: Callable[[str], None]) -> None:
        self.res, self.report = res, report
        self.kinds: Counter[tuple[str, str]] = Counter()

    def chunk(self, skip: BagSkip) -> None:
        self.res.skipped_chunks.append(str(skip))
        self.report(str(skip))

    def message(self, m: BagMessage, why: str, exc: Exception | None = None) -> None:
        self.res.skipped_messages[m.topic] = self.res.skipped_messages.get(m.topic, 0) + 1
        kind = type(exc).__name__ if exc is not None else why
        self.kinds[(m.topic, kind)] += 1
        if self.kinds[(m.topic, kind)] == 1:
            detail = f": {type(exc).__name__}: {exc}" if exc is not None else ""
            self.report(f"skipped a {m.topic} message at bag time {m.t_ns * 1e-9:.3f} s ({why}{detail})")

    def decode(self, m: BagMessage) -> Any | None:
        try:
            return m.decode()
        except Exception as exc:  # altered CDR bytes: rclpy raises RMWError (a RuntimeError), rosbags others
            self.message(m, "does not deserialize", exc)
            return None

    def summary(self) -> None:
        if self.res.skipped_messages:
            per = ", ".join(f"{t} {n}" for t, n in sorted(self.res.skipped_messages.items()))
            self.report(f"skipped {sum(self.res.skipped_messages.values())} undecodable messages ({per})")


def _decode_truth(part: str, msg: Any) -> Any:
    """A ground-truth message decoded, with the separation record's numbers checked (ValueError if not)."""
    out = decode_part(part, msg)
    if part == "separation":
        assert isinstance(out, dict)
        if "min_distance" in out:
            float(out["min_distance"])
        for k in ("point_human", "point_robot"):
            if k in out and len([float(v) for v in out[k].split()]) != 3:
                raise ValueError(f"{k} is not 3 numbers: {out[k]!r}")
    return out


def _stderr(line: str) -> None:
    print(f"warning: {line}", file=sys.stderr)


def run_bag(
    bag: str | Path,
    cfg: RunConfig | None = None,
    body: AnnyBody | None = None,
    progress: Callable[[int, int], None] | None = None,
    n_views: int = 4,
    report: Callable[[str], None] | None = None,
) -> RunResult:
    """Run the pipeline over ``bag`` (see the module docstring). ``report`` gets one line per skipped part
    of a corrupt bag (default: stderr).

    Raises:
        BagError: no calibration.yaml or robot, missing topics, or nothing readable (see the module docstring).
        URDFError: the robot cannot be loaded.
    """
    cfg = cfg or RunConfig()
    bag = Path(bag)
    calib = read_calibration(bag)
    if calib is None:
        raise BagError(f"{bag}: no calibration.yaml (the camera's pose in world is needed)")
    urdf = cfg.urdf or calib.robot_urdf
    if not urdf:
        raise BagError(f"{bag}: calibration.yaml names no robot urdf (give one with --urdf)")
    check_topics(bag)
    model = load_robot_model(urdf)
    twin = RobotTwin(model, calib.T_world_robot)
    sep = SeparationEvaluator(model.collision_shapes, cfg.ssm, cfg.link_padding, cfg.part_padding)
    from ..ros.conversions import stamp_to_ns

    res = RunResult(str(bag))
    skips = _Skips(res, report or _stderr)

    # pass 1: joint states, ground truth (small), intrinsics
    joints: list[tuple[int, list[str], list[float]]] = []
    truth: dict[int, dict[str, Any]] = {}
    cam: CameraIntrinsics | None = None
    gt_topics = {TOPICS[p]: p for p in GT_PARTS}
    for m in read_bag(bag, [JOINTS, INFO, *gt_topics], on_skip=skips.chunk):
        msg = skips.decode(m)
        if msg is None:
            continue
        if m.topic == JOINTS:
            joints.append((stamp_to_ns(msg.header.stamp), list(msg.name), list(msg.position)))
        elif m.topic == INFO:
            try:
                cam = cam or CameraIntrinsics.from_k(msg.width, msg.height, msg.k)
            except ImageError as exc:
                skips.message(m, "invalid camera_info", exc)
        else:
            st = stamp_to_ns(msg.header.stamp)
            try:
                value = _decode_truth(gt_topics[m.topic], msg)
            except (ImageError, ValueError, IndexError, AttributeError) as exc:
                skips.message(m, "invalid ground truth", exc)
                continue
            truth.setdefault(st, {"_stamp_ns": st})[gt_topics[m.topic]] = value
    if cam is None:
        raise BagError(f"{bag}: no valid {INFO} could be read")
    if not joints:
        raise BagError(f"{bag}: no {JOINTS} message could be read")
    joints.sort(key=lambda j: j[0])
    n_color = bag_info(bag).counts.get(COLOR, 0)
    total = min(n_color, cfg.max_frames or n_color)
    res.has_truth = bool(truth)
    body = body or AnnyBody()
    faces = body.faces
    parts = body.part_of_vertex.astype(np.int64)
    net = BlazePose(tracking=True)
    mesh_m = MeshRecovery(cam, calib.T_world_camera, net, body, cfg.mesh)
    skel_m = MeshRecovery(
        cam, calib.T_world_camera, net, body, MeshRecoveryConfig(**{**cfg.mesh.__dict__, "mode": "skeleton"})
    )
    mev = MeshEvaluation(0, [], np.zeros(0), MethodErrors(), MethodErrors(), [], [])
    vis: list[float] = []
    in_view: list[float] = []
    # "human_ns": the stamp of the last human data the monitor got (a mesh, or "nobody"); None before any
    state: dict[str, Any] = {"robot": None, "prev": None, "mesh": None, "vel": None, "last": None, "human_ns": None}
    ji = 0
    t0_ns: int | None = None
    wall0 = time.perf_counter()
    pending: dict[int, dict[str, Any]] = {}
    prev_gt: tuple[int, dict[str, Any]] | None = None
    view_every = max(1, total // max(1, n_views))

    def eval_at(stamp_ns: int) -> Any:
        t = time.perf_counter()
        fault = None
        if state["human_ns"] is not None and (stamp_ns - state["human_ns"]) * 1e-9 > cfg.human_timeout:
            fault = f"human data {(stamp_ns - state['human_ns']) * 1e-9:.3f} s old (timeout {cfg.human_timeout} s)"
        ev = sep.evaluate(stamp_ns * 1e-9, state["robot"], state["prev"], state["mesh"], faces, state["vel"], fault)
        res.ms_ssm.append((time.perf_counter() - t) * 1e3)
        state["last"] = ev
        return ev

    def advance_joints(until_ns: int) -> None:
        nonlocal ji
        while ji < len(joints) and joints[ji][0] <= until_ns:
            st, names, pos = joints[ji]
            ji += 1
            try:
                ts = twin.update(names, pos, st)
            except JointStateRejected:
                res.rejected_joint_states += 1
                continue
            if ts is None:
                continue
            state["prev"], state["robot"] = state["robot"], (st, ts.shape_poses)
            if t0_ns is not None:
                ev = eval_at(st)
                res.eval_t.append((st - t0_ns) * 1e-9)
                res.eval_distance.append(ev.result.distance if ev.result is not None else math.inf)
                res.eval_sp.append(ev.out.terms.S_p if ev.out.terms is not None else math.nan)
                res.eval_scale.append(ev.out.speed_scale)
                res.eval_stop.append(ev.out.protective_stop)
                res.eval_state.append(ev.out.state)

    try:
        size = (cam.height, cam.width)
        for m in read_bag(bag, [COLOR, DEPTH], on_skip=skips.chunk):
            msg = skips.decode(m)
            if msg is None:
                continue
            st = stamp_to_ns(msg.header.stamp)
            part = "rgb" if m.topic == COLOR else "depth"
            try:
                img = decode_part(part, msg)
            except ImageError as exc:
                skips.message(m, "invalid image", exc)
                continue
            h, w = np.shape(img)[:2]
            if (h, w) != size:
                skips.message(m, f"a {w}x{h} image, camera_info says {cam.width}x{cam.height}")
                continue
            d = pending.setdefault(st, {})
            d[part] = img
            if "rgb" not in d or "depth" not in d:
                continue
            del pending[st]
            for old in [s for s in pending if s < st - 1_000_000_000]:
                del pending[old]  # an unpaired image older than 1 s will not be paired
            if res.frames >= total:
                break
            if t0_ns is None:
                t0_ns = st
            advance_joints(st)
            t = time.perf_counter()
            det = net.detect(d["rgb"])
            res.ms_network.append((time.perf_counter() - t) * 1e3)
            est = mesh_m.process(d["rgb"], d["depth"], st, det)
            sk = skel_m.process(d["rgb"], d["depth"], st, det)
            res.ms_mesh.append(est.timings_ms.get("total", math.nan) - est.timings_ms.get("network", 0.0))
            res.frames += 1
            res.detected += int(det is not None)
            if est.withheld:  # no human/mesh goes out: the monitor keeps its last one, which ages
                res.withheld_frames[est.withheld] += 1
            else:
                found = est.vertices is not None
                state["mesh"] = (st, est.vertices, parts) if found else (st, np.zeros((0, 3)), None)
                state["vel"] = (st, est.velocity) if found and est.velocity is not None else None
                state["human_ns"] = st
            ev = eval_at(st) if state["robot"] is not None else None
            gt = truth.get(st, {})
            sepd = gt.get("separation", {})
            true_d = float(sepd["min_distance"]) if "min_distance" in sepd else math.nan
            v_r = ev.out.terms.v_r if ev is not None and ev.out.terms is not None else 0.0
            vh_true = human_speed(_true_speed_toward(gt, prev_gt), cfg.ssm)
            if "pelvis" in gt:
                prev_gt = (st, gt)
            sp_true = protective_separation(vh_true, v_r, cfg.ssm).S_p if math.isfinite(true_d) else math.nan
            res.frame_true_sp_still.append(
                protective_separation(vh_true, 0.0, cfg.ssm).S_p if math.isfinite(true_d) else math.nan
            )
            res.frame_t.append((st - t0_ns) * 1e-9)
            res.frame_status.append(est.status)
            res.frame_est_distance.append(ev.result.distance if ev is not None and ev.result is not None else math.inf)
            res.frame_true_distance.append(true_d)
            res.frame_true_sp.append(sp_true)
            res.frame_scale.append(ev.out.speed_scale if ev is not None else 0.0)
            res.frame_stop.append(ev.out.protective_stop if ev is not None else True)
            if (res.frames - 1) % view_every == 0 and len(res.views) < n_views and state["robot"] is not None:
                res.views.append(
                    {
                        "t": (st - t0_ns) * 1e-9,
                        "vertices": est.vertices[::7].copy() if est.vertices is not None else None,
                        "shape_poses": state["robot"][1].copy(),
                        "line": (
                            (ev.result.point_human, ev.result.point_robot) if ev is not None and ev.result else None
                        ),
                        "distance": res.frame_est_distance[-1],
                        "true_distance": true_d,
                    }
                )
            if "keypoints" in gt:  # accuracy against the ground truth, as rgbd-ssm evaluate-mesh
                record_frame(mev, est, sk, gt, st, calib.T_world_camera, vis, in_view, with_v2v=False)
            if progress is not None:
                progress(res.frames, total)
    finally:
        net.close()
    skips.summary()
    if res.frames == 0:
        raise BagError(
            f"{bag}: no colour + depth pair could be read ({n_color} colour frames stored, "
            f"{len(res.skipped_chunks)} corrupt part(s) skipped, {sum(res.skipped_messages.values())} messages "
            "undecodable)"
        )
    if t0_ns is not None:
        advance_joints(t0_ns + int((res.frame_t[-1] if res.frame_t else 0.0) * 1e9))
    mev.visible = np.array(vis)
    mev.in_view = np.array(in_view)
    res.mesh_eval = mev if mev.frames else None
    res.wall_s = time.perf_counter() - wall0
    res.bag_s = res.frame_t[-1] if res.frame_t else 0.0
    return res


def _true_speed_toward(gt: dict[str, Any], prev: tuple[int, dict[str, Any]] | None) -> float | None:
    """The person's true speed toward the robot (m/s): the pelvis velocity between two ground-truth frames
    along the true closest-point direction; None when it cannot be formed (S_p then uses 1.6 m/s)."""
    sepd = gt.get("separation", {})
    if prev is None or "pelvis" not in gt or "pelvis" not in prev[1] or "point_human" not in sepd:
        return None
    if "point_robot" not in sepd:
        return None
    dt = (gt["_stamp_ns"] - prev[0]) * 1e-9
    n = np.array([float(v) for v in sepd["point_human"].split()]) - np.array(
        [float(v) for v in sepd["point_robot"].split()]
    )
    norm = float(np.linalg.norm(n))
    if norm < 1e-9 or dt <= 0:
        return None
    v = (gt["pelvis"] - prev[1]["pelvis"]) / dt
    return float(-(v @ (n / norm)))


def _pct(a: NDArray[np.float64], q: float) -> float:
    return float(np.percentile(a, q)) if a.size else math.nan


def safety_metrics(r: RunResult) -> dict[str, Any]:
    """The safety figures of the module docstring (metres, seconds)."""
    td = np.asarray(r.frame_true_distance)
    sp = np.asarray(r.frame_true_sp)
    scale = np.asarray(r.frame_scale)
    stop = np.asarray(r.frame_stop, dtype=bool)
    est = np.asarray(r.frame_est_distance)
    t = np.asarray(r.frame_t)
    out: dict[str, Any] = {}
    if not r.has_truth or not np.isfinite(td).any():
        return out
    below = np.isfinite(td) & (td < sp)
    out["frames_below_true_sp"] = int(below.sum())
    out["unsafe_frames"] = int((below & (scale >= 1.0 - 1e-12)).sum())
    # a stop is due once the true separation is below S_p even with a still robot
    due = np.isfinite(td) & (td < np.asarray(r.frame_true_sp_still))
    out["frames_stop_due"] = int(due.sum())
    out["frames_stop_due_but_moving"] = int((due & ~stop).sum())
    times = []
    i = 0
    while i < len(td):
        if due[i] and (i == 0 or not due[i - 1]):
            j = i
            while j < len(td) and not stop[j]:
                j += 1
            times.append(float(t[j] - t[i]) if j < len(td) else math.inf)
        i += 1
    out["crossings"] = len(times)
    out["time_to_stop_s"] = times
    out["time_to_stop_max_s"] = max(times) if times else math.nan
    both = np.isfinite(td) & np.isfinite(est)
    err = est[both] - td[both]
    out["distance_error_median_abs_m"] = _pct(np.abs(err), 50)
    out["distance_error_p95_abs_m"] = _pct(np.abs(err), 95)
    out["distance_error_bias_m"] = float(np.mean(err)) if err.size else math.nan
    out["distance_overestimated_fraction"] = float(np.mean(err > 0)) if err.size else math.nan
    out["distance_error_frames"] = int(both.sum())
    out["stop_fraction"] = float(np.mean(np.asarray(r.eval_stop))) if r.eval_stop else math.nan
    out["min_true_distance_m"] = float(np.nanmin(td))
    return out
