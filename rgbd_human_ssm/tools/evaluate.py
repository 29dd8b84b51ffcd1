# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""``rgbd-ssm evaluate BAG``: the whole pipeline offline, deterministic and faster than real time.

The same core code as the nodes, fed from the bag without DDS: every colour + depth pair goes through
:class:`~rgbd_human_ssm.core.mesh_recovery.MeshRecovery` (the mesh method, and the skeleton baseline on the
same network result); every ``/joint_states`` message poses the robot (:class:`RobotTwin`) and is evaluated by
:class:`~rgbd_human_ssm.core.separation.SeparationEvaluator` with the latest mesh, on the bag's clock. The
bag needs the camera contract, ``/joint_states`` and a calibration (camera pose, robot URDF and base): the
bag's ``calibration.yaml``, or a file of the same schema elsewhere (``RunConfig.calibration``; the bag folder
is then only read, nothing is written into it); ground truth (``/ground_truth/*`` from ``rgbd-ssm synth``)
is optional and enables the accuracy and safety figures.

Modes (``RunResult.mode``, :data:`MODES`), for a camera-only bag (no ``/joint_states``, e.g. a RealSense
recording of a person without a robot):

- ``ssm`` (default): the robot from the bag's ``/joint_states``, as above. A bag without them is refused
  with a BagError naming the two options below.
- ``robot_fixed`` (``RunConfig.robot_at``, :func:`parse_robot_at`): the robot stands still at that
  configuration for the whole bag, at the calibration's base pose. Its state is stamped at every camera
  frame's stamp (as a joint state arriving with the frame: a ``robot`` evaluation, then the frame's), so the
  monitor's freshness rules hold and a standing robot is never stale; its speed is 0. A fixed robot is a
  known one, not an estimate; the bag must have no ``/joint_states`` (a recorded robot is not overridden).
  The bag's ``/ground_truth/separation`` (the distance to the robot the bag was made with) is not used, so
  there are no safety figures; the accuracy figures are as in ``ssm``.
- ``perception_only`` (``RunConfig.perception_only``): no robot at all (none is loaded, none explains its
  pixels in the depth); mesh recovery and the accuracy figures run, SSM is not evaluated: the SSM fields of
  :class:`RunResult` (``eval_*``, ``frame_est_distance``, ``frame_scale``, ``frame_stop``, ``timeline``,
  ``views``) stay empty and :func:`safety_metrics` is empty. ``RunResult.mode_note`` says so
  (:data:`MODE_NOTES`).

Safety figures (with ground truth). Every camera frame is evaluated at its stamp, where the truth is exact.
The **true safe scale** is the largest scale the same S_p rule (:func:`~rgbd_human_ssm.core.ssm.safe_scale`,
the monitor's parameters, no age, and ``Z_d`` = 0: the true geometry has no perception error, and each of the
monitor's layers has its own margin) allows at the TRUE separation and the TRUE human speed toward
the robot: the velocity of the true body keypoint nearest the true closest point, along the true
closest-point direction, floored like the monitor's; for a second person its own keypoints, for a carried
object its carrier's walking speed; 1.6 m/s (the unknown speed) when the speed cannot be formed. An evaluation is
**unsafe** when the published scale exceeds the true safe scale, at any speed, not only at full speed; the
raw scale (before the stop latch and the ramp) is judged the same way. Robot-state evaluations between two
frames have no exact truth: they are judged against the smaller true safe scale of the two frames around
them (``unsafe_between_frames``, an approximation reported on its own). *Time to stop*: for every entry into
the true stop zone (the true separation below the true S_p of a still robot), the time to the first
protective stop (0 when it was already on; inf when it never came). *Distance error*: estimated minus true
minimum distance at the frame (positive = overestimated, the dangerous side). *Productivity*: the stop
fraction beside that of the same state machine fed the true separation and speed with no perception margin
(``Z_d`` = 0), stepped at the camera frames.

``timeline.csv`` (:func:`write_timeline`) has one row per evaluation; its columns are :data:`TIMELINE_COLUMNS`.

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
import queue
import re
import sys
import threading
import time
from collections import Counter
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core.body_model import AnnyBody
from ..core.camera import CameraIntrinsics, ImageError
from ..core.depth_scene import BackgroundModel, DepthScene, SceneConfig
from ..core.floor import FloorCheck, FloorMonitor
from ..core.freshness import FreshnessLimits, InputFreshness
from ..core.joint_state import JointStateRejected
from ..core.mesh_recovery import HumanEstimate, MeshRecovery, MeshRecoveryConfig
from ..core.multi_recovery import FrameEstimate, MultiMeshRecovery
from ..core.pose_network import BlazePose, PoseDetection
from ..core.robot_model import RobotModel, load_robot_model
from ..core.robot_twin import RobotTwin
from ..core.separation import PART_VELOCITY_WINDOW, HumanMesh, MeshFaces, PointLayer, SeparationEvaluator
from ..core.ssm import (
    ISO13855_WALKING_SPEED,
    SSMMonitor,
    SSMParams,
    SsmState,
    human_speed,
    protective_separation,
    safe_scale,
)
from .bag_frames import TOPICS, decode_part
from .bag_io import (
    BagError,
    BagInfo,
    BagMessage,
    BagSkip,
    Calibration,
    bag_info,
    read_bag,
    read_calibration,
    read_calibration_file,
)
from .evaluate_mesh import Evaluation as MeshEvaluation
from .evaluate_mesh import MethodErrors, record_frame

COLOR, DEPTH, INFO = "/camera/color/image_raw", "/camera/aligned_depth_to_color/image_raw", "/camera/color/camera_info"
JOINTS = "/joint_states"
GT_PARTS = ("keypoints", "pelvis", "separation")  # the ground truth used (bag_frames.TOPICS names)
#: The camera topics (and types) every bag must have.
CAMERA_TOPICS = {
    COLOR: "sensor_msgs/msg/Image",
    DEPTH: "sensor_msgs/msg/Image",
    INFO: "sensor_msgs/msg/CameraInfo",
}
#: The topics (and types) a bag must have for the ``ssm`` mode.
REQUIRED_TOPICS = CAMERA_TOPICS | {JOINTS: "sensor_msgs/msg/JointState"}

#: ``RunResult.mode``: the robot from ``/joint_states``; a robot standing still at a given configuration; no
#: robot and no SSM (see the module docstring).
MODES = ("ssm", "robot_fixed", "perception_only")
#: One line per mode for the summary and ``metrics.json`` (``robot_fixed``'s is completed with the joints).
MODE_NOTES = {
    "ssm": "SSM: the robot from the bag's /joint_states",
    "robot_fixed": "robot fixed: the bag has no /joint_states; the robot stands still at {at} for the whole bag "
    "(a known configuration, stamped at every frame), SSM evaluated against it",
    "perception_only": "perception only: no robot, no SSM evaluated",
}
#: How to evaluate a bag without ``/joint_states``: the CLI's options.
CAMERA_ONLY_HINT = (
    "a camera-only bag needs --robot-at JOINTS (the robot stands still there for the whole bag) or "
    "--perception-only (mesh recovery and accuracy, no SSM)"
)


#: ``timeline.csv``'s columns: name -> meaning (units). Truth columns are empty where there is no truth
#: (robot-state evaluations between frames, or a bag without ground truth).
TIMELINE_COLUMNS: dict[str, str] = {
    "t_s": "evaluation time, s from the first camera frame (the bag's clock)",
    "kind": "frame (at a camera frame's stamp: the truth is exact) or robot (at a joint state's stamp)",
    "robot_stamp_ns": "stamp of the robot state used, ns",
    "human_stamp_ns": "stamp of the camera frame whose human data was used, ns (empty: none yet)",
    "est_distance_m": "the monitor's minimum distance, m (inf: nobody; empty: a fault)",
    "true_distance_m": "the true minimum distance (ground truth), m",
    "S_p_m": "protective separation distance used, m",
    "S_h_m": "S_p term: the person's travel, m",
    "S_r_m": "S_p term: the robot's travel while it reacts, m",
    "S_s_m": "S_p term: the robot's stopping distance, m",
    "C_m": "S_p term: intrusion distance, m",
    "Z_d_m": "S_p term: perception uncertainty of the closest layer incl. the age term, m",
    "Z_r_m": "S_p term: robot position uncertainty, m",
    "v_h_mps": "human speed toward the robot used, m/s",
    "v_r_mps": "robot speed toward the person, m/s",
    "human_age_s": "age of the human data at the evaluation, s",
    "raw_scale": "speed scale S_p allows before the stop latch and the ramp, 0..1",
    "scale": "published speed scale, 0..1",
    "true_safe_scale": "largest scale the same S_p rule allows at the true distance and true human speed",
    "unsafe": "1 when the published scale exceeds the true safe scale",
    "unsafe_raw": "1 when the raw scale exceeds the true safe scale",
    "stop": "1 when the protective stop is asserted",
    "state": "CLEAR, WARNING, REDUCED or STOP",
    "reason": "why (the state machine's text, or the fault)",
    "layer": "the layer the monitor acted on (the one allowing the least speed): mesh, person_points, "
    "unknown_points, or empty",
    "mesh_distance_m": "the mesh layer's own distance, m (empty: no mesh)",
    "person_points_distance_m": "the measured person points' own distance incl. the body behind them, m",
    "unknown_points_distance_m": "the unknown-occupancy points' own distance incl. the space behind them, m",
    "mesh_seen": "1: the mesh's closest triangle was measured by the depth (margin Z_d_seen), 0: hidden (Z_d)",
    "closest_part": "the estimate's closest body part",
    "closest_link": "the estimate's closest robot link",
    "true_part": "the truth's closest body part",
    "true_link": "the truth's closest robot link",
    "true_entity": "the truth's closest entity (person0, person1, object0, ...), when the bag names it",
    "true_v_h_mps": "the true human speed toward the robot used for true_safe_scale, m/s",
    "truth_fed_stop": "1 when the same state machine fed the true geometry (Z_d = 0) stops, at frames",
    "truth_fed_causal_stop": "1 when it is fed the true distance and the true speed of the past 0.3 s, not the next",
    "true_speed_fed_stop": "1 when it is fed the estimated separation (distance, Z_d) with the true human speed",
    "true_geometry_fed_stop": "1 when it is fed the true distance (Z_d = 0) with the estimated human speed",
    "true_visible": "1 when the true closest point is what the camera measured at its pixel (not hidden)",
}

#: The separation layers (core/separation.py): the fitted mesh, the person's measured foreground points,
#: and foreground no person explains (unknown occupancy, needs a background model of the empty cell).
LAYERS = ("mesh", "person_points", "unknown_points")

#: The generated bags' people with their own truth topics are person0 .. person<MAX_TRUTH_PEOPLE - 1>.
MAX_TRUTH_PEOPLE = 10

#: A published scale above the true safe scale by more than this is unsafe (rounding only).
UNSAFE_TOLERANCE = 1e-9


@dataclass(frozen=True)
class RunConfig:
    """What to run: the mesh-recovery and SSM parameters, paddings (m), and an optional frame limit."""

    mesh: MeshRecoveryConfig = field(default_factory=MeshRecoveryConfig)
    # people detected per frame, as the mesh_recovery node's max_people: every one tracked and meshed
    # (core/multi_recovery.py, BlazePose's models run directly); 1: mediapipe's single-person solution
    max_people: int = 4
    ssm: SSMParams = field(default_factory=SSMParams)
    link_padding: dict[str, float] = field(default_factory=dict)
    part_padding: dict[str, float] = field(default_factory=lambda: {"hand_left": 0.05, "hand_right": 0.05})
    max_frames: int | None = None
    urdf: str = ""  # overrides calibration.yaml's robot urdf
    human_timeout: float = 0.5  # s, the separation monitor's: largest age of the human data before a stop
    robot_timeout: float = 0.1  # s, the separation monitor's: largest age of the robot state before a stop
    # the separation layers the monitor takes the minimum over (core/separation.py), as the live graph does;
    # unknown_points only with a background model (else it is left out, with a warning)
    layers: tuple[str, ...] = ("mesh", "person_points", "unknown_points")
    background: str = ""  # background.npz of the empty cell (default: the one beside the bag, if any)
    # the mesh's triangles judged by the depth (human/mesh's support field, as the live graph): seen through =
    # left out, measured = Z_d_seen (core/separation.py); False: every triangle has the mesh's Z_d
    mesh_support: bool = True
    # m, the separation monitor's: a layer's exact distance reused between new data while the motion bound is
    # at most this (core/separation.py); 0: every evaluation exact
    distance_reuse_tolerance: float = 0.05
    scene: SceneConfig = field(default_factory=SceneConfig)
    # Hz, the separation monitor's (and robot_twin's): robot states are evaluated at most this often (by their
    # stamps: one at least 0.9/max_rate after the last evaluated one); the others are merged, and the newest
    # goes into the next evaluation; 0: every joint state. At or above the bag's joint-state rate it changes
    # nothing (the generated scenarios' 100 Hz).
    max_rate: float = 100.0
    # s from the first camera frame: the first frame at or after each is also kept for the report's 3D view
    # and written as a .glb scene (``rgbd-ssm evaluate --scene-at``)
    scene_at: tuple[float, ...] = ()
    # a calibration.yaml (or a folder with one) to use instead of the bag's; the bag folder is then only read
    calibration: str = ""
    # robot_fixed mode: the robot stands still at this configuration (parse_robot_at; a bag without /joint_states)
    robot_at: str = ""
    # perception_only mode: no robot, no SSM; mesh recovery and the accuracy figures only
    perception_only: bool = False

    @property
    def mode(self) -> str:
        """The run's mode (:data:`MODES`)."""
        return "perception_only" if self.perception_only else "robot_fixed" if self.robot_at.strip() else "ssm"

    def __post_init__(self) -> None:
        if self.perception_only and self.robot_at.strip():
            raise ValueError("robot_at and perception_only exclude each other (a fixed robot, or none)")
        if not all(math.isfinite(t) and t >= 0 for t in self.scene_at):
            raise ValueError(f"scene_at must be times >= 0 s, got {list(self.scene_at)}")
        if not (math.isfinite(self.human_timeout) and 0.01 <= self.human_timeout <= 10.0):  # the node's range
            raise ValueError(f"human_timeout must be within [0.01, 10] s, got {self.human_timeout}")
        if not (math.isfinite(self.distance_reuse_tolerance) and 0.0 <= self.distance_reuse_tolerance <= 0.2):
            raise ValueError(f"distance_reuse_tolerance must be within [0, 0.2] m, got {self.distance_reuse_tolerance}")
        if not 1 <= self.max_people <= 10:
            raise ValueError(f"max_people must be within [1, 10], got {self.max_people}")
        if not (math.isfinite(self.max_rate) and 0.0 <= self.max_rate <= 10000.0):
            raise ValueError(f"max_rate must be within [0, 10000] Hz, got {self.max_rate}")
        if not (math.isfinite(self.robot_timeout) and 0.005 <= self.robot_timeout <= 10.0):
            raise ValueError(f"robot_timeout must be within [0.005, 10] s, got {self.robot_timeout}")
        unknown = sorted(set(self.layers) - set(LAYERS))
        if unknown or "mesh" not in self.layers:
            raise ValueError(f"layers must include mesh and be among {', '.join(LAYERS)}, got {list(self.layers)}")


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
    eval_state: list[SsmState] = field(default_factory=list)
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
    people: list[int] = field(default_factory=list)  # per camera frame, the people placed (with a mesh)
    frame_stamp_ns: list[int] = field(default_factory=list)  # per camera frame, its stamp
    # per camera frame, each placed person's 23 keypoints in world (track id -> (23, 3) m, NaN where not placed):
    # what the multi-person figures (benchmarks/multi_person.py) compare with every person's truth
    person_keypoints: list[dict[int, NDArray[np.float64]]] = field(default_factory=list)
    tracks_born: int = 0  # person tracks started (ids handed out)
    # the floor check (core/floor.py: the background's floor and the people's feet against the calibration):
    # {"background": floor_report(), "feet": floor_report(), "flagged": bool}; the summary prints it
    floor: dict[str, Any] = field(default_factory=dict)
    refuted: int = 0  # detections the depth refuted (MeshRecoveryConfig.refute_min_keypoints): nobody
    layers: list[str] = field(default_factory=list)  # the layers evaluated (unknown_points needs a background)
    background: str = ""  # the background model used ("" = the floor only)
    ms_scene: list[float] = field(default_factory=list)  # depth-scene segmentation per frame
    layer_counts: Counter[str] = field(default_factory=Counter)  # evaluations whose closest layer was each
    has_truth: bool = False
    skipped_chunks: list[str] = field(default_factory=list)  # corrupt parts of the bag, one line each
    skipped_messages: dict[str, int] = field(default_factory=dict)  # topic -> messages that did not decode
    timeline: list[dict[str, Any]] = field(default_factory=list)  # one row per evaluation (TIMELINE_COLUMNS)
    # the run's mode (MODES: ssm, robot_fixed, perception_only) and its line for the summary (MODE_NOTES); in
    # perception_only the SSM fields above (eval_*, frame_est_distance, frame_scale, frame_stop, timeline,
    # views) stay empty
    mode: str = "ssm"
    mode_note: str = ""
    robot_fixed_at: dict[str, float] = field(default_factory=dict)  # robot_fixed: joint -> position (rad or m)
    calibration: str = ""  # the calibration file used
    urdf: str = ""  # the robot used ("" in perception_only)
    config: RunConfig | None = None  # what ran (the report shows its parameters)
    n_views: int = 4  # evenly spaced views kept (run_bag's n_views)
    faces: NDArray[np.int64] | None = None  # (F, 3) the body mesh's triangles (the views' vertices index them)


def check_topics(bag: str | Path, mode: str = "ssm") -> BagInfo:
    """Raise one BagError naming every topic the bag lacks (or holds no message of, or of another type):
    :data:`REQUIRED_TOPICS` in the ``ssm`` mode, :data:`CAMERA_TOPICS` in the others. Without
    ``/joint_states`` in the ``ssm`` mode the error names the camera-only options (:data:`CAMERA_ONLY_HINT`);
    in ``robot_fixed`` a bag that has joint states is refused (its recorded robot is not overridden).
    Returns the bag's :func:`bag_info` (read once per run)."""
    info = bag_info(bag)
    required = REQUIRED_TOPICS if mode == "ssm" else CAMERA_TOPICS
    problems = [
        f"{t} is {info.topics[t]}, expected {ty}"
        for t, ty in required.items()
        if t in info.topics and info.topics[t] != ty
    ]
    missing = [t for t in required if t not in info.topics or info.counts.get(t, 0) == 0]
    if missing:
        problems.insert(0, f"no messages on {', '.join(missing)}")
    if JOINTS in missing:
        problems.append(CAMERA_ONLY_HINT)
    if mode == "robot_fixed" and info.counts.get(JOINTS, 0) > 0:
        problems.append(
            f"the bag has {info.counts[JOINTS]} {JOINTS} messages: --robot-at is for a bag without a robot "
            "(leave it out to evaluate the recorded robot, or use --perception-only)"
        )
    if problems:
        raise BagError(f"{bag}: {'; '.join(problems)} (the bag has: {', '.join(sorted(info.topics)) or 'nothing'})")
    return info


def parse_robot_at(spec: str, model: RobotModel, limit_tolerance: float = 0.02) -> NDArray[np.float64]:
    """The fixed robot configuration of ``--robot-at``: (n_actuated,) positions in rad (revolute) or m
    (prismatic), in the model's actuated-joint order (``model.actuated_joint_names``, the URDF's).

    ``spec`` is one of: ``name=value,name=value,...`` naming every actuated joint once; the values alone, in
    that order (separated by commas or spaces); ``zeros`` (every joint at 0); ``mid`` (the middle of each
    joint's limits, 0 for a continuous joint). The URDF names no home pose, so there is no ``home``. A value
    further than ``limit_tolerance`` (rad or m) outside its joint's limits is refused; within it, clamped (as
    the twin clamps a joint state).

    Raises:
        ValueError: naming what is wrong (a count, a name, a number, a limit) and the accepted forms.
    """
    names = list(model.actuated_joint_names)
    lower, upper = model.limits()
    forms = (
        f"use name=value,... for every joint, {len(names)} values in the URDF's order ({', '.join(names)}; "
        "rad or m), zeros, or mid (a URDF names no home pose)"
    )
    text = spec.strip()
    if text == "zeros":
        q = np.zeros(len(names))
    elif text == "mid":
        both = np.isfinite(lower) & np.isfinite(upper)
        q = np.where(both, (np.where(both, lower, 0.0) + np.where(both, upper, 0.0)) / 2, 0.0)
    else:
        items = [x for x in re.split(r"[,\s]+", text) if x]
        if not items:
            raise ValueError(f"--robot-at {spec!r}: empty; {forms}")
        named = ["=" in x for x in items]
        try:
            if all(named):
                pairs = [x.split("=", 1) for x in items]
                given = [n.strip() for n, _ in pairs]
                unknown = sorted(set(given) - set(names))
                repeated = sorted({n for n in given if given.count(n) > 1})
                missing = [n for n in names if n not in given]
                if unknown or repeated or missing:
                    what = [
                        f"{label} {', '.join(v)}"
                        for label, v in (("unknown", unknown), ("repeated", repeated), ("missing", missing))
                        if v
                    ]
                    raise ValueError(f"--robot-at {spec!r}: {'; '.join(what)}; {forms}")
                value = {n.strip(): float(v) for n, v in pairs}
                q = np.array([value[n] for n in names])
            elif not any(named):
                q = np.array([float(x) for x in items])
                if len(items) != len(names):
                    raise ValueError(f"--robot-at {spec!r}: {len(items)} values for {len(names)} joints; {forms}")
            else:
                raise ValueError(f"--robot-at {spec!r}: name=value and bare values mixed; {forms}")
        except ValueError as exc:
            if str(exc).startswith("--robot-at"):
                raise
            raise ValueError(f"--robot-at {spec!r}: not a number ({exc}); {forms}") from exc
    if not np.isfinite(q).all():
        raise ValueError(f"--robot-at {spec!r}: not finite; {forms}")
    out = (q < lower - limit_tolerance) | (q > upper + limit_tolerance)
    if out.any():
        bad = ", ".join(f"{names[i]} {q[i]:g} not in [{lower[i]:g}, {upper[i]:g}]" for i in np.flatnonzero(out))
        raise ValueError(f"--robot-at {spec!r}: outside the joint limits: {bad}")
    return np.clip(q, lower, upper)


def run_calibration(bag: str | Path, calibration: str | Path = "") -> tuple[Calibration, Path]:
    """The calibration of a run and its file: ``calibration`` (a file, or a folder with a calibration.yaml)
    when given, else the bag's ``calibration.yaml``. Only reads.

    Raises:
        BagError: none found (naming ``--calibration``), or an invalid one.
    """
    if calibration:
        path = Path(calibration)
        return read_calibration_file(path), path / "calibration.yaml" if path.is_dir() else path
    calib = read_calibration(bag)
    if calib is None:
        raise BagError(
            f"{bag}: no calibration.yaml (the camera's pose in world is needed): give one with --calibration FILE"
        )
    return calib, Path(bag) / "calibration.yaml"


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
    out = decode_part("keypoints" if part.endswith("_keypoints") else part, msg)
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


def _view(res: RunResult, state: dict[str, Any], ev: Any, V: Any, t: float, true_d: float, why: str) -> dict:
    """One frame's scene for the report's views and 3D scenes (world frame, m): the people's mesh vertices
    (P V, 3) float32 (each person's block of V indexed by ``RunResult.faces``; None: no mesh), the measured
    layers' points (each at most 3,000, float32), the robot's collision-shape poses (K, 4, 4) T_world_shape,
    the closest-point line (human point, robot point) or None, and the estimated and true distances (m; inf:
    nobody)."""
    points = {}
    for k, layer in (state.get("points") or {}).items():
        P = np.asarray(layer.points, dtype=np.float32)
        points[k] = P[:: max(1, len(P) // 3000)]
    line = None
    if ev is not None and ev.result is not None and ev.result.point_human is not None:
        line = (np.asarray(ev.result.point_human, float), np.asarray(ev.result.point_robot, float))
    return {
        "t": t,
        "why": why,
        "vertices": V.astype(np.float32) if V is not None else None,
        "points": points,
        "shape_poses": state["robot"][1].copy(),
        "line": line,
        "distance": res.frame_est_distance[-1],
        "true_distance": true_d,
        "state": (ev.out.state if ev is not None else SsmState.STOP).value,
        "scale": ev.out.speed_scale if ev is not None else 0.0,
        "closest_part": res.timeline[-1].get("closest_part", "") if ev is not None and res.timeline else "",
        "closest_link": res.timeline[-1].get("closest_link", "") if ev is not None and res.timeline else "",
        "layer": res.timeline[-1].get("layer", "") if ev is not None and res.timeline else "",
    }


def _keep_views(res: RunResult, state: dict[str, Any], ev: Any, V: Any, t: float, true_d: float, due: bool) -> None:
    """Keep the report's views: the evenly spaced frames (``due``), the frames asked for
    (``RunConfig.scene_at``), and the frames of the closest true and the closest estimated approach so far
    (each replaced when a closer one comes; ``why`` = "closest true approach" / "closest estimated
    approach")."""
    if due and sum(v["why"] == "sampled" for v in res.views) < res.n_views:
        res.views.append(_view(res, state, ev, V, t, true_d, "sampled"))
    for want in res.config.scene_at if res.config is not None else ():  # the first frame at or after each
        why = f"asked for t = {want:g} s"
        if t >= want - 1e-9 and not any(v["why"] == why for v in res.views):
            res.views.append(_view(res, state, ev, V, t, true_d, why))
    for why, d in (("closest true approach", true_d), ("closest estimated approach", res.frame_est_distance[-1])):
        if not math.isfinite(d):
            continue
        old = next((i for i, v in enumerate(res.views) if v["why"] == why), None)
        key = "true_distance" if why.startswith("closest true") else "distance"
        if old is None or d < res.views[old][key]:
            if old is not None:
                res.views.pop(old)
            res.views.append(_view(res, state, ev, V, t, true_d, why))


def run_bag(
    bag: str | Path,
    cfg: RunConfig | None = None,
    body: AnnyBody | None = None,
    progress: Callable[[int, int], None] | None = None,
    n_views: int = 4,
    report: Callable[[str], None] | None = None,
) -> RunResult:
    """Run the pipeline over ``bag`` (see the module docstring) in the mode of ``cfg`` (:data:`MODES`).
    ``report`` gets one line per skipped part of a corrupt bag, and the run's warnings (default: stderr).
    Nothing is written: the bag folder is only read.

    Raises:
        BagError: no calibration or robot, missing topics (a bag without ``/joint_states`` in the ``ssm``
            mode names the camera-only options), or nothing readable (see the module docstring).
        URDFError: the robot cannot be loaded.
        ValueError: ``cfg.robot_at`` is not a configuration of the robot (:func:`parse_robot_at`).
    """
    cfg = cfg or RunConfig()
    bag = Path(bag)
    warn = report or _stderr
    mode = cfg.mode
    calib, calib_path = run_calibration(bag, cfg.calibration)
    info = check_topics(bag, mode)
    urdf = "" if mode == "perception_only" else cfg.urdf or calib.robot_urdf
    if mode != "perception_only" and not urdf:
        raise BagError(f"{calib_path}: names no robot urdf (give one with --urdf)")
    model = load_robot_model(urdf) if urdf else None
    twin = RobotTwin(model, calib.T_world_robot) if model is not None else None
    sep = (
        SeparationEvaluator(
            model.collision_shapes,
            SSMMonitor(cfg.ssm),
            cfg.link_padding,
            cfg.part_padding,
            cfg.distance_reuse_tolerance,
        )
        if model is not None
        else None
    )
    fixed_q = parse_robot_at(cfg.robot_at, model) if mode == "robot_fixed" and model is not None else None
    from ..ros.conversions import stamp_to_ns

    res = RunResult(str(bag), config=cfg, n_views=n_views, mode=mode, calibration=str(calib_path), urdf=urdf)
    res.mode_note = MODE_NOTES[mode]
    if fixed_q is not None and model is not None:
        res.robot_fixed_at = {n: float(v) for n, v in zip(model.actuated_joint_names, fixed_q, strict=True)}
        res.mode_note = MODE_NOTES[mode].format(at=", ".join(f"{n}={v:.4g}" for n, v in res.robot_fixed_at.items()))
        if not calib.robot_urdf:  # the calibration has no robot section: the base pose is the default
            warn(f"{calib_path} places no robot: the fixed robot's base is at the world origin")
    skips = _Skips(res, warn)

    # pass 1: joint states (the ssm mode), ground truth (small), intrinsics. The true separation is the
    # distance to the robot the bag was made with: only the ssm mode uses it
    joints: list[tuple[int, list[str], list[float]]] = []
    truth: dict[int, dict[str, Any]] = {}
    cam: CameraIntrinsics | None = None
    gt_parts = GT_PARTS if mode == "ssm" else tuple(p for p in GT_PARTS if p != "separation")
    # the other people's keypoints (person1, person2, ...: the true speed of whoever is closest)
    gt_topics = {TOPICS[p]: p for p in gt_parts} | {
        f"/ground_truth/person{k}/keypoints": f"person{k}_keypoints" for k in range(1, MAX_TRUTH_PEOPLE)
    }
    if mode != "ssm":
        counts = info.counts
        if counts.get(TOPICS["separation"], 0):
            warn(f"{TOPICS['separation']} (the distance to the robot the bag was made with) is not used")
        if mode == "perception_only" and counts.get(JOINTS, 0):
            warn(f"{JOINTS} is not used (perception only)")
    pass1 = [JOINTS, INFO, *gt_topics] if mode == "ssm" else [INFO, *gt_topics]
    for m in read_bag(bag, pass1, on_skip=skips.chunk):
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
    if mode == "ssm" and not joints:
        raise BagError(f"{bag}: no {JOINTS} message could be read")
    joints.sort(key=lambda j: j[0])
    n_color = info.counts.get(COLOR, 0)
    total = min(n_color, cfg.max_frames or n_color)
    res.has_truth = bool(truth)
    body = body or AnnyBody()
    res.faces = body.faces
    faces = MeshFaces(body.faces)  # (the evaluator's input: immutable, versioned)
    parts = body.part_of_vertex  # (V,) int8 BodyPart values
    if cfg.max_people == 1:
        net: Any = BlazePose(tracking=True)
    else:
        from ..core.multi_pose import BlazePoseMulti

        net = BlazePoseMulti(max_people=cfg.max_people, tracking=True, search=True)  # (the default tracker searches)
    skel_m = MeshRecovery(
        cam, calib.T_world_camera, net, body, MeshRecoveryConfig(**{**cfg.mesh.__dict__, "mode": "skeleton"})
    )
    # the depth scene: the robot explains its own pixels (keypoints on them get no depth), the background
    # the static cell; its clouds feed the measured layers
    res.layers = list(cfg.layers)
    bg_path = Path(cfg.background) if cfg.background else bag / "background.npz"
    background = None
    if bg_path.is_file():
        try:
            background = BackgroundModel.load(bg_path, cam, calib.T_world_camera, cfg.scene.decimation)
        except ValueError as exc:
            raise BagError(f"{bg_path}: {exc}") from exc
        res.background = str(bg_path)
    elif cfg.background:
        raise BagError(f"{bg_path}: no such background model")
    elif "unknown_points" in res.layers:  # without the empty cell, the table and walls would be "unknown"
        res.layers.remove("unknown_points")
        if mode != "perception_only":
            warn(
                f"no background model ({bg_path}): unknown occupancy is not monitored; learn one with "
                "`rgbd-ssm background EMPTY_CELL_BAG`"
            )
    if mode == "perception_only":  # no monitor: no layer is evaluated
        res.layers = []
    # perception only: no robot explains its pixels (a robot in view is foreground)
    scene = DepthScene(model.collision_shapes if model else [], cam, calib.T_world_camera, background, cfg.scene)
    mesh_m = MultiMeshRecovery(cam, calib.T_world_camera, net, body, cfg.mesh, scene)
    floor = FloorMonitor(calib.T_world_camera, FloorCheck(), background)
    mev = MeshEvaluation(0, [], np.zeros(0), MethodErrors(), MethodErrors(), [], [])
    vis: list[float] = []
    in_view: list[float] = []
    # the monitor's inputs as the live node holds them: mesh a HumanMesh, points name -> PointLayer
    state: dict[str, Any] = {"robot": None, "prev": None, "mesh": None, "vel": None, "last": None, "points": None}
    # the live monitor's freshness rules on the bag's clock (arrival = stamp: nothing queues offline)
    fresh = InputFreshness(FreshnessLimits(cfg.robot_timeout, cfg.human_timeout, camera_expected=True))
    ji = 0
    t0_ns: int | None = None
    wall0 = time.perf_counter()
    pending: dict[int, dict[str, Any]] = {}
    judged: list[tuple[int, dict[str, Any], int, float]] = []  # (stamp, truth, timeline row or -1, v_r) a frame
    view_every = max(1, total // max(1, n_views))

    def eval_at(stamp_ns: int, kind: str) -> Any:
        assert sep is not None  # (a robot state is only posed with a robot)
        t = time.perf_counter()
        fault = fresh.fault(stamp_ns * 1e-9)
        ev = sep.evaluate(
            stamp_ns * 1e-9,
            state["robot"],
            state["prev"],
            state["mesh"],
            faces,
            state["vel"],
            fault,
            state["points"],
        )
        if ev.result is not None:
            res.layer_counts[ev.layer] += 1
        res.ms_ssm.append((time.perf_counter() - t) * 1e3)
        state["last"] = ev
        assert t0_ns is not None
        res.timeline.append(_timeline_row(ev, kind, (stamp_ns - t0_ns) * 1e-9, state, fresh.human_stamp_ns))
        return ev

    min_period_ns = int(round(0.9e9 / cfg.max_rate)) if cfg.max_rate > 0 else 0  # (the nodes' 0.9: jitter)
    robot_eval: dict[str, Any] = {"last_ns": None, "held": None}  # the monitor's max_rate, on the bag's stamps
    # the joint states merged up front (the tracker sees only joint states, in stamp order either way): per
    # message the index of its merged positions, or REJECTED / NOT_READY; the kinematics then run batched
    # (pytorch-kinematics: ~7 us a state in a batch of 1,000 against ~0.4 ms alone), in blocks, when needed
    REJECTED, NOT_READY, BLOCK = -1, -2, 1024
    merged_of: list[int] = []
    merged_q: list[NDArray[np.float64]] = []
    fixed_names: list[str] = []
    if fixed_q is not None:  # robot_fixed: one merged state (index 0), posed again at every frame (process_frame)
        assert twin is not None and model is not None
        fixed_names = list(model.actuated_joint_names)
        twin.merge(fixed_names, fixed_q.tolist(), 0)
        merged_q.append(twin.tracker.positions.copy())
    for st, names, pos in joints:
        assert twin is not None
        try:
            twin.merge(names, pos, st)
        except JointStateRejected:
            merged_of.append(REJECTED)
            continue
        if not twin.tracker.ready:
            merged_of.append(NOT_READY)
            continue
        merged_of.append(len(merged_q))
        merged_q.append(twin.tracker.positions.copy())
    fk_blocks: dict[int, NDArray[np.float64]] = {}

    def shape_poses(k: int) -> NDArray[np.float64]:
        """(S, 4, 4) T_world_shape of merged state ``k``."""
        b = k // BLOCK
        if b not in fk_blocks:
            if len(fk_blocks) >= 2:
                fk_blocks.pop(min(fk_blocks))
            q = np.stack(merged_q[b * BLOCK : (b + 1) * BLOCK])
            assert twin is not None
            fk_blocks[b] = twin.kinematics.shape_transforms(q, twin.T_world_root)
        return fk_blocks[b][k - b * BLOCK]

    def pose_robot(st: int, k: int) -> None:
        state["prev"], state["robot"] = state["robot"], (st, shape_poses(k))
        fresh.robot(st, st * 1e-9)
        robot_eval["held"] = None

    def advance_joints(until_ns: int) -> None:
        """Take the joint states up to ``until_ns``; pose and evaluate those due by ``max_rate`` (the others
        are held: the next due state or the frame's evaluation, which poses the newest, takes them, as the
        live monitor evaluates the newest state it holds)."""
        nonlocal ji
        while ji < len(joints) and joints[ji][0] <= until_ns:
            st = joints[ji][0]
            k = merged_of[ji]
            ji += 1
            if k == REJECTED:
                res.rejected_joint_states += 1
                continue
            if k == NOT_READY:
                continue
            last = robot_eval["last_ns"]
            if min_period_ns and last is not None and st - last < min_period_ns and state["robot"] is not None:
                robot_eval["held"] = (st, k)
                continue
            pose_robot(st, k)
            robot_eval["last_ns"] = st
            if t0_ns is not None:
                ev = eval_at(st, "robot")
                res.eval_t.append((st - t0_ns) * 1e-9)
                res.eval_distance.append(ev.result.distance if ev.result is not None else math.inf)
                res.eval_sp.append(ev.out.terms.S_p if ev.out.terms is not None else math.nan)
                res.eval_scale.append(ev.out.speed_scale)
                res.eval_stop.append(ev.out.protective_stop)
                res.eval_state.append(ev.out.state)

    size = (cam.height, cam.width)

    def frames_in_bag() -> Iterator[tuple[int, dict[str, Any]]]:
        """The bag's colour + depth pairs in order (at most ``total``), the bad ones skipped and counted."""
        n = 0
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
            if n >= total:
                return
            n += 1
            yield st, d

    def process_frame(st: int, d: dict[str, Any], dets: list[PoseDetection], net_ms: float) -> None:
        """One camera frame through mesh recovery, the monitor and the judging (its network result given)."""
        nonlocal t0_ns
        if t0_ns is None:
            t0_ns = st
        if fixed_q is not None:  # the standing robot's state arrives with the frame, stamped with it
            joints.append((st, fixed_names, []))
            merged_of.append(0)
        advance_joints(st)
        if robot_eval["held"] is not None:
            pose_robot(*robot_eval["held"])
        res.ms_network.append(net_ms)
        poses = state["robot"][1] if state["robot"] is not None else None
        dt = max(0.0, (st - state["robot"][0]) * 1e-9) if state["robot"] is not None else 0.0
        frame = mesh_m.process(d["rgb"], d["depth"], st, dets, poses, dt)
        seg = frame.scene
        if seg is not None:  # the measured layers of the frame (the robot explained its own pixels)
            res.ms_scene.append(frame.timings_ms.get("scene", math.nan))
            who = seg.person_track
            state["points"] = {}
            if "person_points" in res.layers:
                state["points"]["person_points"] = PointLayer(st, seg.person_points, seg.person_rays, who)
            if "unknown_points" in res.layers:
                state["points"]["unknown_points"] = PointLayer(st, seg.unknown_points, seg.unknown_rays)
        # the skeleton baseline: one person, the network's first (as mediapipe's single-person solution)
        sk = skel_m.process(d["rgb"], d["depth"], st, dets[0] if dets else None)
        res.ms_mesh.append(frame.timings_ms.get("total", math.nan) - frame.timings_ms.get("network", 0.0))
        res.frames += 1
        res.detected += int(bool(dets))
        res.refuted += frame.refuted
        res.people.append(len(frame.placed))
        floor.add_people(st * 1e-9, {i: e.keypoints for i, e in frame.placed if e.status == "tracked"})
        res.frame_stamp_ns.append(st)
        res.person_keypoints.append(
            {
                i: np.where(e.keypoint_valid[:, None], e.keypoints, np.nan)
                for i, e in frame.placed
                if e.keypoints is not None and e.keypoint_valid is not None
            }
        )
        # the people's meshes as human/mesh holds them (FrameEstimate.mesh_arrays), once for the monitor and views
        arrays = frame.mesh_arrays(parts)
        if frame.withheld:  # no human/mesh goes out: the monitor keeps its last one, which ages
            res.withheld_frames[frame.withheld] += 1
        else:
            if arrays is None:
                state["mesh"] = HumanMesh.nobody(st)
            else:
                V, P, sup, who = arrays
                state["mesh"] = HumanMesh(st, V, P, sup if cfg.mesh_support else None, who)
            vel = {i: e.velocity for i, e in frame.placed if e.vertices is not None and e.velocity is not None}
            state["vel"] = (st, vel) if vel else None
            fresh.human(st, st * 1e-9)
        est = _person_for_truth(frame, truth.get(st, {}))
        ev = eval_at(st, "frame") if state["robot"] is not None else None
        gt = truth.get(st, {})
        sepd = gt.get("separation", {})
        true_d = float(sepd["min_distance"]) if "min_distance" in sepd else math.nan
        v_r = ev.out.terms.v_r if ev is not None and ev.out.terms is not None else 0.0
        if "point_human" in sepd:  # is the true closest point in the camera's view (not hidden)?
            gt["_visible"] = _point_visible(sepd["point_human"], d["depth"], cam, calib.T_world_camera)
        judged.append((st, gt, len(res.timeline) - 1 if ev is not None else -1, v_r))
        res.frame_t.append((st - t0_ns) * 1e-9)
        res.frame_status.append(frame.status)
        res.frame_true_distance.append(true_d)
        if mode != "perception_only":  # (no SSM: these stay empty)
            res.frame_est_distance.append(ev.result.distance if ev is not None and ev.result is not None else math.inf)
            res.frame_scale.append(ev.out.speed_scale if ev is not None else 0.0)
            res.frame_stop.append(ev.out.protective_stop if ev is not None else True)
        if state["robot"] is not None:
            due = (res.frames - 1) % view_every == 0
            _keep_views(
                res, state, ev, arrays[0] if arrays is not None else None, t=(st - t0_ns) * 1e-9, true_d=true_d, due=due
            )
        if "keypoints" in gt:  # accuracy against the ground truth, as rgbd-ssm evaluate-mesh
            record_frame(mev, est, sk, gt, st, calib.T_world_camera, vis, in_view, with_v2v=False)
        if progress is not None:
            progress(res.frames, total)

    # a reader thread reads, decompresses and decodes the bag's frames ahead (at most 2 waiting), so that
    # neither the network's thread nor the fitting waits for the bag (~5 ms a 640x480 pair)
    ahead: queue.Queue[Any] = queue.Queue(maxsize=2)
    stop_reading = threading.Event()

    def hand_over(item: Any) -> bool:
        """Put ``item`` for the network thread, waiting while the queue is full; False once told to stop."""
        while not stop_reading.is_set():
            try:
                ahead.put(item, timeout=0.1)
                return True
            except queue.Full:
                continue
        return False

    def read_ahead() -> None:
        last: Any = None  # None: the end of the bag; an exception: handed to the consumer, which raises it
        try:
            for item in frames_in_bag():
                if not hand_over(item):
                    return
        except BaseException as exc:
            last = exc
        hand_over(last)

    def read_and_detect() -> tuple[int, dict[str, Any], list[PoseDetection], float] | None:
        """The next frame and its network result (ms); None at the end. Runs on the network thread."""
        item = ahead.get()
        if isinstance(item, BaseException):
            raise item
        if item is None:
            return None
        t = time.perf_counter()
        dets = mesh_m.detect(item[1]["rgb"])
        return item[0], item[1], dets, (time.perf_counter() - t) * 1e3

    # the next frame is read and its network run in a thread while this one is fitted, its depth explained
    # and the monitor evaluated (mediapipe releases the GIL): both cores; each frame still sees only its own
    # result, and the network's tracking only its own previous outputs, so the run is the same as one at a
    # time (the figures are the same as before, row for row)
    network = ThreadPoolExecutor(1, thread_name_prefix="network")
    # one torch thread here: the network has the other core, and torch's second thread waiting for it made
    # one body forward in ten take 25-60 ms instead of 3 (measured)
    import torch

    torch_threads = torch.get_num_threads()
    torch.set_num_threads(1)
    reader = threading.Thread(target=read_ahead, name="bag-reader", daemon=True)
    reader.start()
    try:
        fut = network.submit(read_and_detect)
        while (item := fut.result()) is not None:
            fut = network.submit(read_and_detect)
            process_frame(*item)
    finally:
        stop_reading.set()
        network.shutdown(wait=True, cancel_futures=True)
        reader.join(timeout=10.0)
        torch.set_num_threads(torch_threads)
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
    _judge(res, judged, cfg.ssm)
    res.tracks_born = mesh_m.registry.next_id
    res.floor = floor.report()
    mev.visible = np.array(vis)
    mev.in_view = np.array(in_view)
    res.mesh_eval = mev if mev.frames else None
    res.wall_s = time.perf_counter() - wall0
    res.bag_s = res.frame_t[-1] if res.frame_t else 0.0
    return res


def _person_for_truth(frame: FrameEstimate, gt: dict[str, Any]) -> HumanEstimate:
    """The person whose estimate the accuracy figures compare with the truth's first person (``person0``):
    the placed person whose pelvis is nearest the true pelvis (without a true pelvis, the first placed);
    nobody placed: an empty estimate (no keypoints)."""
    placed = [e for _, e in frame.placed if e.pelvis is not None]
    if not placed:
        return HumanEstimate(frame.stamp_ns, "no_person", timings_ms=dict(frame.timings_ms))
    if "pelvis" in gt:
        p = np.asarray(gt["pelvis"], dtype=np.float64)
        placed.sort(key=lambda e: float(np.linalg.norm(np.nan_to_num(e.pelvis - p, nan=1e9))))  # type: ignore[operator]
    return placed[0]


def _true_speed_toward(
    judged: list[tuple[int, dict[str, Any], int, float]], i: int, horizon_s: float, past: bool = False
) -> float:
    """The true human speed toward the robot at judged frame ``i`` (m/s, before the floor): the approach of
    the true keypoint nearest the true closest point (the pelvis when the bag has no keypoints) along the true
    closest-point direction, averaged over the next ``horizon_s`` (T_r + T_s: the travel S_h stands for; up to
    the last frame near the end, the previous frame at the last), of the closest entity: the first person, the
    others' (``/ground_truth/person<k>/keypoints``), or for a carried object its carrier's walking speed
    (``speed_toward``). The unknown speed (1.6 m/s) when the speed cannot be formed.

    ``past``: over the last ``horizon_s`` instead (up to frame ``i``; the unknown speed at the first frame):
    what a causal monitor, which sees no future, would measure from the true geometry."""
    st, gt, _, _ = judged[i]
    sepd = gt.get("separation", {})
    entity = sepd.get("entity", "") or "person0"
    if "point_human" not in sepd or "point_robot" not in sepd:
        return ISO13855_WALKING_SPEED
    if entity.startswith("object"):  # a carried object: its carrier's walking speed (the bag's speed_toward)
        try:
            return float(sepd["speed_toward"])
        except (KeyError, ValueError):
            return ISO13855_WALKING_SPEED
    keys = {"person0": ("keypoints", "pelvis")}.get(entity, (f"{entity}_keypoints",))
    if not entity.startswith("person"):
        return ISO13855_WALKING_SPEED
    ph = np.array([float(v) for v in sepd["point_human"].split()])
    n = ph - np.array([float(v) for v in sepd["point_robot"].split()])
    norm = float(np.linalg.norm(n))
    step, j = (-1 if past else 1), i
    while 0 <= j + step < len(judged) and abs(judged[j + step][0] - st) * 1e-9 <= horizon_s + 1e-6:
        j += step
    if past:
        a_i, b_i = (j, i) if j < i else (-1, i)
    else:
        a_i, b_i = (i, j) if j > i else (i - 1, i)
    if norm < 1e-9 or a_i < 0:
        return ISO13855_WALKING_SPEED
    dt = (judged[b_i][0] - judged[a_i][0]) * 1e-9
    for key in keys:
        a, b = judged[a_i][1].get(key), judged[b_i][1].get(key)
        if a is None or b is None or np.shape(a) != np.shape(b) or dt <= 0:
            continue
        a, b = np.atleast_2d(a), np.atleast_2d(b)
        here = np.atleast_2d(gt.get(key, a))
        ok = np.isfinite(here).all(axis=1) & np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
        if not ok.any() or here.shape != a.shape:
            continue
        k = int(np.argmin(np.where(ok, np.linalg.norm(here - ph, axis=1), np.inf)))
        return float(-(((b[k] - a[k]) / dt) @ (n / norm)))
    return ISO13855_WALKING_SPEED


def _point_visible(point_text: str, depth: NDArray[np.floating], cam: CameraIntrinsics, T_wc: NDArray) -> int:
    """1 when the world point (the truth's "x y z") is what the camera measured at its pixel: in the image,
    and the median valid depth of its 3x3 pixels within 5 cm of its own depth (not hidden behind something);
    else 0."""
    p = np.array([float(v) for v in point_text.split()])
    pc = (p - T_wc[:3, 3]) @ T_wc[:3, :3]
    if pc[2] <= 0.05:
        return 0
    u, v = np.rint(cam.project(pc[None])[0]).astype(int)
    if not (0 <= u < cam.width and 0 <= v < cam.height):
        return 0
    win = np.asarray(depth[max(0, v - 1) : v + 2, max(0, u - 1) : u + 2], dtype=np.float64)
    win = win[np.isfinite(win) & (win > 0)]
    return int(win.size > 0 and abs(float(np.median(win)) - pc[2]) < 0.05)


def _judge(res: RunResult, judged: list[tuple[int, dict[str, Any], int, float]], p: SSMParams) -> None:
    """The truth columns of the frame evaluations (see the module docstring), the true S_p per frame, and the
    truth-fed monitor (the same state machine with Z_d = 0), stepped at the frames in order."""
    truth_mon = SSMMonitor(replace(p, Z_d=0.0))
    # the same, with the true speed of the past PART_VELOCITY_WINDOW rather than the coming T_r + T_s: what the
    # monitor's own causal speed rule would make of the true geometry (it cannot see a swing turn back)
    causal_mon = SSMMonitor(replace(p, Z_d=0.0))
    # where the stops come from: the same state machine fed the estimated separation (distance, margin, age)
    # with the true human speed, and the true distance (Z_d = 0) with the estimated human speed
    speed_mon, geom_mon = SSMMonitor(p), SSMMonitor(replace(p, Z_d=0.0))
    for i, (st, gt, row_i, v_r) in enumerate(judged):
        sepd = gt.get("separation", {})
        true_d = float(sepd["min_distance"]) if "min_distance" in sepd else math.nan
        vh_true = human_speed(_true_speed_toward(judged, i, p.T_r + p.T_s), p)
        # the true geometry has no perception error: the truth's S_p has Z_d = 0 (every other term as the monitor's)
        res.frame_true_sp.append(
            protective_separation(vh_true, v_r, p, z_d=0.0).S_p if math.isfinite(true_d) else math.nan
        )
        res.frame_true_sp_still.append(
            protective_separation(vh_true, 0.0, p, z_d=0.0).S_p if math.isfinite(true_d) else math.nan
        )
        if row_i < 0 or math.isnan(true_d):
            continue
        row = res.timeline[row_i]
        safe = safe_scale(true_d, vh_true, p, z_d=0.0)
        nobody = math.isinf(true_d)
        tm = truth_mon.step(
            st * 1e-9, distance=None if nobody else true_d, v_h_toward=vh_true, v_r_toward=v_r, no_person=nobody
        )
        vh_past = human_speed(_true_speed_toward(judged, i, PART_VELOCITY_WINDOW, past=True), p)
        cm = causal_mon.step(
            st * 1e-9, distance=None if nobody else true_d, v_h_toward=vh_past, v_r_toward=v_r, no_person=nobody
        )
        v_est = row.get("v_h_mps")
        if isinstance(v_est, float) and math.isfinite(v_est) and isinstance(row.get("est_distance_m"), float):
            est_d = row["est_distance_m"]
            sm = speed_mon.step(
                st * 1e-9, distance=None if math.isinf(est_d) else est_d, v_h_toward=vh_true, v_r_toward=v_r,
                age=0.0, z_d=row["Z_d_m"], no_person=math.isinf(est_d),
            )  # fmt: skip
        elif isinstance(row.get("est_distance_m"), float) and math.isinf(row["est_distance_m"]):
            sm = speed_mon.step(st * 1e-9, no_person=True)
        else:  # a fault (stale or missing input): the monitor stops whatever the speed
            sm = speed_mon.step(st * 1e-9, fault=row.get("reason") or "fault")
        gm = geom_mon.step(
            st * 1e-9, distance=None if nobody else true_d, no_person=nobody, v_r_toward=v_r,
            v_h_toward=v_est if isinstance(v_est, float) and math.isfinite(v_est) else None,
        )  # fmt: skip
        row |= {
            "true_speed_fed_stop": int(sm.protective_stop),
            "true_geometry_fed_stop": int(gm.protective_stop),
            "true_distance_m": true_d,
            "true_safe_scale": safe,
            "unsafe": int(row["scale"] > safe + UNSAFE_TOLERANCE),
            "unsafe_raw": int(row["raw_scale"] > safe + UNSAFE_TOLERANCE),
            "true_part": sepd.get("body_part", ""),
            "true_link": sepd.get("robot_link", ""),
            "true_entity": sepd.get("entity", ""),
            "true_v_h_mps": vh_true,
            "truth_fed_stop": int(tm.protective_stop),
            "truth_fed_causal_stop": int(cm.protective_stop),
            "true_visible": gt.get("_visible", ""),
        }


#: the causes :func:`stop_excess` tells apart, in the order they are judged
STOP_EXCESS_CAUSES = ("restart_latch", "fault", "speed", "distance", "both")


def stop_excess(judged: list[dict[str, Any]]) -> dict[str, float]:
    """The frames at which the monitor is stopped and the truth-fed one is not, by cause, each a fraction of
    the judged frames (they sum to the stop-fraction difference where the truth-fed monitor never stops alone):

    - ``restart_latch``: held by the restart rule after its cause cleared (``restart_clear_time``);
    - ``fault``: an input that could not be trusted (stale or missing data, a withheld estimate);
    - ``speed``: a separation stop that the same estimate with the true human speed does not make;
    - ``distance``: one that the true distance (Z_d = 0) with the estimated speed does not make;
    - ``both``: one that neither half alone removes.

    ``judged``: timeline rows with the truth columns (``stop``, ``truth_fed_stop``, ``reason``, and the
    attribution monitors' ``true_speed_fed_stop`` and ``true_geometry_fed_stop``)."""
    counts = dict.fromkeys(STOP_EXCESS_CAUSES, 0)
    for row in judged:
        if not row["stop"] or row["truth_fed_stop"]:
            continue
        why = str(row.get("reason", ""))
        if why.startswith("stopped, awaiting restart"):
            cause = "restart_latch"
        elif not why.startswith(("separation", "contact")):
            cause = "fault"
        elif not row["true_speed_fed_stop"]:
            cause = "speed"
        elif not row["true_geometry_fed_stop"]:
            cause = "distance"
        else:
            cause = "both"
        counts[cause] += 1
    n = len(judged)
    return {k: (v / n if n else math.nan) for k, v in counts.items()}


def _timeline_row(ev: Any, kind: str, t_s: float, state: dict[str, Any], human_ns: int | None) -> dict[str, Any]:
    """One :data:`TIMELINE_COLUMNS` row of an evaluation (truth columns filled by the caller)."""
    out, terms = ev.out, ev.out.terms
    row: dict[str, Any] = {
        "t_s": t_s,
        "kind": kind,
        "robot_stamp_ns": state["robot"][0] if state["robot"] is not None else "",
        "human_stamp_ns": human_ns if human_ns is not None else "",
        "est_distance_m": out.distance if (ev.result is not None or math.isinf(out.distance)) else "",
        "raw_scale": out.raw_scale,
        "scale": out.speed_scale,
        "stop": int(out.protective_stop),
        "state": out.state.value,
        "reason": out.reason,
        "layer": ev.layer if ev.result is not None else "",
        "closest_part": ev.closest_body_part,
        "closest_link": ev.closest_link,
        "human_age_s": ev.human_age_s,
    }
    for name, d in ev.detail.get("layer_distance_m", {}).items():
        row[f"{name}_distance_m"] = d
    if "mesh_seen" in ev.detail:
        row["mesh_seen"] = int(ev.detail["mesh_seen"])
    if terms is not None:
        row |= {
            "S_p_m": terms.S_p, "S_h_m": terms.S_h, "S_r_m": terms.S_r, "S_s_m": terms.S_s, "C_m": terms.C,
            "Z_d_m": terms.Z_d, "Z_r_m": terms.Z_r, "v_h_mps": terms.v_h, "v_r_mps": terms.v_r,
        }  # fmt: skip
    return row


def write_timeline(r: RunResult, path: str | Path) -> Path:
    """Write ``r.timeline`` as CSV with the :data:`TIMELINE_COLUMNS` header (floats with 6 significant
    digits; empty cells where a value does not apply)."""
    import csv

    path = Path(path)
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(TIMELINE_COLUMNS), restval="", extrasaction="ignore")
        w.writeheader()
        for row in r.timeline:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})
    return path


def _pct(a: NDArray[np.float64], q: float) -> float:
    return float(np.percentile(a, q)) if a.size else math.nan


def safety_metrics(r: RunResult) -> dict[str, Any]:
    """The safety and productivity figures of the module docstring (metres, seconds), from the timeline."""
    td = np.asarray(r.frame_true_distance)
    stop = np.asarray(r.frame_stop, dtype=bool)
    est = np.asarray(r.frame_est_distance)
    t = np.asarray(r.frame_t)
    out: dict[str, Any] = {}
    if r.mode == "perception_only" or not r.has_truth or not (np.isfinite(td) | np.isinf(td)).any():
        return out
    judged = [row for row in r.timeline if row["kind"] == "frame" and "true_safe_scale" in row]
    unsafe = [row for row in judged if row["unsafe"]]
    out["evaluations_judged"] = len(judged)
    out["unsafe_evaluations"] = len(unsafe)
    out["unsafe_raw_evaluations"] = sum(row["unsafe_raw"] for row in judged)
    out["unsafe_max_excess_scale"] = max((row["scale"] - row["true_safe_scale"] for row in unsafe), default=0.0)
    out["unsafe_events"] = [
        {
            k: row.get(k, "")
            for k in (
                "t_s", "scale", "raw_scale", "true_safe_scale", "est_distance_m", "true_distance_m", "true_part",
                "true_link", "true_entity", "closest_part", "closest_link", "layer", "state",
            )
        }
        for row in unsafe[:100]
    ]  # fmt: skip
    # robot-state evaluations between two judged frames, against the smaller true safe scale of the two
    between = 0
    frames_idx = [i for i, row in enumerate(r.timeline) if row["kind"] == "frame" and "true_safe_scale" in row]
    for a, b in zip(frames_idx, frames_idx[1:], strict=False):
        bound = min(r.timeline[a]["true_safe_scale"], r.timeline[b]["true_safe_scale"])
        between += sum(
            1 for row in r.timeline[a + 1 : b] if row["kind"] == "robot" and row["scale"] > bound + UNSAFE_TOLERANCE
        )
    out["unsafe_between_frames"] = between
    sp = np.asarray(r.frame_true_sp)
    scale = np.asarray(r.frame_scale)
    below = np.isfinite(td) & (td < sp)
    out["frames_below_true_sp"] = int(below.sum())
    out["unsafe_full_speed_frames"] = int((below & (scale >= 1.0 - 1e-12)).sum())  # the old, weaker figure
    # a stop is due once the true separation is below S_p even with a still robot
    due = np.isfinite(td) & (td < np.asarray(r.frame_true_sp_still))
    out["frames_stop_due"] = int(due.sum())
    out["frames_stop_due_but_moving"] = int((due & ~stop).sum())
    entries = []
    for i in range(len(td)):
        if due[i] and (i == 0 or not due[i - 1]):
            j = i
            while j < len(td) and not stop[j]:
                j += 1
            entries.append({"t_s": float(t[i]), "time_to_stop_s": float(t[j] - t[i]) if j < len(td) else math.inf})
    times = [e["time_to_stop_s"] for e in entries]
    out["crossings"] = len(times)
    out["stop_zone_entries"] = entries
    out["time_to_stop_s"] = times
    out["time_to_stop_max_s"] = max(times) if times else math.nan
    both = np.isfinite(td) & np.isfinite(est)
    err = est[both] - td[both]
    out["distance_error_median_abs_m"] = _pct(np.abs(err), 50)
    out["distance_error_p95_abs_m"] = _pct(np.abs(err), 95)
    out["distance_overestimate_p95_m"] = _pct(np.maximum(err, 0.0), 95)
    out["distance_error_bias_m"] = float(np.mean(err)) if err.size else math.nan
    out["distance_overestimated_fraction"] = float(np.mean(err > 0)) if err.size else math.nan
    out["distance_error_frames"] = int(both.sum())
    # each layer's own error at the frames (estimate - truth, m; positive = overestimated): what its Z_d covers;
    # the mesh's split by whether its closest triangle was measured (Z_d_seen covers it) or hidden (Z_d), the
    # measured points' by whether the true closest point is in the camera's view
    splits: list[tuple[str, str, str | None, int]] = [(name, name, None, 0) for name in LAYERS]
    splits += [
        ("mesh_seen", "mesh", "mesh_seen", 1),
        ("mesh_hidden", "mesh", "mesh_seen", 0),
        ("person_points_visible", "person_points", "true_visible", 1),
        ("person_points_hidden", "person_points", "true_visible", 0),
    ]
    per_layer: dict[str, dict[str, float]] = {}
    for key, layer, col, want in splits:
        e = np.array(
            [
                row[f"{layer}_distance_m"] - row["true_distance_m"]
                for row in judged
                if (col is None or row.get(col) == want)
                and f"{layer}_distance_m" in row
                and np.isfinite(row["true_distance_m"])
            ]
        )
        if e.size:
            per_layer[key] = {
                "frames": int(e.size),
                "median_abs_m": _pct(np.abs(e), 50),
                "overestimate_p95_m": _pct(np.maximum(e, 0.0), 95),
                "overestimate_max_m": float(np.max(np.maximum(e, 0.0))),
                "bias_m": float(np.mean(e)),
            }
    out["layer_errors"] = per_layer
    # the estimate's error where the true closest point is visible to the camera, and where it is hidden
    for key, want in (("visible", 1), ("occluded", 0)):
        e = np.array(
            [
                row["est_distance_m"] - row["true_distance_m"]
                for row in judged
                if row.get("true_visible") == want
                and isinstance(row.get("est_distance_m"), float)
                and np.isfinite(row["est_distance_m"])
                and np.isfinite(row["true_distance_m"])
            ]
        )
        out[f"closest_point_{key}"] = {
            "frames": int(e.size),
            "median_abs_m": _pct(np.abs(e), 50),
            "overestimate_p95_m": _pct(np.maximum(e, 0.0), 95),
            "bias_m": float(np.mean(e)) if e.size else math.nan,
        }
    out["stop_fraction"] = float(np.mean(np.asarray(r.eval_stop))) if r.eval_stop else math.nan
    out["stop_fraction_frames"] = float(np.mean([row["stop"] for row in judged])) if judged else math.nan
    # the truth-fed monitor (the coming and the past true speed), and the attribution: the estimate with the
    # true speed, the true geometry with the estimated speed
    for key, col in (
        ("stop_fraction_truth_fed", "truth_fed_stop"),
        ("stop_fraction_truth_fed_causal", "truth_fed_causal_stop"),
        ("stop_fraction_true_speed", "true_speed_fed_stop"),
        ("stop_fraction_true_geometry", "true_geometry_fed_stop"),
    ):
        out[key] = float(np.mean([row[col] for row in judged])) if judged else math.nan
    out["stop_excess"] = stop_excess(judged)
    finite = td[np.isfinite(td)]
    out["min_true_distance_m"] = float(finite.min()) if finite.size else math.inf
    return out
