# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""``rgbd-ssm synth``: synthetic RGB-D work-cell scenarios with exact ground truth, written as ROS 2 bags.

People (Anny bodies of chosen phenotypes) and objects move through a scripted scene while a robot (any URDF
of the package) follows a joint trajectory; one RGB-D camera (RealSense D455-like intrinsics) sees them in a
simple room. Per camera frame the bag holds the camera contract, and the truth:

==================================== ================================ ==========================================
topic                                type                             content
==================================== ================================ ==========================================
/camera/color/image_raw              sensor_msgs/Image (rgb8)         rendered colour
/camera/aligned_depth_to_color/...   sensor_msgs/Image (16UC1, mm)    depth with the stereo error model
/camera/color/camera_info            sensor_msgs/CameraInfo           intrinsics
/joint_states                        sensor_msgs/JointState           the robot, at ``joint_rate`` Hz
/ground_truth/human/mesh             sensor_msgs/PointCloud2          all body vertices (x, y, z float32), world
/ground_truth/human/faces            shape_msgs/Mesh (once, latched)  the body's triangles (vertex order above)
/ground_truth/human/keypoints        sensor_msgs/PointCloud2          the 23 COCO(+feet) keypoints, world, in
                                                                      :data:`KEYPOINT_NAMES` order
/ground_truth/human/pelvis           geometry_msgs/PointStamped       the pelvis (root joint), world
/ground_truth/separation             diagnostic_msgs/DiagnosticArray  the separation truth (keys below)
/ground_truth/closest_points         visualization_msgs/Marker        the closest-point line (LINE_LIST)
==================================== ================================ ==========================================

