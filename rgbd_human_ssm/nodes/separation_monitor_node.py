# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""``separation_monitor``: minimum human-robot distance and ISO/TS 15066 speed-and-separation monitoring.

Subscribes: ``robot_description`` (std_msgs/String, latched: the shapes' order), ``robot/collision_poses``
(PoseArray, reliable), ``human/mesh`` (PointCloud2 x, y, z [, part] [, support] [, person], reliable; every
person of the camera frame in one message, empty = nobody; ``part``: the vertex's ``core.contracts.BodyPart``,
a mesh with any other value is malformed; ``support``: what the depth said of each vertex,
``core.contracts.Support``, ignored unless every value is one; ``person``: the vertex's track id, each
person's vertices one contiguous block of the faces' vertex count, anything else malformed; without it one
person, id 0), ``human/faces`` (shape_msgs/Mesh, latched: one person's triangles), ``human/velocities``
(PointCloud2 x, y, z = a person's velocity in m/s, person: one point per person whose velocity is trusted,
stamped with its frame's stamp; reliable), and the measured layers ``human/points`` and
``scene/unknown_points`` (PointCloud2 x, y, z, vx, vy, vz: the people's foreground points, with ``person``
the track whose mesh explains each or -1, and foreground no person explains, each with its viewing
direction; reliable). The field layouts are ``core.contracts``' (the process imports no torch:
test_contracts). The monitor takes the minimum over the people and the layers (core/separation.py): each
person's mesh and points with that person's velocity, each layer with its margin, unknown occupancy at the
unknown speed; ``ssm/status`` names the person acted on (``closest_person``). ``bridge_status_topic``
(diagnostic_msgs/DiagnosticArray, reliable; ssm_bridge's ``ssm/bridge_status``): a controller bridge whose
status carries a ``fault`` (a robot that did not slow down, a failed slider call) is a protective stop until
it reports none (or stops publishing), named in ``ssm/status`` (``bridge_fault``).
Publishes (reliable, depth 10, offering the QoS deadline ``output_deadline``) on every new human data (mesh,
layers), on a new robot state (at most ``max_rate`` Hz: a robot state within 1/max_rate of the last
evaluation is held, and evaluated, as the newest robot state, within 1.5 periods of it), and from a ``rate``
Hz timer whenever nothing was evaluated within the last period (so never slower than ``rate``):
    ``ssm/speed_scale`` (std_msgs/Float64, 0..1), ``ssm/protective_stop`` (std_msgs/Bool),
    ``ssm/min_distance`` (std_msgs/Float64, m; +inf with no person), ``ssm/status``
    (diagnostic_msgs/DiagnosticArray, header stamp = the newest input used; keys in the README),
    ``ssm/closest_points`` (visualization_msgs/Marker LINE_LIST, only while someone subscribes),
    ``/diagnostics``.
Service: ``ssm/restart`` (std_srvs/Trigger), the manual restart.

Between camera frames each person's last mesh is moved by that person's velocity to the evaluation time and
its age enters Z_d (core/ssm.py). Fail safe: robot state older than ``robot_timeout``, human data older than
``human_timeout`` while ``camera_expected``, NaN/inf or malformed input, a clock jump, or an exception in the
evaluation give a protective stop with the reason in ``ssm/status``; only the restart rule clears it. The
timer never stops publishing.
"""

from __future__ import annotations

import math
import time
import traceback
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PoseArray
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from sensor_msgs.msg import PointCloud2
from shape_msgs.msg import Mesh
from std_msgs.msg import Bool, ColorRGBA, Float64, String
from std_srvs.srv import Trigger
from visualization_msgs.msg import Marker

from ..core.contracts import (
    BODY_PARTS,
    MESH_OPTIONAL_FIELDS,
    PART_FIELD,
    PERSON_FIELD,
    RAY_FIELDS,
    SUPPORT_FIELD,
    VELOCITY_FIELDS,
    XYZ,
    SsmState,
    decode_body_parts,
    decode_person,
    decode_support,
)
from ..core.distance import RobotGeometry, compile_kernels
from ..core.freshness import FreshnessLimits, InputFreshness
from ..core.robot_model import URDFError, load_robot_model
from ..core.separation import HumanMesh, MeshFaces, PointLayer, SeparationEvaluator
from ..core.ssm import SSMMonitor, SSMOutput, SSMParams
from ..ros.conversions import cloud_fields, stamp_to_ns, transforms_from_pose_array
from ..ros.node_main import run_node
from ..ros.params import ParameterError, ParamSpec, declare_parameters
from ..ros.qos import DIAGNOSTICS_QOS, LATCHED_QOS, ROBOT_STATE_QOS

NODE_NAME = "separation_monitor"


def _pairs(kind: str) -> Any:
    def check(value: list[str]) -> str | None:
        for item in value:
            name, sep, num = item.partition("=")
            try:
                ok = sep == "=" and bool(name) and math.isfinite(float(num)) and float(num) >= 0
            except ValueError:
                ok = False
            if not ok:
                return f"expected '<{kind}>=<metres >= 0>', got {item!r}"
        return None

    return check


def _parse_pairs(items: list[str]) -> dict[str, float]:
    return {k: float(v) for k, _, v in (i.partition("=") for i in items)}


PARAMS = (
    ParamSpec("rate", 100.0, "Least evaluation and publishing rate (a timer), Hz.", minimum=10.0, maximum=2000.0),
    ParamSpec(
        "max_rate",
        100.0,
        "Highest evaluation rate on robot states, Hz (the rate rgbd-ssm evaluate's safety figures are measured "
        "at): a robot state within 0.9/max_rate of the last evaluation is evaluated with the next one or by the "
        "timer (within 1.5/max_rate); new human data is evaluated at once; 0: every robot state (at least rate).",
        minimum=0.0,
        maximum=10000.0,
    ),
    ParamSpec("T_r", 0.1, "Robot reaction time (perception + controller), s.", minimum=0.0, maximum=5.0),
    ParamSpec("T_s", 0.3, "Robot stopping time from full speed (datasheet), s.", minimum=0.0, maximum=10.0),
    ParamSpec("a_max", 3.0, "Robot deceleration limit, m/s^2.", minimum=1e-3, maximum=100.0),
    ParamSpec("v_max", 1.0, "Robot top speed toward the person at scale 1, m/s.", minimum=1e-3, maximum=10.0),
    ParamSpec("C", 0.1, "Intrusion distance (ISO 13855), m.", minimum=0.0, maximum=2.0),
    ParamSpec("Z_d", 0.3, "Perception uncertainty (the measured mesh error p95, README), m.", minimum=0.0, maximum=2.0),
    ParamSpec(
        "Z_d_seen",
        0.1,
        "Perception uncertainty of the mesh's triangles the depth measured (human/mesh's support field), m.",
        minimum=0.0,
        maximum=2.0,
    ),
    ParamSpec(
        "Z_d_points",
        0.05,
        "Perception uncertainty of the measured person points (human/points), m.",
        minimum=0.0,
        maximum=2.0,
    ),
    ParamSpec(
        "Z_d_unknown",
        0.05,
        "Perception uncertainty of unknown occupancy (scene/unknown_points), m.",
        minimum=0.0,
        maximum=2.0,
    ),
    ParamSpec(
        "body_thickness",
        0.1,
        "Occupied space behind each measured point along its ray (the hidden body), m.",
        minimum=0.0,
        maximum=2.0,
    ),
    ParamSpec("Z_r", 0.02, "Robot position uncertainty, m.", minimum=0.0, maximum=1.0),
    ParamSpec(
        "a_h", 2.0, "Largest human acceleration, for a predicted mesh's uncertainty, m/s^2.", minimum=0.0, maximum=50.0
    ),
    ParamSpec("v_h_floor", 0.3, "Least human speed toward the robot used, m/s.", minimum=0.0, maximum=5.0),
    ParamSpec("v_h_unknown", 1.6, "Human speed used when not measured (ISO 13855), m/s.", minimum=0.1, maximum=5.0),
    ParamSpec("contact_distance", 0.0, "Separation at or below which it is a contact, m.", minimum=0.0, maximum=1.0),
    ParamSpec("warning_margin", 0.3, "WARNING within this of S_p at full speed, m.", minimum=0.0, maximum=5.0),
    ParamSpec("hysteresis", 0.05, "A zone is left only this far past its edge, m.", minimum=0.0, maximum=0.99),
    ParamSpec("ramp_up", 0.5, "Largest rise of the speed scale, 1/s.", minimum=1e-3, maximum=1e6),
    ParamSpec(
        "restart_mode",
        "auto",
        "auto (after restart_clear_time clear) or manual (ssm/restart).",
        check=lambda v: None if v in ("auto", "manual") else "must be auto or manual",
    ),
    ParamSpec("restart_clear_time", 1.0, "Clear time before an automatic restart, s.", minimum=0.0, maximum=600.0),
    ParamSpec(
        "human_timeout", 0.5, "Largest age of human data while the camera is expected, s.", minimum=0.01, maximum=10.0
    ),
    ParamSpec("robot_timeout", 0.1, "Largest age of the robot state, s.", minimum=0.005, maximum=10.0),
    ParamSpec(
        "points_explained",
        0.25,
        "A measured person point (human/points) farther than this from the mesh moves at its layer's measured "
        "approach (the unknown speed before there is one), m.",
        minimum=0.0,
        maximum=2.0,
    ),
    ParamSpec(
        "distance_reuse_tolerance",
        0.05,
        "Between new human data, a layer's last exact distance is reused, lowered by a bound on how far the "
        "robot and the predicted person can have moved since, while that bound is at most this, m "
        "(the published distance is never above the exact one); 0: every evaluation exact.",
        minimum=0.0,
        maximum=0.2,
    ),
    ParamSpec(
        "output_deadline",
        0.05,
        "QoS deadline offered on the ssm/* outputs, s: a controller may request it or longer and is then told "
        "(a deadline-missed event) when no message came within it; at least 2 / rate; 0: none offered.",
        minimum=0.0,
        maximum=10.0,
    ),
    ParamSpec("camera_expected", True, "Human data must keep arriving (else: stop after human_timeout)."),
    ParamSpec(
        "link_padding",
        [],
        "Extra clearance per robot link, 'link=m'.",
        array_type=Parameter.Type.STRING_ARRAY,
        check=_pairs("link"),
    ),
    ParamSpec(
        "body_part_padding",
        ["hand_left=0.05", "hand_right=0.05"],
        "Extra clearance per body part, 'part=m'.",
        check=_pairs("part"),
    ),
    ParamSpec("world_frame", "world", "Frame of the inputs and outputs."),
    ParamSpec(
        "bridge_status_topic",
        "ssm/bridge_status",
        "The controller bridges' status (ssm_bridge): a bridge in fault (a robot that did not slow down, a "
        "failed slider call) is a protective stop, named in ssm/status; '' ignores the bridges.",
    ),
)


#: Largest human mesh accepted, vertices (Anny: 13,718; SMPL: 6,890): bounds what a bad human/faces can cost.
MAX_MESH_VERTICES = 1_000_000
#: s a measured layer newer than the mesh waits for its frame's mesh (which follows within milliseconds), and
#: is used without it after this (a withheld mesh; the human data goes stale after human_timeout then anyway)
LAYER_HOLD_S = 0.15


class SeparationMonitorNode(Node):
    """Thin ROS wrapper around :mod:`rgbd_human_ssm.core.ssm` and :mod:`rgbd_human_ssm.core.distance`."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        p = declare_parameters(self, PARAMS)
        self.p = p
        if "ramp_down" in getattr(self, "_parameter_overrides", {}):
            self.get_logger().warning(
                "ramp_down is ignored (removed): the speed scale falls to the safe value at once, since a slower "
                "fall would publish a scale above the one the separation allows"
            )
        ssm = SSMParams(
            T_r=p["T_r"], T_s=p["T_s"], a_max=p["a_max"], v_max=p["v_max"], C=p["C"], Z_d=p["Z_d"], Z_r=p["Z_r"],
            Z_d_seen=p["Z_d_seen"], Z_d_points=p["Z_d_points"], Z_d_unknown=p["Z_d_unknown"],
            body_thickness=p["body_thickness"], points_explained=p["points_explained"],
            a_h=p["a_h"], v_h_floor=p["v_h_floor"], v_h_unknown=p["v_h_unknown"],
            contact_distance=p["contact_distance"], warning_margin=p["warning_margin"], hysteresis=p["hysteresis"],
            ramp_up=p["ramp_up"],
            restart_mode=p["restart_mode"], restart_clear_time=p["restart_clear_time"],
        )  # fmt: skip
        try:
            ssm.validate()
        except ValueError as exc:
            raise ParameterError(str(exc)) from exc
        self.part_padding = _parse_pairs(p["body_part_padding"])
        unknown = sorted(set(self.part_padding) - set(BODY_PARTS))
        if unknown:
            raise ParameterError(f"body_part_padding: unknown body parts {unknown} (known: {', '.join(BODY_PARTS)})")
        self.link_padding = _parse_pairs(p["link_padding"])
        self.monitor = SSMMonitor(ssm)  # one state machine (and latch) for the node's life, across robot models
        self.evaluator: SeparationEvaluator | None = None
        t0 = time.perf_counter()
        compile_kernels()  # before any timer runs: the first evaluation must not wait for the JIT
        self.get_logger().info(f"distance kernels ready in {time.perf_counter() - t0:.2f} s")
        self.poses: tuple[int, np.ndarray] | None = None  # (stamp ns, (S, 4, 4))
        self.prev_poses: tuple[int, np.ndarray] | None = None
        self.mesh: HumanMesh | None = None  # the last human/mesh: (V, 3) world, its body parts and support
        self.faces: MeshFaces | None = None
        # the last human/velocities: (stamp ns, {person id: (3,) m/s world})
        self.velocity: tuple[int, dict[int, np.ndarray]] | None = None
        # the measured layers by name: stamp ns, points (N, 3), unit rays (N, 3), world
        self.points: dict[str, PointLayer] = {}
        # layers newer than the mesh, with their arrival (monotonic s): taken with their frame's mesh, or after
        # LAYER_HOLD_S without it (a withheld mesh: the layers are then all that was measured)
        self.pending: dict[str, tuple[PointLayer, float]] = {}
        # input freshness by stamps and by arrival (monotonic), the rule shared with rgbd-ssm evaluate
        self.fresh = InputFreshness(FreshnessLimits(p["robot_timeout"], p["human_timeout"], p["camera_expected"]))
        self.input_faults: dict[str, str] = {}  # input kind -> why its last message was dropped
        # the controller bridges' faults: their status name -> the fault (ssm/bridge_status); a bridge that no
        # longer publishes is forgotten (its controller's last command was its fault's 0)
        self.bridge_faults: dict[str, str] = {}
        self.last_eval_ms: list[float] = []
        self.evaluations = 0
        self.faults = 0
        if 0 < p["output_deadline"] < 2.0 / p["rate"]:
            raise ParameterError(f"output_deadline ({p['output_deadline']} s) must be 0 or at least 2 / rate")
        qos = ROBOT_STATE_QOS  # reliable: a lost safety message is a decision not taken
        if p["output_deadline"] > 0:
            # offered deadline: without one, a controller that requests a deadline (to learn that the monitor is
            # gone) is incompatible and never matched (DDS: offered <= requested)
            qos = QoSProfile(
                history=qos.history, depth=qos.depth, reliability=qos.reliability, durability=qos.durability,
                deadline=Duration(nanoseconds=int(p["output_deadline"] * 1e9)),
            )  # fmt: skip
        self.pub_scale = self.create_publisher(Float64, "ssm/speed_scale", qos)
        self.pub_stop = self.create_publisher(Bool, "ssm/protective_stop", qos)
        self.pub_dist = self.create_publisher(Float64, "ssm/min_distance", qos)
        self.pub_status = self.create_publisher(DiagnosticArray, "ssm/status", qos)
        self.pub_line = self.create_publisher(Marker, "ssm/closest_points", qos)
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", DIAGNOSTICS_QOS)
        self.create_subscription(String, "robot_description", self._on_description, LATCHED_QOS)
        self.create_subscription(PoseArray, "robot/collision_poses", self._on_poses, ROBOT_STATE_QOS)
        self.create_subscription(PointCloud2, "human/mesh", self._on_mesh, ROBOT_STATE_QOS)
        self.create_subscription(Mesh, "human/faces", self._on_faces, LATCHED_QOS)
        self.create_subscription(PointCloud2, "human/velocities", self._on_velocities, ROBOT_STATE_QOS)
        for topic, layer in (("human/points", "person_points"), ("scene/unknown_points", "unknown_points")):
            self.create_subscription(
                PointCloud2, topic, lambda m, layer=layer: self._on_points(m, layer), ROBOT_STATE_QOS
            )
        if p["bridge_status_topic"]:
            self.create_subscription(DiagnosticArray, p["bridge_status_topic"], self._on_bridge_status, ROBOT_STATE_QOS)
        self.create_service(Trigger, "ssm/restart", self._on_restart)
        # the least rate: the timer evaluates only when nothing did in the last period, so the outputs come at
        # min(max(robot state rate, rate), max_rate) plus the human data's, never slower than ``rate``
        self._period = 1.0 / p["rate"]
        if 0 < p["max_rate"] < p["rate"]:
            raise ParameterError(f"max_rate ({p['max_rate']} Hz) must be 0 or at least rate ({p['rate']} Hz)")
        self._min_period = 1.0 / p["max_rate"] if p["max_rate"] > 0 else 0.0
        self._robot_held = False  # a robot state not evaluated yet (max_rate)
        self._last_robot_eval = -1.0  # time.monotonic() of the last evaluation of a new robot state
        self.held_robot_states = 0
        self._last_eval = -1.0
        # steady-clock timers: with use_sim_time a paused or ended bag stops /clock, and the outputs must go on
        # (a controller that sees none stops the robot; better it sees the stop)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(min(self._period, self._min_period or self._period), self._on_timer, clock=steady)
        self.create_timer(1.0, self._publish_diagnostics, clock=steady)
        self.last_out = None

    @property
    def ssm(self) -> SSMParams:
        """The SSM parameters in use (the monitor's)."""
        return self.monitor.p

    # ------------------------------------------------------------------ inputs

    def _bad(self, kind: str, why: str) -> None:
        """Malformed input: dropped and logged; the monitor stops (a safety input that cannot be trusted)
        until a valid message of that input arrives, and then the restart rule applies."""
        self.faults += 1
        self.input_faults[kind] = why
        self.get_logger().error(f"dropped input: {why}", throttle_duration_sec=1.0)
        # evaluated at once, so the stop latches: the next valid message (a robot state 10 ms later) clears the
        # input's fault, and without this evaluation the fault would be seen only if the timer ran in between
        self.evaluate()

    def _on_description(self, msg: String) -> None:
        try:
            model = load_robot_model(robot_description=msg.data)
            # the node's one state machine (and latch) goes on with the new robot model's evaluator
            ev = SeparationEvaluator(
                model.collision_shapes, self.monitor, self.link_padding, self.part_padding,
                reuse_tolerance=self.p["distance_reuse_tolerance"],
            )  # fmt: skip
        except (URDFError, ValueError) as exc:
            self._bad("description", f"robot_description: {exc}")
            return
        self.input_faults.pop("description", None)
        unknown = sorted(set(self.link_padding) - set(ev.links))
        if unknown:
            self.get_logger().warning(f"link_padding names links without collision shapes: {unknown}")
        self.evaluator = ev
        self.poses = self.prev_poses = None
        self.fresh.reset_robot()
        self._prepare_faces()

    def _on_poses(self, msg: PoseArray) -> None:
        if self.geometry is None:
            self._bad("poses", "robot/collision_poses before robot_description")
            return
        n = len(self.geometry.shapes)
        if len(msg.poses) != n:
            self._bad("poses", f"robot/collision_poses has {len(msg.poses)} poses, the robot has {n} shapes")
            return
        try:
            T = transforms_from_pose_array(msg)
        except ValueError as exc:  # (QuaternionError is one)
            self._bad("poses", f"robot/collision_poses: {exc}")
            return
        st = stamp_to_ns(msg.header.stamp)
        last = self.poses[0] if self.poses is not None else None
        if not self.fresh.robot(st, time.monotonic()):
            assert last is not None
            self.poses = self.prev_poses = None
            self._bad("poses", f"robot state stamp jumped back {(last - st) * 1e-9:.2f} s (clock jump)")
            return
        if last is not None and st <= last:
            return  # a duplicate or late message: nothing new
        self.input_faults.pop("poses", None)
        self.prev_poses, self.poses = self.poses, (st, T)
        now = time.monotonic()
        if self._min_period and now - self._last_robot_eval < 0.9 * self._min_period:
            # within the period of the last robot-state evaluation (human data's own evaluations do not count:
            # a mesh evaluated 3 ms ago must not hold the next robot state back): this state (or a newer one)
            # is evaluated next, by a robot state due or by the timer
            self._robot_held = True
            self.held_robot_states += 1
            return
        self._last_robot_eval = now
        self.evaluate()

    def _on_mesh(self, msg: PointCloud2) -> None:
        st = stamp_to_ns(msg.header.stamp)
        try:  # (an empty cloud too must be a point cloud: x, y, z fields; a bare message is not "nobody")
            names = {f.name for f in msg.fields}
            extra = tuple(n for n in MESH_OPTIONAL_FIELDS if n in names)
            cols = cloud_fields(msg, (*XYZ, *extra)).astype(np.float64)
        except Exception as exc:
            self._bad("mesh", f"human/mesh: {exc}")
            return
        if len(cols) == 0:  # nobody in view
            self.input_faults.pop("mesh", None)
            self.mesh = HumanMesh.nobody(st)
            self.fresh.human(st, time.monotonic())
            self._take_pending(mesh_ns=st)
            self.evaluate()
            return
        V = cols[:, :3]
        if not np.isfinite(V).all():
            bad = int((~np.isfinite(V).all(axis=1)).sum())
            self._bad("mesh", f"human/mesh: NaN/inf vertices ({bad} of {len(V)})")
            return
        if PERSON_FIELD not in extra and self.faces is not None and self.faces.n_vertices != len(V):
            # fewer: the faces index beyond the mesh; more: points no face covers, left out of the distance
            self._bad("mesh", f"human/mesh has {len(V)} points, the faces index {self.faces.n_vertices}")
            return
        try:  # the body parts, decoded once: a value that is no BodyPart makes the whole mesh untrustworthy
            parts = decode_body_parts(cols[:, 3 + extra.index(PART_FIELD)]) if PART_FIELD in extra else None
            # the people (track ids, each person's vertices one block): any other value, the same
            person = decode_person(cols[:, 3 + extra.index(PERSON_FIELD)]) if PERSON_FIELD in extra else None
        except ValueError as exc:
            self._bad("mesh", f"human/mesh: {exc}")
            return
        try:  # what the depth said of each vertex (contracts.Support); anything else: no support at all
            support = decode_support(cols[:, 3 + extra.index(SUPPORT_FIELD)]) if SUPPORT_FIELD in extra else None
        except ValueError:
            support = None  # (every triangle then has the mesh's own margin Z_d: the conservative one)
        try:
            mesh = HumanMesh(st, V, parts, support, person)  # (ValueError: a person's vertices in two blocks)
            if person is not None and self.faces is not None:
                n = self.faces.n_vertices
                for pid, sl in mesh.blocks(n):  # (ValueError: a block shorter than the faces index)
                    if sl.stop - sl.start != n:  # longer: points no face covers, another body model's mesh
                        raise ValueError(f"person {pid} has {sl.stop - sl.start} points, the faces index {n}")
        except ValueError as exc:
            self._bad("mesh", f"human/mesh: {exc}")
            return
        self.input_faults.pop("mesh", None)
        self.mesh = mesh
        self.fresh.human(st, time.monotonic())
        self._take_pending(mesh_ns=st)
        self.evaluate()  # a new person estimate is acted on at once, not at the next robot state or tick

    def _take_pending(self, mesh_ns: int | None = None, now: float | None = None) -> None:
        """Move held layers into use: with ``mesh_ns`` (a mesh of that stamp arrived) those of its frame or
        older, dropping those more than 1 s ahead of it (another clock: a bag loop started over); with ``now``
        (monotonic s) those held for LAYER_HOLD_S."""
        for layer, (data, rx) in list(self.pending.items()):
            if (mesh_ns is not None and data.stamp_ns <= mesh_ns) or (now is not None and now - rx >= LAYER_HOLD_S):
                del self.pending[layer]
                last = self.points.get(layer)
                if last is None or data.stamp_ns > last.stamp_ns:
                    self.points[layer] = data
            elif mesh_ns is not None and data.stamp_ns > mesh_ns + 1_000_000_000:
                del self.pending[layer]

    def _on_points(self, msg: PointCloud2, layer: str) -> None:
        """A measured layer (x, y, z and the viewing direction vx, vy, vz; ``human/points`` also ``person``, the
        track whose mesh explains the point or -1): kept with its stamp; it ages with the robot clock (its margin
        grows by the unknown speed times its age), so a silent layer stops."""
        with_person = layer == "person_points" and any(f.name == PERSON_FIELD for f in msg.fields)
        try:
            cols = cloud_fields(msg, (*RAY_FIELDS, PERSON_FIELD) if with_person else RAY_FIELDS).astype(np.float64)
        except Exception as exc:
            self._bad(layer, f"{layer}: {exc}")
            return
        if not np.isfinite(cols[:, :6]).all():
            self._bad(layer, f"{layer}: NaN/inf points ({int((~np.isfinite(cols[:, :6]).all(axis=1)).sum())})")
            return
        try:
            person = decode_person(cols[:, 6], allow_unattributed=True) if with_person else None
        except ValueError as exc:
            self._bad(layer, f"{layer}: {exc}")
            return
        self.input_faults.pop(layer, None)
        st = stamp_to_ns(msg.header.stamp)
        last = self.points.get(layer)
        data = PointLayer(st, cols[:, :3], cols[:, 3:6], person)
        if self.mesh is not None and st > self.mesh.stamp_ns:
            # the camera frame's mesh is still to come (mesh_recovery publishes the layers first, and the topics
            # arrive in no fixed order): held until it does, so that each evaluation uses one frame's mesh and
            # layers (the person's points move with their own frame's velocity); the previous frame's layers
            # meanwhile, which age as between any two frames
            self.pending[layer] = (data, time.monotonic())
            return
        self.points[layer] = data
        if last is None or st > last.stamp_ns:
            self.evaluate()  # it completes its frame: acted on at once

    def _on_faces(self, msg: Mesh) -> None:
        F = np.array([t.vertex_indices for t in msg.triangles], dtype=np.int64).reshape(-1, 3)
        if len(F) == 0 or F.min() < 0:
            self._bad("faces", "human/faces: empty or negative indices")
            return
        if F.max() >= MAX_MESH_VERTICES:
            self._bad("faces", f"human/faces index vertex {int(F.max())}, over {MAX_MESH_VERTICES} (not a body mesh)")
            return
        self.input_faults.pop("faces", None)
        self.faces = MeshFaces(F)
        self._prepare_faces()

    def _prepare_faces(self) -> None:
        """The mesh topology, built when the faces (or the robot) arrive rather than at the first person."""
        if self.evaluator is not None and self.faces is not None:
            self.evaluator.geometry.prepare(self.faces.faces, self.faces.n_vertices)

    def _on_velocities(self, msg: PointCloud2) -> None:
        """``human/velocities``: one point per person whose velocity is trusted (x, y, z m/s world, person),
        of the frame its stamp names (used with that frame's mesh only). An empty cloud: no velocity trusted."""
        try:
            cols = cloud_fields(msg, VELOCITY_FIELDS).astype(np.float64)
            if not np.isfinite(cols[:, :3]).all():
                raise ValueError(f"NaN/inf velocities ({int((~np.isfinite(cols[:, :3]).all(axis=1)).sum())})")
            person = decode_person(cols[:, 3])
            if len(np.unique(person)) != len(person):
                raise ValueError("a person with two velocities")
        except Exception as exc:
            self._bad("velocity", f"human/velocities: {exc}")
            return
        self.input_faults.pop("velocity", None)
        self.velocity = (stamp_to_ns(msg.header.stamp), {int(k): v for k, v in zip(person, cols[:, :3], strict=True)})

    def _on_bridge_status(self, msg: DiagnosticArray) -> None:
        """A controller bridge's status: its ``fault`` value ('' none) per status name. A new fault is evaluated
        at once, so the stop goes out with it."""
        before = dict(self.bridge_faults)
        for st in msg.status:
            fault = next((kv.value for kv in st.values if kv.key == "fault"), "")
            if fault:
                self.bridge_faults[st.name] = fault
            else:
                self.bridge_faults.pop(st.name, None)
        if self.bridge_faults != before:
            if self.bridge_faults:
                self.get_logger().error(f"controller bridge in fault: {self._bridge_text()}")
            else:
                self.get_logger().info("controller bridge fault cleared")
            self.evaluate()

    def _bridge_text(self) -> str:
        return "; ".join(f"{name}: {why}" for name, why in sorted(self.bridge_faults.items()))

    def _on_restart(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        ok, why = self.monitor.request_restart()
        response.success, response.message = ok, why
        self.get_logger().info(f"restart requested: {why}")
        return response

    # ------------------------------------------------------------------ evaluation
    def _fault(self, now: float) -> str | None:
        if self.input_faults:
            return "; ".join(self.input_faults.values())
        if self.bridge_faults:
            return f"controller bridge in fault ({self._bridge_text()})"
        if self.geometry is None:
            return "no robot_description"
        if self.poses is None:
            return "no robot state"
        return self.fresh.fault(now)  # (a mesh without faces is the evaluator's fault to report)

    def _on_timer(self) -> None:
        now = time.monotonic()
        if self._robot_held and now - self._last_robot_eval >= 0.5 * self._min_period:
            self._last_robot_eval = now
            self.evaluate()
        elif now - self._last_eval >= 0.9 * self._period:
            self.evaluate()

    def evaluate(self) -> None:
        """One evaluation and publication; any exception becomes a protective stop."""
        t0 = time.perf_counter()
        now = time.monotonic()
        self._last_eval = now
        self._robot_held = False
        if self.pending:  # layers whose mesh did not come (withheld): used after the hold
            self._take_pending(now=now)
        ev = None
        try:
            fault = self._fault(now)
            if fault is not None:  # (also no robot model or no robot state yet)
                out = self.monitor.step(now, fault=fault)
            else:
                assert self.evaluator is not None and self.poses is not None
                ev = self.evaluator.evaluate(
                    now, self.poses, self.prev_poses, self.mesh, self.faces, self.velocity, points=self.points
                )
                out = ev.out
        except Exception as exc:  # the safe state for anything unexpected
            self.get_logger().error(f"evaluation failed: {exc}\n{traceback.format_exc()}", throttle_duration_sec=1.0)
            out = self.monitor.step(now, fault=f"internal error: {exc}")
            ev = None
        self.last_out = out
        self.evaluations += 1
        self._publish(out, ev)
        self.last_eval_ms = (self.last_eval_ms + [(time.perf_counter() - t0) * 1e3])[-500:]

    def _human_stamp(self) -> int:
        """The stamp of the camera frame the evaluation used, ns: the oldest of the mesh's and the measured
        layers' (a status reports a frame only once all of that frame's human data was in it)."""
        assert self.mesh is not None
        return min([self.mesh.stamp_ns, *(p.stamp_ns for p in self.points.values())])

    @property
    def geometry(self) -> RobotGeometry | None:
        """The robot's collision geometry (from the last valid robot_description)."""
        return self.evaluator.geometry if self.evaluator is not None else None

    # ------------------------------------------------------------------ outputs
    def _publish(self, out: SSMOutput, ev: Any) -> None:
        res = ev.result if ev is not None else None
        self.pub_scale.publish(Float64(data=float(out.speed_scale)))
        self.pub_stop.publish(Bool(data=bool(out.protective_stop)))
        self.pub_dist.publish(
            Float64(data=float(out.distance) if res is not None or math.isinf(out.distance) else math.nan)
        )
        stamps = [s for s in (self.poses[0] if self.poses else None, self.mesh.stamp_ns if self.mesh else None) if s]
        newest = max(stamps) if stamps else self.get_clock().now().nanoseconds
        now = time.monotonic()
        values = {
            "state": out.state.value,
            "protective_stop": str(out.protective_stop),
            "speed_scale": f"{out.speed_scale:.4f}",
            "raw_speed_scale": f"{out.raw_scale:.4f}",
            "reason": out.reason,
            "min_distance_m": f"{out.distance:.4f}",
        }
        if out.terms is not None:
            t = out.terms
            values |= {
                "S_p_m": f"{t.S_p:.4f}", "S_h_m": f"{t.S_h:.4f}", "S_r_m": f"{t.S_r:.4f}", "S_s_m": f"{t.S_s:.4f}",
                "C_m": f"{t.C:.4f}", "Z_d_m": f"{t.Z_d:.4f}", "Z_r_m": f"{t.Z_r:.4f}",
                "human_speed_mps": f"{t.v_h:.3f}", "robot_speed_mps": f"{t.v_r:.3f}",
            }  # fmt: skip
            if ev is not None:
                values |= {
                    "closest_layer": ev.layer,
                    "closest_link": ev.closest_link,
                    "closest_body_part": ev.closest_body_part,
                    "closest_person": "" if ev.person is None else str(ev.person),
                    "human_age_s": f"{ev.human_age_s:.3f}",
                }
        values["bridge_fault"] = self._bridge_text()
        values["robot_stamp_ns"] = str(self.poses[0]) if self.poses else ""
        values["human_stamp_ns"] = str(self._human_stamp()) if self.mesh else ""
        values["robot_state_age_s"] = f"{self.fresh.robot_age(now):.3f}"
        values["human_data_age_s"] = f"{self.fresh.human_age(now):.3f}"
        level = (
            DiagnosticStatus.ERROR
            if out.protective_stop
            else DiagnosticStatus.WARN
            if out.state is not SsmState.CLEAR
            else DiagnosticStatus.OK
        )
        st = DiagnosticStatus(
            level=level, name=f"{self.get_name()}: ssm", message=out.state.value, hardware_id="ssm",
            values=[KeyValue(key=k, value=v) for k, v in values.items()],
        )  # fmt: skip
        msg = DiagnosticArray(status=[st])
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(newest), 1_000_000_000)
        msg.header.frame_id = self.p["world_frame"]
        self.pub_status.publish(msg)
        if self.pub_line.get_subscription_count() == 0:
            return  # (a picture for RViz: no work for nobody)
        m = Marker(ns="ssm", id=0, type=Marker.LINE_LIST)
        m.header = msg.header
        if res is not None:
            m.action = Marker.ADD
            m.scale.x = 0.01
            m.color = ColorRGBA(r=1.0, g=0.1 if out.protective_stop else 0.8, b=0.1, a=1.0)
            m.points = [Point(x=float(a), y=float(b), z=float(c)) for a, b, c in (res.point_human, res.point_robot)]
        else:
            m.action = Marker.DELETE
        self.pub_line.publish(m)

    def _publish_diagnostics(self) -> None:
        topic = self.p["bridge_status_topic"]
        if self.bridge_faults and self.count_publishers(topic) == 0:
            self.get_logger().warning(f"the controller bridge in fault left ({self._bridge_text()}): forgotten")
            self.bridge_faults.clear()
        lat = np.asarray(self.last_eval_ms or [math.nan])
        out = self.last_out
        st = DiagnosticStatus(
            level=DiagnosticStatus.ERROR if out is None or out.protective_stop else DiagnosticStatus.OK,
            name=f"{self.get_name()}: monitor",
            message=out.state.value if out else "starting",
            hardware_id="ssm",
            values=[
                KeyValue(key="evaluations", value=str(self.evaluations)),
                # robot states evaluated later with a newer one, or by the timer (max_rate)
                KeyValue(key="held_robot_states", value=str(self.held_robot_states)),
                KeyValue(key="dropped_inputs", value=str(self.faults)),
                KeyValue(key="eval_median_ms", value=f"{np.nanmedian(lat):.2f}"),
                KeyValue(key="eval_p95_ms", value=f"{np.nanpercentile(lat, 95):.2f}"),
                KeyValue(key="reason", value=out.reason if out else ""),
            ],
        )
        msg = DiagnosticArray(status=[st])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.pub_diag.publish(msg)


def main(args: list[str] | None = None) -> int:
    """Console entry point: ``separation_monitor --ros-args --params-file config/separation_monitor.yaml``."""
    return run_node(SeparationMonitorNode, NODE_NAME, args)


if __name__ == "__main__":
    import sys

    sys.exit(main())