``/ground_truth/human/*`` is always the first person of the scene, ``person0`` (in ``two_people`` the one standing
in full view away from the robot; in ``carry_box`` the one carrying the box), or, when :attr:`SynthConfig.people`
drops ``person0``, the first person kept (``--people 1,2``: ``person1``). ``/ground_truth/separation`` is the
minimum over every *entity* of the scene (the people ``person0``, ``person1``, ``person2`` and the carried box
``object0``; only the kept ones), with the keys ``min_distance`` (m, the exact distance between the closest
entity's surface and the robot's collision geometry, :mod:`rgbd_human_ssm.core.distance`), ``entity`` (which one),
``body_part`` (of that entity's closest point: a :data:`BODY_PARTS` name, ``box`` for the box), ``robot_link``,
``shape_index``, ``point_human`` (the closest point on that entity, world), ``point_robot``, ``speed_toward``
(m/s, that entity's walking velocity, the box's is its carrier's, along the direction from the robot point to the
entity's point: toward the robot positive, away negative), and, always of the ``/ground_truth/human/*`` person:
``visible_fraction`` (of the body's pixels not hidden: each person has its own render label,
:func:`person_label`), ``in_view_fraction`` (of its vertices inside the image), ``person_speed`` (walking speed).
The keys of the earlier bags keep their order, ``entity`` and ``speed_toward`` come last. Scenes with more than
one entity (``two_people``, ``carry_box``, ``crossing``, ``three_people``, ``side_by_side``), and any scene whose
``people`` drop ``person0``, also publish, per frame (each person but ``person0`` under its own name, whichever
others are kept, so that a bag without some of the people compares topic for topic with the full one):

==================================== ================================ ==========================================
/ground_truth/entities/separation    diagnostic_msgs/DiagnosticArray  one status per entity (``name`` = entity,
                                                                      ``message`` = person or box) with the keys
                                                                      above of that entity alone (its own
                                                                      visible/in_view fraction and speed)
/ground_truth/person1/mesh           sensor_msgs/PointCloud2          the second body's vertices (faces: above)
/ground_truth/person1/keypoints      sensor_msgs/PointCloud2          its 23 keypoints
/ground_truth/person1/pelvis         geometry_msgs/PointStamped       its pelvis
/ground_truth/person2/mesh           sensor_msgs/PointCloud2          the third body's (``three_people``), and
/ground_truth/person2/keypoints      sensor_msgs/PointCloud2          so on for more people: person1's topics
/ground_truth/person2/pelvis         geometry_msgs/PointStamped       for that person
/ground_truth/object0/box            visualization_msgs/Marker        the box: a CUBE, its pose and size
==================================== ================================ ==========================================

The ``empty`` scene has no entity: no ``/ground_truth/human/*``, no closest-point line, and
``/ground_truth/separation`` says ``min_distance`` = ``inf``, ``entity`` = ``none`` (nothing else).

All ground truth is stamped with the camera frame's stamp, frame ``world``. The same seed gives the same bag
(the bag's own metadata holds no wall-clock time of generation).

Scenarios (:data:`SCENARIOS`; positions in m in world, the robot base at the origin on a 0.8 m table; the
default camera at (3, -1, 1.6) looking at (0, 0.2, 0.9), a 5 m room; the UR5e unless ``urdf`` says otherwise;
:data:`SCENARIO_DEFAULTS` holds each one's duration, camera and room). The distances are the exact ones of
the default config (seed 0); the robot moves regardless of the people, so it can touch them (0 m):

* ``walk_past`` (14 s): case study 2. The person waits 2.5 s at (-2, -1.5) facing the robot, then walks
  behind it along x = -1 (the robot occludes the person), across and back in front of it along x = 1.3 (the
  person occludes the robot), out of view. Closest 0.24 m.
* ``walk_poses`` (10 s): case study 1, for mesh accuracy (not a safety scene: no warm-up, no seed variation):
  a straight path at ``path_x`` with stops to raise an arm and to spread both arms.
* ``reach`` (18.5 s): the person waits 3 s at (0, 2.7), walks up to (1.05, 0), reaches toward the robot
  with the right hand for 6 s (0.1-0.4 m, touched at times), turns and walks back.
* ``head_on`` (14 s; camera (1.75, -3.4, 1.9) beside the approach looking at (1.6, 0.2, 0.9); a 7 m room):
  the person waits 3 s at (3.5, 0.1), 3.5 m from the robot, walks at 1 m/s straight at it, stops with the
  pelvis 1.15 m from the base (0.2-0.45 m from the moving arm, which swings to 0.01 m once), stays 4 s, turns
  and walks back.
* ``swing_arms`` (16 s): the person waits at (0.3, 2.7), walks to (1.45, 0.75), ~0.8-0.9 m from the robot,
  and swings both arms hard for 6 s (alternating, 25 +- 55 deg at 0.9 Hz: the hands up to 4.5 m/s toward
  the robot, 0.2-0.9 m from it), then turns and walks back.
* ``occluded`` (16 s): the person waits at (-1, 2.6), walks to (-0.72, 0.3), behind the robot on the
  camera's line of sight, and reaches toward it for 5 s (0.3-0.45 m): the arm and the table hide up to half
  of the body (``visible_fraction`` down to 0.47).
* ``two_people`` (14 s): ``person0`` stands all the time at (-1.75, -1.75) facing the robot, in full view
  2.2 m from it; ``person1`` (:data:`PERSON1_PHENOTYPE`, a 1.65 m woman in a red shirt) waits at (0.3, 2.7),
  walks up to (0.3, 1.0) from the side, reaches toward the robot for 5 s (0.37-0.43 m), turns and walks back.
* ``carry_box`` (16 s): the person holds a box (:data:`BOX_SIZE`: 0.4 m wide, 0.3 m deep and high, between
  the palms in front of the belly) and carries it from (-1, 2.6), after waiting 3 s, to (0.8, 0.85), the
  box 0.4 m from the robot, waits 4 s, turns (the arm touches the person once) and carries it back.
* ``crossing`` (14 s): ``person0`` waits at (0.3, 2.7), ``person1`` (:data:`PERSON1_PHENOTYPE`) at (-2, -1.4),
  both facing the robot; then they walk across in front of it in opposite directions at 1 m/s, on two lines
  parallel to the image plane (pelvis 0.87 m from the base at the closest on person0's, 1.30 m on person1's,
  the one nearer the camera), timed to pass the image's centre together: at 7.4 s their pelvises are in the
  same image column and person1 hides most of person0 (its visible fraction down to 0.32, below 0.8 for
  0.23 s); they walk on to where the other waited and stand. The arm touches person0 (0 m at 7.8 s);
  person1 comes to 0.31 m.
* ``three_people`` (16 s; its own camera, :data:`THREE_PEOPLE_CAMERA`: low, at (1.9, -0.35, 0.17) in front of
  the table looking slightly up at (-3, 0.5, 1); a 7 m room): ``person0`` stands at (-2.5, -2) facing the
  robot all the time, 2.9 m from it; ``person1`` (:data:`PERSON1_PHENOTYPE`) waits at (-1.8, 2.9), walks up
  to (0.2, 1.05), reaches toward the robot for 5 s (0.23-0.46 m; 0.18 m as it turns away) and walks back;
  ``person2`` (:data:`PERSON2_PHENOTYPE`, a 1.82 m man in a green shirt) waits at (-1.5, -1.15) and from
  6.2 s walks at 1.1 m/s along x = -1.5 behind the robot to (-1.5, 1.6) (1.09 m from it): the table and the
  robot hide it, ``visible_fraction`` < 0.2 for 1.2 s (7.0-8.1 s; 1.3 s at 424x240), down to 0.06, while
  the other two stay in view (visible fraction >= 0.78 all the time). The default camera cannot do that: its
  view over the table hides at most the legs and a strip of a person behind it (``occluded``: 0.47).
* ``side_by_side`` (14 s): two people wait side by side 0.6 m apart at 2.7 m from the robot, walk in
  together and stand 1.0 m from it (pelvis), facing it, where the camera sees them side by side
  (partly overlapping: person0's visible fraction 0.81); ``person0`` (on the pair's right, farther from the
  camera) reaches toward the robot with the right hand, the outer one, for 4.6 s (0.53-0.56 m), while
  ``person1`` (:data:`PERSON1_PHENOTYPE`) stands still (0.62-0.65 m); both turn and walk back (the arm
  swings to 0.23 m of person0 as they turn).
* ``empty`` (10 s): the cell with the robot moving and nobody in it.

**Warm-up**: every safety scenario (:data:`SAFETY_SCENARIOS`: all but ``walk_poses``) starts with every
person standing in view (>= 90 % of the vertices inside the image, not in its left and right 5 %, facing the
robot: BlazePose misses a far person at the image's side or seen from the side) and more than 1.5 m from
the robot for at least 3 s (3.4-5.0 s with the default cameras, also the reach from above with the Indy RP2)
before anyone comes within 1.5 m, so that a monitor's start-up stop latch is released before the approach
(:func:`approach_profile` and :func:`warmup_seconds` compute it from the motions without rendering). That
lengthened ``walk_past`` (10 to 14 s) and ``reach`` (10 to 18.5 s) and changed their start;
:func:`legacy_motion` gives their earlier motions (the person within 1.5 m after less than 1 s, while a
monitor's start-up latch still stops the robot: they hid errors) for short tests; the demo
(:func:`demo_config`) keeps it.

The layout is drawn for a camera on the -y side of the robot (the default's azimuth is -18 deg); a camera
on the +y side (``--camera-height``'s default azimuth is +20 deg) mirrors the scripted paths in y, so that
the people still start in view. ``--seed`` changes the depth noise and, scaled by ``variation``, the
people's starts (+-0.15 m), the path offsets and stopping points (+-0.03..0.1 m), the walking speed (+-5 %)
and the times of waiting and staying (+0..0.5 s) (``walk_poses``, :func:`legacy_motion` and a given
``motion`` are not varied; ``crossing`` and ``side_by_side`` keep their people in step, one speed and one
wait for all). ``people`` keeps some of the scene's people (the scene and its variation are the full one's,
then the others are left out; the box goes with its carrier ``person0``). ``start`` skips into a scene (the
motions and the robot trajectory run on scene time; the bag's clock starts at 0).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from ..core.body_model import BODY_PARTS, AnnyBody, Phenotype, part_colors
from ..core.camera import CameraIntrinsics
from ..core.depth_noise import StereoDepthNoise
from ..core.distance import DistanceResult, RobotGeometry
from ..core.geometry import primitive_mesh
from ..core.kinematics import RobotKinematics
from ..core.robot_model import load_robot_model
from ..core.transforms import matrix_to_quat_xyzw, pose_to_matrix, transform_points
from ..tools.bag_io import BagWriter, Calibration, write_calibration
from .render import MeshObject, Plane, Renderer, look_at
from .trajectory import scripted_trajectory

LABEL_ROOM, LABEL_PERSON, LABEL_ROBOT = 0, 1, 2
LABEL_PERSON1, LABEL_OBJECT = 3, 4  # the second person, the carried box (render labels)
LABEL_PERSON2 = 5  # the third person (a fourth one would be 6, ...: :func:`person_label`)


def person_label(index: int) -> int:
    """The render label of ``person{index}``: :data:`LABEL_PERSON`, :data:`LABEL_PERSON1`, :data:`LABEL_PERSON2`,
    then 6, 7, ... (a person keeps its label when :attr:`SynthConfig.people` drops others)."""
    if index < 0:
        raise ValueError(f"a person's index is >= 0, got {index}")
    return (LABEL_PERSON, LABEL_PERSON1)[index] if index < 2 else LABEL_PERSON2 + index - 2


#: D455 colour stream at 640x480 (typical factory calibration: fx = fy ~ 385 px, principal point at the centre)
D455_640x480 = CameraIntrinsics(640, 480, 385.0, 385.0, 319.5, 239.5)
#: D455 colour stream at 424x240 (the 1280x720 calibration, fx ~ 640 px, scaled by 1/3)
D455_424x240 = CameraIntrinsics(424, 240, 213.0, 213.0, 211.5, 119.5)
RESOLUTIONS = {"640x480": D455_640x480, "424x240": D455_424x240}

SCENARIOS = (
    "walk_past",
    "walk_poses",
    "reach",
    "head_on",
    "swing_arms",
    "occluded",
    "two_people",
    "carry_box",
    "crossing",
    "three_people",
    "side_by_side",
    "empty",
)
#: The scenarios for the safety evaluation (the warm-up rule holds for them).
SAFETY_SCENARIOS = tuple(s for s in SCENARIOS if s != "walk_poses")
#: Warm-up rule: WARMUP_SECONDS s with everyone in view (WARMUP_IN_VIEW of the vertices inside the image, not in
#: its left and right WARMUP_MARGIN: BlazePose misses a far person at the image's side) and farther than
#: WARMUP_NEAR m from the robot before anyone comes closer.
WARMUP_SECONDS, WARMUP_NEAR, WARMUP_IN_VIEW, WARMUP_MARGIN = 3.0, 1.5, 0.9, 0.05

CAMERA_POSITION, CAMERA_TARGET = (3.0, -1.0, 1.6), (0.0, 0.2, 0.9)  # the default camera
#: three_people's camera: low (0.32 m, below the table top) in front of the table, looking slightly up across
#: the robot, so that the table and the robot hide a whole person walking behind them (the default camera's
#: view over the table hides at most the legs and a strip: ``occluded``'s visible fraction stays >= 0.47)
THREE_PEOPLE_CAMERA = ((1.9, -0.35, 0.17), (-3.0, 0.5, 1.0))


@dataclass(frozen=True)
class ScenarioDefaults:
    """What a scenario sets unless the config does: duration s, camera pose (m, world), room size m."""

    duration: float
    camera_position: tuple[float, float, float] = CAMERA_POSITION
    camera_target: tuple[float, float, float] = CAMERA_TARGET
    room: float = 5.0  # the back wall at x = -room / 2, the side walls at y = +-(room / 2 + 0.5)


SCENARIO_DEFAULTS: dict[str, ScenarioDefaults] = {
    "walk_past": ScenarioDefaults(14.0),
    "walk_poses": ScenarioDefaults(10.0),
    "reach": ScenarioDefaults(18.5),
    "head_on": ScenarioDefaults(14.0, (1.75, -3.4, 1.9), (1.6, 0.2, 0.9), room=7.0),
    "swing_arms": ScenarioDefaults(16.0),
    "occluded": ScenarioDefaults(16.0),
    "two_people": ScenarioDefaults(14.0),
    "carry_box": ScenarioDefaults(16.0),
    "crossing": ScenarioDefaults(14.0),
    "three_people": ScenarioDefaults(16.0, THREE_PEOPLE_CAMERA[0], THREE_PEOPLE_CAMERA[1], room=7.0),
    "side_by_side": ScenarioDefaults(14.0),
    "empty": ScenarioDefaults(10.0),
}

#: The second person of ``two_people``: a shorter woman in a red shirt.
PERSON1_PHENOTYPE = Phenotype(height_m=1.65, build=0.35, gender=1.0, age_years=40.0)
PERSON1_SHIRT = (0.70, 0.18, 0.15)
#: The third person of ``three_people``: a taller, heavier, older man in a green shirt.
PERSON2_PHENOTYPE = Phenotype(height_m=1.82, build=0.65, gender=0.0, age_years=55.0)
PERSON2_SHIRT = (0.20, 0.50, 0.22)
BOX_SIZE = (0.3, 0.4, 0.3)  # m: depth (along the carrier's facing), width (across), height

Targets = dict[str, tuple[str, list[float]]]


# ----------------------------------------------------------------------------------------------- motion
def _dir(angle_fwd_deg: float, side: float = 0.0) -> list[float]:
    """Body-frame direction of a limb swung ``angle_fwd_deg`` forward from hanging down (X left, Y back)."""
    a = math.radians(angle_fwd_deg)
    return [side, -math.sin(a), -math.cos(a)]


def gait_targets(phase: float, amplitude: float = 1.0) -> Targets:
    """Pose targets of walking at gait ``phase`` (rad); ``amplitude`` 0 = standing still."""
    s, c = math.sin(phase), math.cos(phase)
    hip, knee, arm = 24.0 * amplitude, 38.0 * amplitude, 18.0 * amplitude
    t = {}
    for side, sign in (("L", 1.0), ("R", -1.0)):
        a = hip * sign * s
        k = knee * max(0.0, sign * c)  # the knee bends while the leg swings forward
        t[f"upperleg01.{side}"] = (f"lowerleg01.{side}", _dir(a))
        t[f"lowerleg01.{side}"] = (f"foot.{side}", _dir(a - k))
        b = -arm * sign * s
        t[f"upperarm01.{side}"] = (f"lowerarm01.{side}", _dir(b, 0.22 * sign))
        t[f"lowerarm01.{side}"] = (f"wrist.{side}", _dir(b + 20.0, 0.15 * sign))
    return t


STILL_POSES: dict[str, Targets] = {
    "raise": {
        "upperarm01.L": ("lowerarm01.L", [0.35, 0.0, 1.0]),
        "lowerarm01.L": ("wrist.L", [0.2, -0.1, 1.0]),
        "upperarm01.R": ("lowerarm01.R", [-0.27, 0.0, -1.0]),
        "lowerarm01.R": ("wrist.R", [-0.2, -0.25, -1]),
    },
    "reach": {
        "upperarm01.R": ("lowerarm01.R", [-0.1, -1.0, 0.0]),
        "lowerarm01.R": ("wrist.R", [-0.05, -1.0, 0.05]),
        "upperarm01.L": ("lowerarm01.L", [0.27, 0.0, -1.0]),
        "lowerarm01.L": ("wrist.L", [0.2, -0.25, -1]),
    },
    "arms_out": {
        "upperarm01.L": ("lowerarm01.L", [1.0, 0.0, 0.0]),
        "lowerarm01.L": ("wrist.L", [1.0, -0.1, 0.0]),
        "upperarm01.R": ("lowerarm01.R", [-1.0, 0.0, 0.0]),
        "lowerarm01.R": ("wrist.R", [-1.0, -0.1, 0]),
    },
    # both forearms forward, the hands at the sides of a 0.4 m wide box held in front of the belly
    "carry": {
        "upperarm01.L": ("lowerarm01.L", [0.15, -0.25, -1.0]),
        "lowerarm01.L": ("wrist.L", [0.2, -1.0, -0.2]),
        "upperarm01.R": ("lowerarm01.R", [-0.15, -0.25, -1.0]),
        "lowerarm01.R": ("wrist.R", [-0.2, -1.0, -0.2]),
    },
}
SWING_HZ, SWING_DEG = 0.9, 55.0  # swing_arms: each arm swings 25 +- 55 deg forward of hanging, alternating


def arm_targets(action: str, tau: float) -> Targets:
    """Arm targets of ``action`` (a :data:`STILL_POSES` name, or ``swing``) ``tau`` s into it."""
    if action != "swing":
        return dict(STILL_POSES[action])
    s = math.sin(2 * math.pi * SWING_HZ * tau)
    t = {}
    for side, sign in (("L", 1.0), ("R", -1.0)):
        a = 25.0 + SWING_DEG * sign * s
        t[f"upperarm01.{side}"] = (f"lowerarm01.{side}", _dir(a, 0.22 * sign))
        t[f"lowerarm01.{side}"] = (f"wrist.{side}", _dir(a + 35.0, 0.12 * sign))
    return t


class Motion(Protocol):
    """A person's scripted motion: ``state(t)`` = (position xy, yaw rad, pose targets, walking speed m/s)."""

    def state(self, t: float) -> tuple[NDArray[np.float64], float, Targets, float]: ...


@dataclass(frozen=True)
class PathMotion:
    """Walk a polyline of ``waypoints`` (x, y) in world at ``speed`` m/s; ``stops`` = (time s, duration s,
    pose name) pause the walk and hold a still pose (turning in place toward ``face_target`` if given)."""

    waypoints: tuple[tuple[float, float], ...]
    speed: float = 1.0
    stops: tuple[tuple[float, float, str], ...] = ()
    face_target: tuple[float, float] | None = None

    def _walked(self, t: float) -> tuple[float, str | None]:
        """Distance walked by time t and the still pose held then (None while walking)."""
        walk_t, pose = t, None
        for start, dur, name in self.stops:
            if t >= start + dur:
                walk_t -= dur
            elif t >= start:
                walk_t -= t - start
                pose = name
        return max(0.0, walk_t) * self.speed, pose

    def state(self, t: float) -> tuple[NDArray[np.float64], float, Targets, float]:
        """(position xy, yaw rad, pose targets, speed m/s) at time t."""
        s, pose = self._walked(t)
        pts = np.asarray(self.waypoints, dtype=np.float64)
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        s = min(s, cum[-1])
        k = int(np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1))
        frac = (s - cum[k]) / seg[k] if seg[k] > 0 else 0.0
        pos = pts[k] + frac * (pts[k + 1] - pts[k])
        d = pts[k + 1] - pts[k]
        yaw = math.atan2(d[1], d[0])
        # blend the heading over 0.5 m around each corner
        if k + 1 < len(seg) and cum[k + 1] - s < 0.5:
            d2 = pts[k + 2] - pts[k + 1]
            w = 1.0 - (cum[k + 1] - s) / 0.5
            yaw = math.atan2(
                (1 - w) * math.sin(yaw) + w * math.sin(math.atan2(d2[1], d2[0])),
                (1 - w) * math.cos(yaw) + w * math.cos(math.atan2(d2[1], d2[0])),
            )
        walking = pose is None and s < cum[-1]
        if pose is not None and self.face_target is not None:
            yaw = math.atan2(self.face_target[1] - pos[1], self.face_target[0] - pos[0])
        cadence_hz = 0.9  # gait cycles per second of walking
        phase = 2 * math.pi * cadence_hz * s / max(self.speed, 1e-6)
        targets = gait_targets(phase, 1.0 if walking else 0.0) if pose is None else STILL_POSES[pose]
        return pos, yaw, targets, self.speed if walking else 0.0


@dataclass(frozen=True)
class Leg:
    """One part of a :class:`ScriptMotion`: ``duration`` s at constant speed from ``start`` to ``end`` (x, y,
    world; None: standing at ``start``), facing ``face`` (a world point) if given, else the walking direction
    (standing: the heading before). ``arms``: "" swing with the gait (hang when standing), or an
    :func:`arm_targets` action (its time counts from the leg's start)."""

    duration: float
    start: tuple[float, float]
    end: tuple[float, float] | None = None
    face: tuple[float, float] | None = None
    arms: str = ""


@dataclass(frozen=True)
class ScriptMotion:
    """A person's motion as a sequence of :class:`Leg`; after the last one the person stands where it ended.

    The heading turns smoothly at each leg's start (over ``turn`` s, longer for a large turn: at most
    ``turn_rate`` deg/s) and the pose blends over ``blend`` s from the previous leg's, so nothing jumps
    between two frames. The gait phase follows the distance walked (one cycle per ``stride`` m: 0.9 Hz at
    1 m/s)."""

    legs: tuple[Leg, ...]
    turn: float = 0.6
    turn_rate: float = 300.0
    blend: float = 0.4
    stride: float = 1.1

    def __post_init__(self) -> None:
        if not self.legs or any(leg.duration <= 0 for leg in self.legs):
            raise ValueError("a ScriptMotion needs legs of positive duration")
        starts = np.concatenate([[0.0], np.cumsum([leg.duration for leg in self.legs])])
        walked = np.concatenate([[0.0], np.cumsum([self._length(leg) for leg in self.legs])])
        object.__setattr__(self, "_starts", starts)
        object.__setattr__(self, "_walked", walked)

    @property
    def total(self) -> float:
        """The time the legs take, s."""
        return float(self._starts[-1])  # type: ignore[attr-defined]

    @staticmethod
    def _length(leg: Leg) -> float:
        return 0.0 if leg.end is None else math.dist(leg.start, leg.end)

    def _pos(self, i: int, tau: float) -> NDArray[np.float64]:
        leg = self.legs[i]
        a = np.asarray(leg.start, dtype=np.float64)
        if leg.end is None:
            return a
        return a + (np.asarray(leg.end, dtype=np.float64) - a) * min(1.0, max(0.0, tau / leg.duration))

    def _heading(self, i: int, tau: float) -> float:
        """Leg i's own heading at tau (no turn blending)."""
        leg = self.legs[i]
        if leg.face is not None:
            p = self._pos(i, tau)
            return math.atan2(leg.face[1] - p[1], leg.face[0] - p[0])
        if leg.end is not None and self._length(leg) > 1e-9:
            return math.atan2(leg.end[1] - leg.start[1], leg.end[0] - leg.start[0])
        for j in range(i - 1, -1, -1):  # standing: the heading before
            if self.legs[j].face is not None or self._length(self.legs[j]) > 1e-9:
                return self._heading(j, self.legs[j].duration)
        for j in range(i + 1, len(self.legs)):  # the first leg standing: the heading of the first move
            if self.legs[j].face is not None or self._length(self.legs[j]) > 1e-9:
                return self._heading(j, 0.0)
        return 0.0

    def _raw_targets(self, i: int, tau: float) -> Targets:
        leg = self.legs[i]
        moving = self._length(leg) > 1e-9 and tau < leg.duration
        s = float(self._walked[i]) + self._length(leg) * min(1.0, tau / leg.duration)  # type: ignore[attr-defined]
        t = gait_targets(2 * math.pi * s / self.stride, 1.0 if moving else 0.0)
        if leg.arms:
            t.update(arm_targets(leg.arms, tau))
        return t

    def state(self, t: float) -> tuple[NDArray[np.float64], float, Targets, float]:
        """(position xy, yaw rad, pose targets, walking speed m/s) at time t."""
        starts = self._starts  # type: ignore[attr-defined]
        i = int(np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(self.legs) - 1))
        leg = self.legs[i]
        tau = max(0.0, t - float(starts[i]))
        pos = self._pos(i, tau)
        yaw = self._heading(i, tau)
        targets = self._raw_targets(i, tau)
        if i > 0:
            prev = self._heading(i - 1, self.legs[i - 1].duration)
            turn = math.remainder(yaw - prev, 2 * math.pi)
            # smoothstep's peak rate is 1.5 x the mean: the turn takes long enough to stay below turn_rate
            w = _smoothstep(tau / max(self.turn, 1.5 * abs(turn) / math.radians(self.turn_rate)))
            if w < 1.0:
                yaw = prev + w * turn
            w = _smoothstep(tau / self.blend)
            if w < 1.0:
                targets = _blend_targets(self._raw_targets(i - 1, self.legs[i - 1].duration), targets, w)
        moving = leg.end is not None and tau < leg.duration
        return pos, yaw, targets, (self._length(leg) / leg.duration if moving else 0.0)


def _smoothstep(x: float) -> float:
    x = min(1.0, max(0.0, x))
    return x * x * (3.0 - 2.0 * x)


def _blend_targets(a: Targets, b: Targets, w: float) -> Targets:
    """Targets between ``a`` (w = 0) and ``b`` (w = 1): the directions interpolated (normalised lerp)."""
    out = dict(a)
    for k, (end, db) in b.items():
        if k not in a:
            out[k] = (end, db)
            continue
        ua = np.asarray(a[k][1], dtype=np.float64)
        ub = np.asarray(db, dtype=np.float64)
        d = (1.0 - w) * ua / np.linalg.norm(ua) + w * ub / np.linalg.norm(ub)
        n = float(np.linalg.norm(d))
        out[k] = (end, (d / n).tolist() if n > 1e-6 else list(db))
    return out


def _velocity(motion: Motion, t: float, h: float = 0.02) -> NDArray[np.float64]:
    """The horizontal velocity (3,) of a motion's position at t (central difference), m/s."""
    a, b = motion.state(max(0.0, t - h))[0], motion.state(t + h)[0]
    v = (np.asarray(b) - np.asarray(a)) / (t + h - max(0.0, t - h))
    return np.array([v[0], v[1], 0.0])


def legacy_motion(scenario: str, walk_speed: float = 1.0) -> PathMotion:
    """The motion of ``walk_past`` or ``reach`` before the warm-up rule: the person comes within 1.5 m of the
    robot in under 1 s, while a monitor's start-up latch still stops it (for short tests, and the demo)."""
    if scenario == "walk_past":
        # behind the robot (the robot occludes the person), across, then in front (the person occludes it)
        return PathMotion(((-1.0, -1.9), (-1.0, 1.5), (1.3, 1.5), (1.3, -2.4)), speed=walk_speed)
    if scenario == "reach":
        return PathMotion(((1.9, -1.2), (1.05, 0.0)), speed=0.8, stops=((2.0, 6.0, "reach"),), face_target=(0.0, 0.0))
    raise ValueError(f"no legacy motion for {scenario!r} (walk_past, reach)")


# ----------------------------------------------------------------------------------------------- scene
@dataclass(frozen=True)
class Person:
    """A person of a scene: the motion, the body's phenotype and the shirt colour."""

    motion: Motion
    phenotype: Phenotype
    shirt: tuple[float, float, float] = (0.15, 0.35, 0.70)


@dataclass(frozen=True)
class Scene:
    """What moves in a scenario: the people (``person0`` first) and an optional box carried by ``person0``.

    ``ids``: each person's index in the full scenario (its name is ``person{id}``), None: 0, 1, ... (all of
    them); :meth:`select` keeps some of them under their names."""

    people: tuple[Person, ...]
    box: tuple[float, float, float] | None = None  # size (depth, width, height) m
    ids: tuple[int, ...] | None = None

    def person_ids(self) -> tuple[int, ...]:
        """The people's indices in the full scenario (``person{id}``), in the scene's order."""
        return tuple(range(len(self.people))) if self.ids is None else self.ids

    def entities(self) -> list[str]:
        return [f"person{i}" for i in self.person_ids()] + (["object0"] if self.box is not None else [])

    def select(self, keep: Sequence[int]) -> Scene:
        """The scene with only the people whose ids are in ``keep`` (in the scene's order, names kept); the
        box goes with its carrier ``person0``. ValueError for an id the scene does not have."""
        ids = self.person_ids()
        missing = sorted(set(keep) - set(ids))
        if missing:
            raise ValueError(f"the scene has no person {missing} (it has {', '.join(map(str, ids))})")
        kept = [(i, p) for i, p in zip(ids, self.people, strict=True) if i in keep]
        box = self.box if 0 in keep else None
        return Scene(tuple(p for _, p in kept), box, tuple(i for i, _ in kept))


class _Layout:
    """Scene coordinates relative to the robot base, mirrored in y for a camera on the +y side, and the
    seed's small variations."""

    def __init__(self, cfg: SynthConfig) -> None:
        bx, by = cfg.robot_base[0], cfg.robot_base[1]
        cam = cfg.camera_position
        assert cam is not None
        self.base = (bx, by)
        self.sy = -1.0 if math.atan2(cam[1] - by, cam[0] - bx) > 0.0 else 1.0
        # the scene's own stream ([seed, f] are the frames' noise streams)
        self.rng = np.random.default_rng([cfg.seed, 2**31, 7])
        self.scale = cfg.variation

    def p(self, x: float, y: float) -> tuple[float, float]:
        """A scene point (relative to the robot base, for the -y camera side) in world."""
        return (self.base[0] + x, self.base[1] + self.sy * y)

    def j(self, a: float) -> float:
        """A variation uniform in [-a, a] (times ``variation``)."""
        return float(self.rng.uniform(-a, a)) * self.scale

    def later(self, a: float) -> float:
        """A variation uniform in [0, a] (times ``variation``): waits only ever get longer."""
        return float(self.rng.uniform(0.0, a)) * self.scale


def _walk(a: tuple[float, float], b: tuple[float, float], speed: float, **kw: Any) -> Leg:
    return Leg(math.dist(a, b) / speed, a, b, **kw)


def _scene_walk_past(cfg: SynthConfig, L: _Layout) -> Scene:
    # waits behind the robot, left, facing it (BlazePose misses a far person seen from the side); then the
    # legacy path: behind the robot, across, in front of it
    v = cfg.walk_speed * (1.0 + L.j(0.05))
    xa, xb = -1.0 + L.j(0.1), 1.3 + L.j(0.1)
    pts = [L.p(-2.0 + L.j(0.1), -1.5 + L.j(0.1)), L.p(xa, -1.9), L.p(xa, 1.5), L.p(xb, 1.5), L.p(xb, -2.4)]
    legs = [Leg(2.5 + L.later(0.5), pts[0], face=L.p(0, 0))]
    legs += [_walk(a, b, v) for a, b in zip(pts[:-1], pts[1:], strict=True)]
    return Scene((Person(ScriptMotion(tuple(legs)), cfg.phenotype),))


def _approach_and_back(
    start: tuple[float, float],
    spot: tuple[float, float],
    face: tuple[float, float],
    speed: float,
    wait: float,
    stay: float,
    arms: str = "",
) -> ScriptMotion:
    """Wait at ``start`` facing ``face``, walk to ``spot``, stay there ``stay`` s facing ``face`` (doing
    ``arms``), turn round (1 s) and walk back (``carry``: the arms hold the box all the time)."""
    held = "carry" if arms == "carry" else ""
    return ScriptMotion(
        (
            Leg(wait, start, face=face, arms=held),
            _walk(start, spot, speed, arms=held),
            Leg(stay, spot, face=face, arms=arms),
            Leg(1.0, spot, face=start, arms=held),
            _walk(spot, start, speed, arms=held),
        )
    )


def _scene_reach(cfg: SynthConfig, L: _Layout) -> Scene:
    start = L.p(0.0 + L.j(0.15), 2.7 + L.j(0.1))
    spot = L.p(1.05 + L.j(0.05), 0.0 + L.j(0.05))
    m = _approach_and_back(start, spot, L.p(0, 0), 0.8 * (1 + L.j(0.05)), 3.0 + L.later(0.5), 6.0, "reach")
    return Scene((Person(m, cfg.phenotype),))


def _scene_head_on(cfg: SynthConfig, L: _Layout) -> Scene:
    # along -x straight at the robot, seen from the side: from 3.5 m out to the pelvis 1.15 m from the base
    y = 0.1 + L.j(0.05)
    start, spot = L.p(3.5 + L.j(0.1), y), L.p(1.15 + L.j(0.03), y)
    m = _approach_and_back(start, spot, L.p(0, 0), 1.0 * (1 + L.j(0.05)), 3.0 + L.later(0.5), 4.0 + L.later(0.5))
    return Scene((Person(m, cfg.phenotype),))


def _scene_swing_arms(cfg: SynthConfig, L: _Layout) -> Scene:
    start = L.p(0.3 + L.j(0.15), 2.7 + L.j(0.1))
    spot = L.p(1.45 + L.j(0.05), 0.75 + L.j(0.05))
    m = _approach_and_back(start, spot, L.p(0, 0), 0.9 * (1 + L.j(0.05)), 3.0 + L.later(0.5), 6.0, "swing")
    return Scene((Person(m, cfg.phenotype),))


def _scene_occluded(cfg: SynthConfig, L: _Layout) -> Scene:
    start = L.p(-1.0 + L.j(0.15), 2.6 + L.j(0.1))
    spot = L.p(-0.72 + L.j(0.03), 0.3 + L.j(0.05))
    m = _approach_and_back(start, spot, L.p(0, 0), 0.8 * (1 + L.j(0.05)), 3.0 + L.later(0.5), 5.0, "reach")
    return Scene((Person(m, cfg.phenotype),))


def _scene_two_people(cfg: SynthConfig, L: _Layout) -> Scene:
    # person0: stands in full view away from the robot (facing it), all the time
    p0 = L.p(-1.75 + L.j(0.1), -1.75 + L.j(0.1))
    still = ScriptMotion((Leg(1.0, p0, face=L.p(0, 0)),))
    # person1: waits at the side, walks up to the robot, reaches toward it, walks back
    start = L.p(0.3 + L.j(0.15), 2.7 + L.j(0.1))
    spot = L.p(0.3 + L.j(0.05), 1.0 + L.j(0.05))
    m = _approach_and_back(start, spot, L.p(0, 0), 0.9 * (1 + L.j(0.05)), 3.0 + L.later(0.5), 5.0, "reach")
    return Scene((Person(still, cfg.phenotype), Person(m, PERSON1_PHENOTYPE, PERSON1_SHIRT)))


def _scene_carry_box(cfg: SynthConfig, L: _Layout) -> Scene:
    start = L.p(-1.0 + L.j(0.15), 2.6 + L.j(0.1))
    spot = L.p(0.8 + L.j(0.05), 0.85 + L.j(0.05))
    v, wait, stay = 0.8 * (1 + L.j(0.05)), 3.0 + L.later(0.5), 4.0 + L.later(0.5)
    m = _approach_and_back(start, spot, L.p(0, 0), v, wait, stay, "carry")
    return Scene((Person(m, cfg.phenotype),), box=BOX_SIZE)


def _route(
    start: tuple[float, float],
    points: Sequence[tuple[float, float]],
    speed: float,
    wait: float,
    face: tuple[float, float],
    end_face: tuple[float, float] | None = None,
) -> ScriptMotion:
    """Wait ``wait`` s at ``start`` facing ``face``, walk the polyline ``points`` at ``speed``, then turn to
    ``end_face`` (default ``face``) and stand."""
    pts = [start, *points]
    legs = [Leg(wait, start, face=face)] + [_walk(a, b, speed) for a, b in zip(pts[:-1], pts[1:], strict=True)]
    return ScriptMotion((*legs, Leg(1.0, pts[-1], face=end_face or face)))


def _polyline_length(points: Sequence[tuple[float, float]]) -> float:
    return sum(math.dist(a, b) for a, b in zip(points[:-1], points[1:], strict=True))


#: The default camera's horizontal image direction (to the image's left, +y side) and the direction toward it,
#: from its target (unit, world xy).
_IMAGE_U, _TOWARD_CAMERA = (0.371, 0.928), (0.928, -0.371)


def _scene_crossing(cfg: SynthConfig, L: _Layout) -> Scene:
    # two lines parallel to the image plane in front of the robot, person0 on the far one (from the camera),
    # person1 on the near one; they walk them in opposite directions and pass the image's centre at the same
    # time (the near one hides part of the far one), then walk on to where the other started and stand
    u, w = _IMAGE_U, _TOWARD_CAMERA
    c = (0.0, 0.2)  # the default camera's target

    def q(r: float, s: float) -> tuple[float, float]:
        return L.p(c[0] + r * w[0] + s * u[0], c[1] + r * w[1] + s * u[1])

    v = 1.0 * (1 + L.j(0.05))
    r0, r1 = 0.9 + L.j(0.05), 1.35 + L.j(0.05)
    w0 = L.p(0.3 + L.j(0.1), 2.7 + L.j(0.1))  # person0 waits on the +y side, person1 far back on the -y side
    w1 = L.p(-2.0 + L.j(0.1), -1.4 + L.j(0.1))
    a0, b0 = q(r0, 1.2), q(r0, -1.2)
    a1, b1 = q(r1, -1.0), q(r1, 1.0)
    to_mid0, to_mid1 = _polyline_length([w0, a0]) + 1.2, _polyline_length([w1, a1]) + 1.0
    t_cross = 3.0 + L.later(0.5) + max(to_mid0, to_mid1) / v
    face = L.p(0, 0)
    m0 = _route(w0, [a0, b0, w1], v, t_cross - to_mid0 / v, face)
    m1 = _route(w1, [a1, b1, w0], v, t_cross - to_mid1 / v, face)
    return Scene((Person(m0, cfg.phenotype), Person(m1, PERSON1_PHENOTYPE, PERSON1_SHIRT)))


def _scene_three_people(cfg: SynthConfig, L: _Layout) -> Scene:
    # person0 stands far away (3 m) in full view, person1 comes near the robot and reaches toward it,
    # person2 walks behind the robot on the camera's line of sight (the table and the robot hide it)
    face = L.p(0, 0)
    p0 = L.p(-2.5 + L.j(0.1), -2.0 + L.j(0.1))
    m0 = ScriptMotion((Leg(1.0, p0, face=face),))
    start1, spot1 = L.p(-1.8 + L.j(0.1), 2.9 + L.j(0.1)), L.p(0.2 + L.j(0.05), 1.05 + L.j(0.05))
    m1 = _approach_and_back(start1, spot1, face, 0.9 * (1 + L.j(0.05)), 3.0 + L.later(0.5), 5.0, "reach")
    x2 = -1.52 + L.j(0.05)
    start2, end2 = L.p(x2, -1.15 + L.j(0.05)), L.p(x2, 1.6 + L.j(0.05))
    m2 = _route(start2, [end2], 1.1 * (1 + L.j(0.05)), 6.0 + L.later(0.5), face)
    return Scene(
        (
            Person(m0, cfg.phenotype),
            Person(m1, PERSON1_PHENOTYPE, PERSON1_SHIRT),
            Person(m2, PERSON2_PHENOTYPE, PERSON2_SHIRT),
        )
    )


def _scene_side_by_side(cfg: SynthConfig, L: _Layout) -> Scene:
    # two people walk in side by side, stand 0.6 m apart about 1 m from the robot facing it; person0 (on the
    # pair's right, the farther from the camera) reaches toward the robot with the right hand (the outer one:
    # the arm does not cross person1), person1 stands still; both turn and walk back together
    th = math.radians(100.0 + L.j(3.0))  # the pair's direction from the robot (the camera sees them side by side)
    r = 0.92 + L.j(0.05)
    d, side = (math.cos(th), math.sin(th)), (math.sin(th), -math.cos(th))  # toward the pair, to the pair's left
    half = 0.3 + L.j(0.02)
    far = 2.7 + L.j(0.1)
    v, wait, stay = 0.9 * (1 + L.j(0.05)), 3.0 + L.later(0.5), 4.5 + L.later(0.5)
    face = L.p(0, 0)
    people = []
    for k, sign in enumerate((-1.0, 1.0)):  # person0 on the pair's right, person1 on its left (toward the camera)
        start = L.p(far * d[0] + sign * half * side[0], far * d[1] + sign * half * side[1])
        spot = L.p(r * d[0] + sign * half * side[0], r * d[1] + sign * half * side[1])
        people.append(_approach_and_back(start, spot, face, v, wait, stay, "reach" if k == 0 else ""))
    return Scene((Person(people[0], cfg.phenotype), Person(people[1], PERSON1_PHENOTYPE, PERSON1_SHIRT)))


_SCENES: dict[str, Callable[[SynthConfig, _Layout], Scene]] = {
    "walk_past": _scene_walk_past,
    "reach": _scene_reach,
    "head_on": _scene_head_on,
    "swing_arms": _scene_swing_arms,
    "occluded": _scene_occluded,
    "two_people": _scene_two_people,
    "carry_box": _scene_carry_box,
    "crossing": _scene_crossing,
    "three_people": _scene_three_people,
    "side_by_side": _scene_side_by_side,
}


# ----------------------------------------------------------------------------------------------- config
@dataclass(frozen=True)
class SynthConfig:
    """One scenario. Lengths m, angles deg, times s. ``duration``, ``camera_position``, ``camera_target`` and
    ``room`` left None take the scenario's (:data:`SCENARIO_DEFAULTS`; resolved at construction, so a
    ``dataclasses.replace(cfg, scenario="empty")`` is the same cell empty). ``motion`` replaces ``person0``'s scripted
    motion; ``start`` is the scene time of the first frame (the bag's clock still starts at 0); ``variation``
    scales the seed's variation of the scripted motions (0: the nominal scene). ``people`` keeps only those of
    the scene's people (their indices: ``person{i}``; None: all of them) under their names, so that a bag of
    the scene without some of them compares with the full one (the seed's variation is the full scene's)."""

    scenario: str = "walk_past"
    duration: float | None = None
    fps: float = 30.0
    joint_rate: float = 100.0
    seed: int = 0
    camera: CameraIntrinsics = D455_640x480
    camera_position: tuple[float, float, float] | None = None
    camera_target: tuple[float, float, float] | None = None
    urdf: str = "package://rgbd_human_ssm/urdf/ur5e.urdf"
    robot_base: tuple[float, float, float] = (0.0, 0.0, 0.75)
    table_size: tuple[float, float, float] = (0.8, 0.8, 0.75)
    phenotype: Phenotype = field(default_factory=Phenotype)
    motion: Motion | None = None
    noise: StereoDepthNoise = field(default_factory=StereoDepthNoise)
    gt_mesh_every: int = 1
    walk_speed: float = 1.0
    path_x: float = 1.4  # walk_poses: the straight path's x in world (its distance from the robot), m
    storage: str = "mcap"
    compress: bool = True
    start: float = 0.0
    variation: float = 1.0
    room: float | None = None  # m: the back wall at x = -room / 2, the side walls at y = +-(room / 2 + 0.5)
    people: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        if self.scenario not in SCENARIOS:
            raise ValueError(f"unknown scenario {self.scenario!r} (use one of {', '.join(SCENARIOS)})")
        if self.people is not None:
            keep = tuple(int(i) for i in self.people)
            if not keep or min(keep) < 0 or len(set(keep)) != len(keep):
                raise ValueError(f"people: distinct person indices >= 0, at least one, got {self.people}")
            if self.scenario == "empty":
                raise ValueError("the empty scenario has nobody to keep")
            object.__setattr__(self, "people", keep)
        d = SCENARIO_DEFAULTS[self.scenario]
        # resolved here, so that dataclasses.replace(cfg, scenario="empty") keeps the camera and the room
        for name in ("duration", "camera_position", "camera_target", "room"):
            if getattr(self, name) is None:
                object.__setattr__(self, name, getattr(d, name))
        if self.scenario == "empty" and self.motion is not None:
            raise ValueError("the empty scenario has nobody to move")

    def resolved_scene(self) -> Scene:
        """The people and objects of the scenario (``motion``, if given, moves ``person0``; ``people``, if
        given, keeps those: ValueError for an index the scenario does not have, or for dropping ``person0``
        while ``motion`` moves it)."""
        if self.scenario == "empty":
            return Scene(())
        if self.scenario == "walk_poses":
            scene = Scene((Person(self._walk_poses(), self.phenotype),))
        else:
            scene = _SCENES[self.scenario](self, _Layout(self))
        if self.motion is not None:
            p0 = scene.people[0]
            scene = Scene((Person(self.motion, p0.phenotype, p0.shirt), *scene.people[1:]), scene.box)
        if self.people is not None:
            if self.motion is not None and 0 not in self.people:
                raise ValueError("motion moves person0, which people= drops")
            scene = scene.select(self.people)
        return scene

    def resolved_motion(self) -> Motion | None:
        """The first person's motion: ``person0``'s unless ``people`` drops it (None in the empty scenario)."""
        scene = self.resolved_scene()
        return scene.people[0].motion if scene.people else None

    def _walk_poses(self) -> PathMotion:
        return PathMotion(
            ((self.path_x, -2.4), (self.path_x, 2.4)),
            speed=0.8,
            stops=((2.0, 2.0, "raise"), (5.5, 2.0, "arms_out")),
        )


# ------------------------------------------------------------------------------------------ generation
@dataclass
class SynthStats:
    """What a generation produced."""

    frames: int = 0
    joint_states: int = 0
    seconds: float = 0.0
    render_ms: list[float] = field(default_factory=list)
    min_distance_m: float = math.inf
    bag_bytes: int = 0


def _room(cell: float = 5.0) -> list[Plane]:
    return [
        Plane((0.0, 0.0, 1.0), 0.0, (0.55, 0.55, 0.52), (0.45, 0.45, 0.43), 0.5, LABEL_ROOM),  # floor
        Plane((1.0, 0.0, 0.0), -cell / 2, (0.78, 0.76, 0.72), None, 0.5, LABEL_ROOM),  # wall behind the robot
        Plane((0.0, 1.0, 0.0), cell / 2 + 0.5, (0.70, 0.74, 0.78), None, 0.5, LABEL_ROOM),  # side wall
        Plane((0.0, 1.0, 0.0), -cell / 2 - 0.5, (0.74, 0.70, 0.66), None, 0.5, LABEL_ROOM),  # other side wall
    ]


@dataclass
class EntityState:
    """One entity at one time: its mesh (world), and for a person the posed body output."""

    name: str
    kind: str  # "person" or "box"
    label: int
    vertices: NDArray[np.float64]
    faces: NDArray[np.int64]
    root: NDArray[np.float64]  # the pelvis, or the box centre
    velocity: NDArray[np.float64]  # the walking velocity (horizontal; the box: its carrier's), m/s
    speed: float = 0.0  # walking speed
    posed: dict[str, NDArray[np.float64]] | None = None
    pose: NDArray[np.float64] | None = None  # the box: T_world_box (4, 4)


@dataclass
class EntityTruth:
    """An entity's separation from the robot."""

    entity: EntityState
    result: DistanceResult
    part: str
    speed_toward: float


class _Scenario:
    """The scene's people, objects and robot posed at a time, and their exact separation (no rendering)."""

    def __init__(self, cfg: SynthConfig, body: AnnyBody | None = None) -> None:
        self.cfg = cfg
        self.body = body or AnnyBody(threads=1)
        self.scene = cfg.resolved_scene()
        self.motion = self.scene.people[0].motion if self.scene.people else None
        self.model = load_robot_model(cfg.urdf)
        self.kin = RobotKinematics(self.model)
        self.geo = RobotGeometry(self.model.collision_shapes)
        self.geo_box = RobotGeometry(self.model.collision_shapes)  # its own: each caches one mesh's topology
        self.T_world_robot = pose_to_matrix(cfg.robot_base, (0.0, 0.0, 0.0, 1.0))
        self.lower, self.upper = self.model.limits()
        self.T_world_cam = look_at(cfg.camera_position, cfg.camera_target)  # type: ignore[arg-type]
        self._posed: dict[int, tuple[Any, dict[str, NDArray[np.float64]]]] = {}
        parts = self.body.part_of_vertex
        self._hands = (parts == BODY_PARTS.index("hand_left"), parts == BODY_PARTS.index("hand_right"))
        if self.scene.box is not None:
            self.box_v, self.box_f = primitive_mesh("box", size=np.asarray(self.scene.box))
            g = np.linspace(-0.5, 0.5, 7)  # surface samples of the unit box, for its view fractions
            a, b = (x.ravel() for x in np.meshgrid(g, g))
            faces = []
            for ax in range(3):
                for sgn in (-0.5, 0.5):
                    f = np.zeros((len(a), 3))
                    f[:, ax] = sgn
                    f[:, (ax + 1) % 3], f[:, (ax + 2) % 3] = a, b
                    faces.append(f)
            self.box_samples = np.unique(np.vstack(faces), axis=0) * np.asarray(self.scene.box)

    def robot(self, t: float) -> NDArray[np.float64]:
        """The robot's shape poses (S, 4, 4) in world at scene time t."""
        q = scripted_trajectory(self.lower, self.upper, t)
        return self.T_world_robot @ self.kin.shape_transforms(q)

    def entities(self, t: float) -> list[EntityState]:
        """Every entity of the scene at scene time t (the people in the scene's order, ``person0`` first)."""
        body = self.body
        out = []
        for i, (pid, person) in enumerate(zip(self.scene.person_ids(), self.scene.people, strict=True)):
            pos, yaw, targets, speed = person.motion.state(t)
            ph = person.phenotype
            key = (float(pos[0]), float(pos[1]), float(yaw), targets, ph)
            last = self._posed.get(i)
            if last is not None and last[0] == key:  # standing still: posed once (no other body's shape between)
                posed = last[1]
            else:
                posed = body.place(body.forward(body.aim_pose(targets, ph), ph), pos, yaw)
                self._posed[i] = (key, posed)
            out.append(
                EntityState(
                    f"person{pid}",
                    "person",
                    person_label(pid),
                    posed["vertices"],
                    body.faces,
                    posed["joints"][0],
                    _velocity(person.motion, t),
                    speed,
                    posed,
                )
            )
            if pid == 0 and self.scene.box is not None:
                out.append(self._box(posed, yaw, out[0].velocity))
        return out

    def _box(self, posed: dict[str, NDArray[np.float64]], yaw: float, velocity: NDArray[np.float64]) -> EntityState:
        """The box held between the carrier's hands: centred between the palms, turned with the body."""
        V = posed["vertices"]
        centre = (V[self._hands[0]].mean(axis=0) + V[self._hands[1]].mean(axis=0)) / 2.0
        T = np.eye(4)
        c, s = math.cos(yaw), math.sin(yaw)
        T[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
        T[:3, 3] = centre
        return EntityState(
            "object0", "box", LABEL_OBJECT, transform_points(T, self.box_v), self.box_f, centre, velocity, pose=T
        )

    def truth(self, ents: Sequence[EntityState], T_shapes: NDArray[np.float64]) -> list[EntityTruth]:
        """Each entity's exact separation from the robot posed at ``T_shapes``."""
        out = []
        for e in ents:
            res = (self.geo_box if e.kind == "box" else self.geo).distance(e.vertices, e.faces, T_shapes)
            part = "box" if e.kind == "box" else ""
            if e.kind == "person" and res.face_index >= 0:
                part = BODY_PARTS[int(self.body.part_of_vertex[e.faces[res.face_index, 0]])]
            n = np.asarray(res.point_human) - np.asarray(res.point_robot)
            if np.linalg.norm(n) < 1e-9:  # contact: the direction from the robot point to the entity's root
                n = e.root - np.asarray(res.point_robot)
            norm = float(np.linalg.norm(n))
            toward = float(-(e.velocity @ (n / norm))) if norm > 1e-9 else 0.0
            out.append(EntityTruth(e, res, part, toward))
        return out

    def in_view(self, e: EntityState, margin: float = 0.0) -> float:
        """The fraction of an entity's vertices (the box: surface samples) inside the image, less ``margin``
        (of its width) at the left and right."""
        return _view_fractions(None, self._view_points(e), self.T_world_cam, self.cfg.camera, margin=margin)[1]

    def _view_points(self, e: EntityState) -> NDArray[np.float64]:
        return e.vertices if e.kind == "person" else transform_points(e.pose, self.box_samples)  # type: ignore[arg-type]


class _FrameRenderer(_Scenario):
    """Everything one process needs to render frames of a config (built once per process)."""

    def __init__(self, cfg: SynthConfig, body: AnnyBody | None = None) -> None:
        super().__init__(cfg, body)
        self.renderer = Renderer(cfg.camera)
        self.render_ms = 0.0  # of the last render
        assert cfg.room is not None
        self.planes = _room(cfg.room)
        tx, ty, tz = cfg.table_size
        tv, tf = primitive_mesh("box", size=np.array([tx, ty, tz]))
        self.table = MeshObject(
            tv + [cfg.robot_base[0], cfg.robot_base[1], tz / 2],
            tf,
            np.tile([0.35, 0.30, 0.25], (len(tf), 1)),
            LABEL_ROOM,
        )
        self.shape_meshes = [
            primitive_mesh(sh.kind, sh.size, sh.radius, sh.length, sh.vertices, sh.faces)
            for sh in self.model.collision_shapes
        ]
        self.colors = part_colors()[self.body.part_of_vertex[self.body.faces[:, 0]]]
        self._colors = {
            f"person{i}": part_colors(shirt=p.shirt)[self.body.part_of_vertex[self.body.faces[:, 0]]]
            for i, p in zip(self.scene.person_ids(), self.scene.people, strict=True)
        }
        self.static = self.renderer.background(self.T_world_cam, self.planes, [self.table])

    def render(self, t: float) -> tuple[Any, list[EntityState], NDArray[np.float64]]:
        """The exact render (before the depth noise) at scene time t, the entities and the robot's poses."""
        ents = self.entities(t)
        T_shapes = self.robot(t)
        robot = [
            MeshObject(transform_points(T_shapes[k], v), fc, np.tile([0.85, 0.55, 0.15], (len(fc), 1)), LABEL_ROBOT)
            for k, (v, fc) in enumerate(self.shape_meshes)
        ]
        objs = []
        for e in ents:
            if e.kind == "person":
                objs.append(MeshObject(e.vertices, e.faces, self._colors[e.name], e.label, smooth=True))
            else:
                objs.append(MeshObject(e.vertices, e.faces, np.tile([0.66, 0.49, 0.30], (len(e.faces), 1)), e.label))
        t_r = time.perf_counter()
        res = self.renderer.render(self.T_world_cam, (), [*objs, *robot], background=self.static)
        self.render_ms = (time.perf_counter() - t_r) * 1e3
        return res, ents, T_shapes

    def frame(self, f: int, t0_ns: int) -> tuple[list[tuple[str, int, bytes]], float, float]:
        """Serialized messages ``(topic, t_ns, cdr)`` of frame ``f``, its render time (ms) and min distance."""
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
        from geometry_msgs.msg import Point, PointStamped
        from rclpy.serialization import serialize_message
        from std_msgs.msg import ColorRGBA, Header
        from visualization_msgs.msg import Marker

        from ..ros.conversions import camera_info_msg, color_msg, depth_msg, ns_to_stamp, point_cloud

        cfg, model = self.cfg, self.model
        rng = np.random.default_rng([cfg.seed, f])  # per frame: the same bag whatever the process split
        stamp_ns = t0_ns + int(round(f / cfg.fps * 1e9))
        header = Header(stamp=ns_to_stamp(stamp_ns), frame_id="camera_color_optical_frame")
        world = Header(stamp=ns_to_stamp(stamp_ns), frame_id="world")
        res, ents, T_shapes = self.render(cfg.start + f / cfg.fps)
        t_n = time.perf_counter()
        depth = cfg.noise.apply(res.depth, cfg.camera.fx, rng, res.cos_incidence)
        render_ms = self.render_ms + (time.perf_counter() - t_n) * 1e3  # ray casting and depth noise
        truths = self.truth(ents, T_shapes)
        out: list[tuple[str, object]] = [
            ("/camera/color/image_raw", color_msg(res.color, header)),
            ("/camera/aligned_depth_to_color/image_raw", depth_msg(depth, header)),
            ("/camera/color/camera_info", camera_info_msg(cfg.camera, header)),
        ]
        q4 = 1e-4  # ground truth stored to 0.1 mm (so it compresses); far below every error measured
        mesh_frame = f % max(1, cfg.gt_mesh_every) == 0

        def person_topics(prefix: str, e: EntityState) -> None:
            assert e.posed is not None
            if mesh_frame:
                out.append((f"{prefix}/mesh", point_cloud(np.round(e.vertices / q4) * q4, world)))
            out.append((f"{prefix}/keypoints", point_cloud(np.round(e.posed["keypoints"] / q4) * q4, world)))
            p = e.root
            out.append((f"{prefix}/pelvis", PointStamped(header=world, point=Point(x=p[0], y=p[1], z=p[2]))))

        def values(tr: EntityTruth, visible: float, in_view: float, speed: float) -> dict[str, str]:
            g = tr.result
            return {
                "min_distance": f"{g.distance:.6f}",
                "body_part": tr.part,
                "robot_link": model.collision_shapes[g.shape_index].link,
                "shape_index": str(g.shape_index),
                "point_human": " ".join(f"{v:.6f}" for v in g.point_human),
                "point_robot": " ".join(f"{v:.6f}" for v in g.point_robot),
                "visible_fraction": f"{visible:.4f}",
                "in_view_fraction": f"{in_view:.4f}",
                "person_speed": f"{speed:.3f}",
                "entity": tr.entity.name,
                "speed_toward": f"{tr.speed_toward:.3f}",
            }

        if not ents:
            main: dict[str, str] = {"min_distance": "inf", "entity": "none"}
            best = None
        else:
            person_topics("/ground_truth/human", ents[0])
            fractions = [
                _view_fractions(res.label, self._view_points(e), self.T_world_cam, cfg.camera, e.label) for e in ents
            ]
            best = min(truths, key=lambda tr: tr.result.distance)
            main = values(best, *fractions[0], ents[0].speed)
            if _per_entity([e.name for e in ents]):
                for e in ents:
                    if e.name == "person0":
                        continue
                    if e.kind == "person":
                        person_topics(f"/ground_truth/{e.name}", e)
                    else:
                        assert e.pose is not None
                        out.append(("/ground_truth/object0/box", _box_marker(world, e.pose, self.scene.box)))
                status = [
                    DiagnosticStatus(
                        name=tr.entity.name,
                        message=tr.entity.kind,
                        values=[KeyValue(key=k, value=v) for k, v in values(tr, *fr, tr.entity.speed).items()],
                    )
                    for tr, fr in zip(truths, fractions, strict=True)
                ]
                out.append(("/ground_truth/entities/separation", DiagnosticArray(header=world, status=status)))
        out.append(
            (
                "/ground_truth/separation",
                DiagnosticArray(
                    header=world,
                    status=[
                        DiagnosticStatus(
                            name="ground_truth: separation",
                            message=cfg.scenario,
                            values=[KeyValue(key=k, value=v) for k, v in main.items()],
                        )
                    ],
                ),
            )
        )
        if best is not None:
            line = Marker(header=world, ns="ground_truth", id=0, type=Marker.LINE_LIST, action=Marker.ADD)
            line.scale.x = 0.01
            line.color = ColorRGBA(r=0.1, g=0.9, b=0.1, a=1.0)
            g = best.result
            line.points = [Point(x=float(a), y=float(b), z=float(c)) for a, b, c in (g.point_human, g.point_robot)]
            out.append(("/ground_truth/closest_points", line))
        dist = best.result.distance if best is not None else math.inf
        return [(topic, stamp_ns, serialize_message(m)) for topic, m in out], render_ms, dist


def _per_entity(entities: Sequence[str]) -> bool:
    """Whether a scene with these entities publishes the per-entity truth (``/ground_truth/entities/separation``
    and each entity's own topics): all but a scene of ``person0`` alone (or of nobody)."""
    return len(entities) > 1 or (len(entities) == 1 and entities[0] != "person0")


def _box_marker(world: Any, T: NDArray[np.float64], size: Sequence[float] | None) -> Any:
    from geometry_msgs.msg import Point, Pose, Quaternion, Vector3
    from std_msgs.msg import ColorRGBA
    from visualization_msgs.msg import Marker

    assert size is not None
    q = matrix_to_quat_xyzw(T)
    m = Marker(header=world, ns="ground_truth", id=1, type=Marker.CUBE, action=Marker.ADD)
    m.pose = Pose(
        position=Point(x=float(T[0, 3]), y=float(T[1, 3]), z=float(T[2, 3])),
        orientation=Quaternion(x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3])),
    )
    m.scale = Vector3(x=float(size[0]), y=float(size[1]), z=float(size[2]))
    m.color = ColorRGBA(r=0.66, g=0.49, b=0.30, a=1.0)
    return m


def generate(
    cfg: SynthConfig,
    out: str | Path,
    progress: Callable[[int, int], None] | None = None,
    body: AnnyBody | None = None,
) -> SynthStats:
    """Render ``cfg`` into the bag directory ``out`` (created) with ``calibration.yaml``; return stats.

    One process: a second rendering process gains nothing on this 2-core machine (Embree already casts on
    both cores; measured 141 vs 157 ms a frame).
    """
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from shape_msgs.msg import Mesh, MeshTriangle

    from ..ros.conversions import ns_to_stamp

    out = Path(out)
    t_start = time.perf_counter()
    renderer = _FrameRenderer(cfg, body)
    model, lower, upper = renderer.model, renderer.lower, renderer.upper
    sensor_qos = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    stats = SynthStats()
    t0_ns = 1_700_000_000 * 1_000_000_000  # a fixed epoch: the same seed gives the same bag
    assert cfg.duration is not None
    n_frames = int(round(cfg.duration * cfg.fps))
    writer = BagWriter(out, cfg.storage, compress=cfg.compress)
    entities = renderer.scene.entities()
    try:
        types = {
            "/camera/color/image_raw": "sensor_msgs/msg/Image",
            "/camera/aligned_depth_to_color/image_raw": "sensor_msgs/msg/Image",
            "/camera/color/camera_info": "sensor_msgs/msg/CameraInfo",
            "/joint_states": "sensor_msgs/msg/JointState",
        }
        if entities:
            types |= {
                "/ground_truth/human/mesh": "sensor_msgs/msg/PointCloud2",
                "/ground_truth/human/keypoints": "sensor_msgs/msg/PointCloud2",
                "/ground_truth/human/pelvis": "geometry_msgs/msg/PointStamped",
            }
        types["/ground_truth/separation"] = "diagnostic_msgs/msg/DiagnosticArray"
        if entities:
            types["/ground_truth/closest_points"] = "visualization_msgs/msg/Marker"
        if _per_entity(entities):
            types["/ground_truth/entities/separation"] = "diagnostic_msgs/msg/DiagnosticArray"
            for name in entities:
                if name == "person0":
                    continue
                if name.startswith("person"):
                    types[f"/ground_truth/{name}/mesh"] = "sensor_msgs/msg/PointCloud2"
                    types[f"/ground_truth/{name}/keypoints"] = "sensor_msgs/msg/PointCloud2"
                    types[f"/ground_truth/{name}/pelvis"] = "geometry_msgs/msg/PointStamped"
                else:
                    types[f"/ground_truth/{name}/box"] = "visualization_msgs/msg/Marker"
        for topic, mtype in types.items():
            writer.add_topic(topic, mtype, sensor_qos if topic.startswith("/camera/") else None)
        if entities:
            faces = renderer.body.faces
            writer.write(
                "/ground_truth/human/faces",
                t0_ns,
                Mesh(triangles=[MeshTriangle(vertex_indices=[int(a), int(b), int(c)]) for a, b, c in faces]),
                latched,
            )
        names = list(model.actuated_joint_names)
        n_js = int(round(cfg.duration * cfg.joint_rate))
        for i in range(n_js + 1):
            t_ns = t0_ns + int(round(i / cfg.joint_rate * 1e9))
            q = scripted_trajectory(lower, upper, cfg.start + i / cfg.joint_rate)
            js = JointState(name=names, position=q.tolist())
            js.header.stamp = ns_to_stamp(t_ns)
            writer.write("/joint_states", t_ns, js)
        stats.joint_states = n_js + 1
        for f in range(n_frames):
            msgs, render_ms, dist = renderer.frame(f, t0_ns)
            for topic, t_ns, data in msgs:
                writer.write(topic, t_ns, data)
            stats.render_ms.append(render_ms)
            stats.min_distance_m = min(stats.min_distance_m, dist)
            stats.frames += 1
            if progress is not None:
                progress(f + 1, n_frames)
    finally:
        writer.close()
    T_world_cam = renderer.T_world_cam
    write_calibration(
        out,
        Calibration(
            camera_position=tuple(float(v) for v in T_world_cam[:3, 3]),  # type: ignore[arg-type]
            camera_orientation=tuple(float(v) for v in matrix_to_quat_xyzw(T_world_cam)),  # type: ignore[arg-type]
            robot_urdf=cfg.urdf,
            robot_base_position=cfg.robot_base,
        ),
    )
    stats.seconds = time.perf_counter() - t_start
    stats.bag_bytes = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    return stats


def _view_fractions(
    label: NDArray[np.int16] | None,
    V: NDArray[np.float64],
    T_world_cam: NDArray[np.float64],
    cam: CameraIntrinsics,
    which: int = LABEL_PERSON,
    margin: float = 0.0,
) -> tuple[float, float]:
    """(visible, in_view): the fraction of the silhouette of points ``V`` (a body's vertices: their pixels)
    that the render's ``label`` image shows as label ``which``, and the fraction of the points that project
    inside the image, less ``margin`` (of the width) at the left and right (``label`` None: visible is 0)."""
    Vc = (V - T_world_cam[:3, 3]) @ T_world_cam[:3, :3]
    front = Vc[:, 2] > 0.05
    if not front.any():
        return 0.0, 0.0
    uv = cam.project(Vc[front])
    mu = margin * cam.width
    inside = (uv[:, 0] >= mu) & (uv[:, 0] < cam.width - mu) & (uv[:, 1] >= 0) & (uv[:, 1] < cam.height)
    in_view = float(inside.sum() / len(V))
    px = np.rint(uv).astype(np.int64)
    ok = (px[:, 0] >= 0) & (px[:, 0] < cam.width) & (px[:, 1] >= 0) & (px[:, 1] < cam.height)
    if not ok.any() or label is None:
        return 0.0, in_view
    pix = np.unique(px[ok, 1] * cam.width + px[ok, 0])
    return float(np.mean(label.ravel()[pix] == which)), in_view


# ------------------------------------------------------------------------------------------ warm-up
@dataclass
class ApproachProfile:
    """The scene over time without rendering: scene times s, the minimum separation over the entities m
    (inf: nobody), its entity, and the smallest in-view fraction over the people (inside the image less
    :data:`WARMUP_MARGIN` at the left and right)."""

    t: NDArray[np.float64]
    distance: NDArray[np.float64]
    entity: list[str]
    in_view: NDArray[np.float64]


def approach_profile(cfg: SynthConfig, body: AnnyBody | None = None, rate: float = 5.0) -> ApproachProfile:
    """Pose the scene of ``cfg`` every 1 / ``rate`` s over its duration (from ``start``) and measure it."""
    sc = _Scenario(cfg, body)
    assert cfg.duration is not None
    ts = cfg.start + np.arange(int(math.floor(cfg.duration * rate + 1e-9)) + 1) / rate
    dist, ent, view = [], [], []
    for t in ts:
        ents = sc.entities(float(t))
        if not ents:
            dist.append(math.inf), ent.append("none"), view.append(0.0)
            continue
        best = min(sc.truth(ents, sc.robot(float(t))), key=lambda tr: tr.result.distance)
        dist.append(best.result.distance)
        ent.append(best.entity.name)
        view.append(min(sc.in_view(e, WARMUP_MARGIN) for e in ents if e.kind == "person"))
    return ApproachProfile(ts, np.asarray(dist), ent, np.asarray(view))


def warmup_seconds(profile: ApproachProfile) -> tuple[float, float]:
    """(warm-up s, time of the approach s): the time with everyone in view (:data:`WARMUP_IN_VIEW`) and
    farther than :data:`WARMUP_NEAR` before the first sample within it (inf when nobody comes that close)."""
    near = np.flatnonzero(profile.distance < WARMUP_NEAR)
    first = int(near[0]) if len(near) else len(profile.t)
    dt = float(profile.t[1] - profile.t[0]) if len(profile.t) > 1 else 0.0
    ok = (profile.in_view[:first] >= WARMUP_IN_VIEW) & (profile.distance[:first] >= WARMUP_NEAR)
    t_near = float(profile.t[first]) if len(near) else math.inf
    return float(ok.sum()) * dt, t_near


def camera_from_height_tilt(
    height: float, tilt_deg: float, distance: float, target_xy: Sequence[float] = (0.0, 0.0), azimuth_deg: float = 20.0
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Camera position and look-at target: ``distance`` m (horizontal) from ``target_xy`` at ``height`` m,
    looking down by ``tilt_deg``, from ``azimuth_deg`` about +z (0 = from +x)."""
    az = math.radians(azimuth_deg)
    cx, cy = target_xy[0] + distance * math.cos(az), target_xy[1] + distance * math.sin(az)
    tz = height - distance * math.tan(math.radians(tilt_deg))
    return (cx, cy, height), (float(target_xy[0]), float(target_xy[1]), tz)


def demo_config() -> SynthConfig:
    """The shipped demo (``bags/demo_walk_past``): case study 2, a person walks behind and then in front of
    the moving UR5e; D455 at 424x240 and 15 FPS, 8 s, the body mesh truth at 3 Hz, so the bag stays ~12 MB.
    It keeps the :func:`legacy_motion` (no warm-up: the person is within 1.5 m after 0.4 s)."""
    return SynthConfig(
        scenario="walk_past",
        duration=8.0,
        fps=15.0,
        camera=D455_424x240,
        gt_mesh_every=5,
        walk_speed=1.2,
        seed=0,
        motion=legacy_motion("walk_past", 1.2),
    )
