# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Fault injection on the live graph (``test/test_faults_graph.py``, ``test/test_unknown_occupancy_graph.py``,
``benchmarks/bench_faults.py``).

The four nodes run as processes (:class:`~rgbd_human_ssm.tools.graph_run.Graph`); this process plays the
camera driver and the robot controller over DDS: it publishes a camera's colour, depth and camera_info on
``/input/...`` (camera_ingest's ``topics`` source) from views rendered once by the synthetic-scenario
renderer (a person standing far from the robot, near it, hidden behind an occluder, walking out of view, an
empty cell; fresh depth noise each frame, as a real sensor), ``/joint_states`` at 100 Hz, and it listens to
``/ssm/protective_stop``, ``/ssm/speed_scale`` and ``/ssm/status`` as a controller does (with a QoS deadline
on ``/ssm/protective_stop``). Every message is recorded with its arrival time (monotonic clock).

Each fault function injects one fault, measures and returns a :class:`FaultResult`: the time from the
injection to the first ``protective_stop`` True, whether the graph recovered (and how: the monitor's restart
rule), whether the node processes survived, and the number of false SAFE messages (``protective_stop`` False
while the true situation needed a stop or an input could not be trusted). Everything waits with a bound.
"""

from __future__ import annotations

import bisect
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rgbd_human_ssm.ros.take import take_waiting
from rgbd_human_ssm.tools.graph_run import Graph, NodeSpec

#: the camera of the rendered views: D455 at 424x240, 10 FPS (cheap on 2 cores, BlazePose finds the person)
FPS = 10.0
JOINT_RATE = 100.0
#: the monitor's settings for the tests: the shipped ones (config/separation_monitor.yaml) have
#: robot_timeout 0.1 s and human_timeout 0.5 s, which a loaded 2-core machine shared with other test runs can
#: miss now and then (a spurious stop: safe, but it makes "wait until clear" flaky)
TEST_MONITOR = {"robot_timeout": 0.3, "human_timeout": 1.0, "restart_clear_time": 0.5}
#: the deadline the controller requests on /ssm/protective_stop (the monitor offers output_deadline, 0.05 s)
CONTROLLER_DEADLINE = 0.2


@dataclass
class FaultResult:
    """One injected fault, as measured from outside the graph (times in s)."""

    fault: str
    timeout_s: float  # the configured timeout that must catch it (0: caught on the next message)
    time_to_stop_s: float | None  # injection -> first protective_stop True (None: none seen)
    recovered: bool
    how: str  # how it recovered (the restart rule), or why not
    survived: bool  # every node process alive at the end (the killed one restarted)
    false_safe: int  # protective_stop False while a stop was due or an input untrusted
    detail: dict[str, Any] = field(default_factory=dict)
    covered_by: str = ""  # what must catch it: the timeout's parameter name, or how it is caught


# ------------------------------------------------------------------------------------------------ views
@dataclass
class View:
    """A rendered camera view: colour, clean depth and the incidence cosine (for fresh noise each frame), the
    true person-robot distance (inf: nobody) and the fraction of the body's vertices inside the image."""

    name: str
    rgb: np.ndarray
    depth: np.ndarray
    cos: np.ndarray
    true_distance: float
    in_view: float
    no_depth: np.ndarray | None = None  # pixels without depth whatever the noise (the person's, for one view)

    @property
    def person(self) -> bool:
        return math.isfinite(self.true_distance)


class Views:
    """Renders the views once (a few hundred ms each): the robot still at the pose the driver publishes."""

    def __init__(self) -> None:
        from rgbd_human_ssm.core.distance import RobotGeometry
        from rgbd_human_ssm.simulation.synth import D455_424x240, SynthConfig, _FrameRenderer
        from rgbd_human_ssm.simulation.trajectory import scripted_trajectory

        self.cfg = SynthConfig(camera=D455_424x240)
        self.r = _FrameRenderer(self.cfg)
        self.q = scripted_trajectory(self.r.lower, self.r.upper, 0.0)
        self.T_shapes = self.r.T_world_robot @ self.r.kin.shape_transforms(self.q)
        self.geo = RobotGeometry(self.r.model.collision_shapes)
        self.camera = self.cfg.camera
        self.T_world_camera = self.r.T_world_cam
        self.joint_names = list(self.r.model.actuated_joint_names)

    def render(
        self,
        name: str,
        person_xy: tuple[float, float] | None,
        yaw: float = math.pi,
        occluder: bool = False,
        person_depth: bool = True,
        obstacle_xy: tuple[float, float] | None = None,
    ) -> View:
        from rgbd_human_ssm.core.geometry import primitive_mesh
        from rgbd_human_ssm.core.transforms import transform_points
        from rgbd_human_ssm.simulation.render import MeshObject
        from rgbd_human_ssm.simulation.synth import LABEL_PERSON, LABEL_ROBOT, _view_fractions, gait_targets

        r = self.r
        objs = [
            MeshObject(transform_points(self.T_shapes[k], v), fc, np.tile([0.85, 0.55, 0.15], (len(fc), 1)), 2)
            for k, (v, fc) in enumerate(r.shape_meshes)
        ]
        dist, in_view = math.inf, 0.0
        if person_xy is not None:
            body = r.body
            pose = body.aim_pose(gait_targets(0.0, 0.0), self.cfg.phenotype)
            V = body.place(body.forward(pose, self.cfg.phenotype), np.asarray(person_xy, float), yaw)["vertices"]
            objs.insert(0, MeshObject(V, body.faces, r.colors, LABEL_PERSON, smooth=True))
            dist = float(self.geo.distance(V, body.faces, self.T_shapes).distance)
        if obstacle_xy is not None:  # something the network does not see as a person (a second person it
            # missed, a carried object): a person-sized block in clothes' colour, standing on the floor
            ov, of = primitive_mesh("box", size=np.array([0.45, 0.3, 1.7]))
            ov = ov + [obstacle_xy[0], obstacle_xy[1], 0.85]
            objs.append(MeshObject(ov, of, np.tile([0.25, 0.3, 0.45], (len(of), 1)), LABEL_PERSON))
            dist = min(dist, float(self.geo.distance(ov, of, self.T_shapes).distance))
        if occluder:  # a robot-coloured column between the camera and the near person (a UR5e's links are too
            # thin to hide a whole person): the camera sees the occluder, the person is still there
            bv, bf = primitive_mesh("box", size=np.array([0.7, 0.7, 2.2]))
            objs.append(MeshObject(bv + [2.0, -0.65, 1.1], bf, np.tile([0.85, 0.55, 0.15], (len(bf), 1)), LABEL_ROBOT))
        res = r.renderer.render(r.T_world_cam, (), objs, background=r.static)
        if person_xy is not None and obstacle_xy is None:
            visible, in_view = _view_fractions(res.label, V, r.T_world_cam, self.camera)
            if occluder and visible > 0.05:
                raise RuntimeError(f"the occluder leaves {visible:.0%} of the person visible")
        no_depth = None if person_depth else res.label == LABEL_PERSON  # e.g. black clothes in an IR stereo
        return View(name, res.color, res.depth.astype(np.float32), res.cos_incidence, dist, in_view, no_depth)

    def noisy_depth(self, view: View, rng: np.random.Generator) -> np.ndarray:
        d = self.cfg.noise.apply(view.depth, self.camera.fx, rng, view.cos).astype(np.float32)
        if view.no_depth is not None:
            d[view.no_depth] = np.nan
        return d


def standard_views(views: Views) -> dict[str, View]:
    """far (1.2 m from the robot, whole body in view), near (0.3 m: a stop is due), near behind an occluder,
    near with no depth on the body, empty, and ``leave_k`` steps of a person walking out of the image's right
    edge."""
    out = {
        "far": views.render("far", (1.7, 0.9)),
        "near": views.render("near", (0.9, -0.2)),
        "occluded": views.render("occluded", (0.9, -0.2), occluder=True),
        "near_no_depth": views.render("near_no_depth", (0.9, -0.2), person_depth=False),
        "empty": views.render("empty", None),
        # nobody the network can see, but something person-sized 0.3 m from the robot
        "obstacle_near": views.render("obstacle_near", None, obstacle_xy=(0.9, -0.35)),
    }
    for k, y in enumerate((1.2, 1.5, 1.8, 2.1, 2.4)):
        out[f"leave_{k}"] = views.render(f"leave_{k}", (1.7, y), yaw=math.pi / 2)
    return out


# ----------------------------------------------------------------------------------------------- driver
class Driver:
    """The camera driver, the robot's joint-state publisher (each on its own thread, paced by the monotonic
    clock) and a controller listening to the monitor (an executor on a third thread), in this process."""

    def __init__(self, context: object, views: Views, scenes: dict[str, View], fps: float = FPS) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.duration import Duration
        from rclpy.event_handler import SubscriptionEventCallbacks
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile
        from sensor_msgs.msg import CameraInfo, Image, JointState
        from std_msgs.msg import Bool, Float64, Header

        from rgbd_human_ssm.ros.conversions import camera_info_msg, color_msg, depth_msg
        from rgbd_human_ssm.ros.qos import JOINT_STATES_QOS, ROBOT_STATE_QOS, SENSOR_QOS

        self.views, self.scenes, self.fps = views, scenes, fps
        self.node = rclpy.create_node("fault_driver", context=context)
        n = self.node
        self.pub_color = n.create_publisher(Image, "/input/color/image_raw", SENSOR_QOS)
        self.pub_depth = n.create_publisher(Image, "/input/depth/image_raw", SENSOR_QOS)
        self.pub_info = n.create_publisher(CameraInfo, "/input/color/camera_info", SENSOR_QOS)
        self.pub_js = n.create_publisher(JointState, "/joint_states", JOINT_STATES_QOS)
        self._Header, self._JointState, self._DiagnosticArray = Header, JointState, DiagnosticArray
        self._color_msg, self._depth_msg, self._info_msg = color_msg, depth_msg, camera_info_msg
        self._color_cache: dict[str, Any] = {}
        self._depth_cache: dict[str, list[Any]] = {}
        self.rng = np.random.default_rng(7)
        # what the camera shows and how (set from the main thread; read by the publishing threads)
        self.scene = "far"
        self.camera_mode = "live"  # live | freeze_stamp (same frame, same stamp) | freeze_image (new stamps) | off
        self.depth_invalid = False
        self.robot_stamp_offset_ns = 0  # a clock jump: joint-state stamps this much off the wall clock
        self._last_frame: tuple[int, Any, Any] | None = None
        self.frames_out = 0
        # the controller's view of the monitor: (arrival, value); ssm/status kept serialized (decoded on demand:
        # it comes at 100+ Hz and decoding each in Python would starve the publishing threads)
        self.stop: list[tuple[float, bool]] = []
        self.scale: list[tuple[float, float]] = []
        # (arrival, serialized status, its DDS source timestamp: when the monitor published it, ns)
        self._status_raw: list[tuple[float, bytes, int]] = []
        self._status_decoded: dict[int, dict[str, str]] = {}
        self.deadline_missed: list[tuple[float, int]] = []
        # the monitor's QoS with a deep history here (10 s at 100 Hz): a stall of this process loses nothing
        r = ROBOT_STATE_QOS
        qos = QoSProfile(history=r.history, depth=1000, reliability=r.reliability, durability=r.durability)
        dl = QoSProfile(
            history=r.history, depth=1000, reliability=r.reliability, durability=r.durability,
            deadline=Duration(nanoseconds=int(CONTROLLER_DEADLINE * 1e9)),
        )  # fmt: skip
        n.create_subscription(
            Bool,
            "/ssm/protective_stop",
            lambda m: self.stop.append((time.monotonic(), bool(m.data))),
            dl,
            event_callbacks=SubscriptionEventCallbacks(
                deadline=lambda e: self.deadline_missed.append((time.monotonic(), e.total_count))
            ),
        )
        # speed_scale and status come at 100+ Hz each: taken straight from their queues by a thread (a node no
        # executor spins), not one executor callback each, which would starve this process on 2 shared cores
        self.tap = rclpy.create_node("fault_tap", context=context)
        self._taps = [
            (self.tap.create_subscription(Float64, "/ssm/speed_scale", lambda m: None, qos), self.scale, False),
            (
                self.tap.create_subscription(DiagnosticArray, "/ssm/status", lambda m: None, qos, raw=True),
                self._status_raw,
                True,
            ),
        ]
        self.ex = SingleThreadedExecutor(context=context)
        self.ex.add_node(n)
        self._halt = threading.Event()
        self._threads = [
            threading.Thread(target=self._spin, daemon=True),
            threading.Thread(target=self._drain, daemon=True),
            threading.Thread(target=self._paced, args=(1.0 / JOINT_RATE, self._publish_joints), daemon=True),
            threading.Thread(target=self._paced, args=(1.0 / fps, self._publish_camera), daemon=True),
        ]
        for t in self._threads:
            t.start()

    def _spin(self) -> None:
        while not self._halt.is_set():
            self.ex.spin_once(timeout_sec=0.01)

    def _drain(self) -> None:
        while not self._halt.wait(0.005):  # queues keep the last 10: 100 ms at 100 Hz
            for sub, out, raw in self._taps:
                for msg, info in take_waiting(sub, 1_000):
                    if raw:
                        out.append((time.monotonic(), msg, int(info.get("source_timestamp") or 0)))
                    else:
                        out.append((time.monotonic(), msg.data))

    def _paced(self, period: float, fn: Callable[[], None]) -> None:
        nxt = time.monotonic()
        while not self._halt.is_set():
            fn()
            nxt += period
            delay = nxt - time.monotonic()
            if delay < -period:  # far behind (a stall): do not burst, start over
                nxt, delay = time.monotonic(), 0.0
            self._halt.wait(max(0.0, delay))

    def close(self) -> None:
        self._halt.set()
        for t in self._threads:
            t.join(timeout=5.0)
        self.ex.shutdown()
        self.node.destroy_node()
        self.tap.destroy_node()

    def _publish_joints(self) -> None:
        js = self._JointState(name=self.views.joint_names, position=[float(v) for v in self.views.q])
        st = time.time_ns() + self.robot_stamp_offset_ns
        js.header.stamp.sec, js.header.stamp.nanosec = divmod(st, 1_000_000_000)
        self.pub_js.publish(js)

    def _publish_camera(self) -> None:
        mode = self.camera_mode
        if mode == "off":
            return
        if mode in ("freeze_stamp", "freeze_image") and self._last_frame is not None:
            stamp, cmsg, dmsg = self._last_frame
            if mode == "freeze_image":
                stamp = time.time_ns()
        else:
            stamp = time.time_ns()  # before the scene is read: a frame stamped after show() shows the new scene
            view = self.scenes[self.scene]
            if view.name not in self._color_cache:
                self._color_cache[view.name] = self._color_msg(view.rgb, self._Header())
            cmsg = self._color_cache[view.name]
            if self.depth_invalid:  # 0 mm: no depth at any pixel
                dmsg = self._depth_msg(np.zeros_like(view.depth), self._Header())
            else:  # a few noise draws per view, in turn (each frame differs from the one before)
                if view.name not in self._depth_cache:
                    self._depth_cache[view.name] = [
                        self._depth_msg(self.views.noisy_depth(view, self.rng), self._Header()) for _ in range(4)
                    ]
                dmsg = self._depth_cache[view.name][self.frames_out % 4]
            self._last_frame = (stamp, cmsg, dmsg)
        h = self._Header(frame_id="camera_color_optical_frame")
        h.stamp.sec, h.stamp.nanosec = divmod(stamp, 1_000_000_000)
        cmsg.header = dmsg.header = h
        self.pub_color.publish(cmsg)
        self.pub_depth.publish(dmsg)
        self.pub_info.publish(self._info_msg(self.views.camera, h))
        self.frames_out += 1

    # ----------------------------------------------------------------- what the controller saw
    def _status(self, i: int) -> dict[str, str]:
        from rclpy.serialization import deserialize_message

        if i not in self._status_decoded:
            m = deserialize_message(self._status_raw[i][1], self._DiagnosticArray)
            self._status_decoded[i] = {kv.key: kv.value for kv in m.status[0].values}
        return self._status_decoded[i]

    def statuses(self, t0: float, t1: float = math.inf) -> list[tuple[float, dict[str, str]]]:
        """The ssm/status messages that arrived in [t0, t1], decoded."""
        return [(t, s) for t, _, s in self.statuses_published(t0, t1)]

    def statuses_published(self, t0: float, t1: float = math.inf) -> list[tuple[float, int, dict[str, str]]]:
        """The same, each as (arrival, publication time on the monitor's side in ns from DDS, status)."""
        raw = self._status_raw[:]  # in arrival order (one thread appends)
        i0 = bisect.bisect_left(raw, t0, key=lambda x: x[0])
        i1 = bisect.bisect_right(raw, t1, key=lambda x: x[0])
        return [(raw[i][0], raw[i][2], self._status(i)) for i in range(i0, i1)]

    def first_status(self, since: float, pred: Callable[[dict[str, str]], bool]) -> float | None:
        """Arrival time of the first ssm/status since ``since`` for which ``pred`` holds."""
        return next((t for t, s in self.statuses(since) if pred(s)), None)

    def safe_statuses(self, since: float, until: float, used_after_ns: int = 0) -> int:
        """ssm/status messages in [since, until] with the stop released (or a speed scale above 0) that used a
        camera frame stamped at or after ``used_after_ns`` (one stream: in the monitor's own order)."""
        n = 0
        for _, s in self.statuses(since, until):
            try:
                used = int(s.get("human_stamp_ns") or 0) >= used_after_ns
                safe = s.get("protective_stop") == "False" or float(s.get("speed_scale", "0")) > 0.0
            except ValueError:
                continue
            n += used and safe
        return n

    def last_status(self) -> dict[str, str]:
        n = len(self._status_raw)
        return self._status(n - 1) if n else {}

    def stop_since(self, t: float) -> list[tuple[float, bool]]:
        return [s for s in self.stop[:] if s[0] >= t]

    def first(self, value: bool, since: float) -> float | None:
        return next((t for t, v in self.stop[:] if t >= since and v is value), None)

    def safe_between(self, t0: float, t1: float, since: float | None = None) -> int:
        """Messages that said SAFE in [t0, t1]: protective_stop False, and speed_scale above 0. The scale is
        taken by another thread than the stop, so its arrival times are not in the same order: on its stream the
        window starts no sooner than its first 0 after ``since`` (the injection), before which the messages were
        published before the stop."""
        n = sum(1 for t, v in self.stop[:] if t0 <= t <= t1 and not v)
        scale = self.scale[:]
        first0 = next((t for t, v in scale if t >= (t0 if since is None else since) and v == 0.0), None)
        start = t0 if first0 is None else max(t0, first0)
        return n + sum(1 for t, v in scale if start <= t <= t1 and v > 0.0)

    def reasons_between(self, t0: float, t1: float) -> list[str]:
        """The distinct successive ssm/status reasons in [t0, t1] (numbers stripped)."""
        import re

        out: list[str] = []
        for _, s in self.statuses(t0, t1):
            r = re.sub(r"\d+\.\d+", "#", s.get("reason", ""))
            if not out or out[-1] != r:
                out.append(r)
        return out


# ------------------------------------------------------------------------------------------------ rig
def learn_background(views: Views, empty: View, path: str, frames: int = 20) -> str:
    """The empty cell's background model (``background.npz``) learned from ``frames`` noisy depth images of
    the ``empty`` view, the robot's pixels masked out, as ``rgbd-ssm background`` learns it from a recording."""
    from rgbd_human_ssm.core.depth_scene import BackgroundModel, RobotDepthRenderer

    robot_depth, _ = RobotDepthRenderer(views.r.model.collision_shapes, views.camera).render(
        views.T_shapes, views.T_world_camera
    )
    rng = np.random.default_rng(11)
    bg = BackgroundModel.learn(
        (views.noisy_depth(empty, rng) for _ in range(frames)),
        views.camera,
        views.T_world_camera,
        robot_masks=[np.isfinite(robot_depth)] * frames,
    )
    return str(bg.save(path))


def graph_specs(views: Views, monitor: dict[str, object], background: str = "") -> list[NodeSpec]:
    """The four nodes set up for the driver: camera_ingest passes ``/input/...`` through with the rendered
    camera's pose, robot_twin the UR5e on its table, mesh_recovery with the empty cell's ``background`` (if
    any: then it publishes unknown occupancy), the monitor with ``monitor`` overrides."""
    from rgbd_human_ssm.core.transforms import matrix_to_quat_xyzw

    T = views.T_world_camera
    return [
        NodeSpec(
            "camera_ingest",
            {
                "source": "topics",
                "camera_position": [float(v) for v in T[:3, 3]],
                "camera_orientation": [float(v) for v in matrix_to_quat_xyzw(T)],
            },
        ),
        NodeSpec(
            "robot_twin",
            {"urdf_path": views.cfg.urdf, "base_position": list(views.cfg.robot_base), "marker_rate": 0.0},
        ),
        NodeSpec("mesh_recovery", {"marker_rate": 0.0} | ({"background_path": background} if background else {})),
        NodeSpec("separation_monitor", dict(monitor)),
    ]


class FaultRig:
    """The graph, the driver and the views; :meth:`close` stops everything."""

    def __init__(
        self,
        context: object,
        monitor: dict[str, object] | None = None,
        log: Callable[[str], None] = lambda s: None,
        ready_timeout: float = 120.0,
        background: str = "",
    ) -> None:
        """``background``: a path to learn the empty cell's model into (mesh_recovery then publishes unknown
        occupancy); "" = none, as in a cell without one."""
        self.views = Views()
        self.scenes = standard_views(self.views)
        self.monitor = dict(TEST_MONITOR if monitor is None else monitor)
        if background:
            background = learn_background(self.views, self.scenes["empty"], background)
        self.graph = Graph(graph_specs(self.views, self.monitor, background), log=log)
        self.params = self._monitor_params()
        self.driver = Driver(context, self.views, self.scenes)
        try:
            self.graph.start()
            self.settle("far", ready_timeout)
        except BaseException:
            self.close()
            raise

    def _monitor_params(self) -> dict[str, Any]:
        import yaml

        cfg = yaml.safe_load((self.graph.config_dir / "separation_monitor.yaml").read_text())
        return {**cfg["separation_monitor"]["ros__parameters"], **self.monitor}

    def close(self, timeout: float = 30.0) -> dict[str, int]:
        """SIGINT to every node (exit codes; a node that needs longer than ``timeout`` is killed: -9)."""
        codes = self.graph.stop(timeout)
        self.driver.close()
        return codes

    @staticmethod
    def wait(predicate: Callable[[], bool], timeout: float, poll: float = 0.02) -> bool:
        """Poll ``predicate`` until it holds or ``timeout`` s pass (bounded); its last value."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return True
            time.sleep(poll)
        return predicate()

    @staticmethod
    def pause(seconds: float) -> None:
        time.sleep(max(0.0, seconds))

    # ----------------------------------------------------------------- the scene
    def show(self, scene: str) -> int:
        """Switch the camera to ``scene``; the wall-clock time (ns) from which every frame shows it."""
        self.driver.scene = scene
        return time.time_ns()

    def walk_out(self) -> None:
        """The person walks out of the image's right edge (0.3 m steps at 1 m/s), leaving it empty."""
        if self.scenes[self.driver.scene].person:
            self.show("far")
            self.pause(0.5)
            for k in range(5):
                self.show(f"leave_{k}")
                self.pause(0.3)
        self.show("empty")

    def walk_in(self) -> None:
        """The person walks back in across the right edge to the far spot."""
        for k in reversed(range(5)):
            self.show(f"leave_{k}")
            self.pause(0.3)
        self.show("far")

    def sees(self, scene: str, since_ns: int) -> bool:
        """The monitor's last status used a camera frame of ``scene`` (stamped after ``since_ns``)."""
        s = self.driver.last_status()
        try:
            if int(s.get("human_stamp_ns") or 0) < since_ns:
                return False
        except ValueError:
            return False
        view = self.scenes[scene]
        if not view.person:
            return s.get("reason") == "no person in view"
        try:
            return abs(float(s.get("min_distance_m", "nan")) - view.true_distance) < 0.3
        except ValueError:
            return False

    def clear_now(self) -> bool:
        """The last protective_stop seen is False and recent."""
        s = self.driver.stop
        return bool(s) and s[-1][1] is False and time.monotonic() - s[-1][0] < 0.5

    def settle(self, scene: str = "far", timeout: float = 60.0) -> None:
        """A healthy graph and camera, the camera showing ``scene`` (the person walks out for "empty"), the
        monitor using it and clear (the restart rule done)."""
        d = self.driver
        d.camera_mode, d.depth_invalid, d.robot_stamp_offset_ns, d.joints_on = "live", False, 0, True
        for name in self.graph.dead():
            self.graph.restart(name)
        if scene == "empty":
            self.walk_out()
            t = time.time_ns()
        else:
            t = self.show(scene)
        if not self.wait(lambda: self.clear_now() and self.sees(scene, t), timeout):
            raise RuntimeError(
                f"not clear on {scene!r} within {timeout} s (exited: {self.graph.dead()}; last status: "
                f"{d.last_status().get('reason')!r}, {d.last_status().get('min_distance_m')} m)"
            )

    def _clear_period(self, since: float) -> float | None:
        """The clear period the restart rule waited, s, on the statuses' DDS source timestamps (the monitor's
        publication times): from the first "stopped, awaiting restart" status of the last clear run to the first
        status with the stop released, after the first status since ``since`` that stops for a cause (a clear run
        already going at ``since`` belongs to an earlier stop: its release once read as a 0.12 s clear period).
        Not on the robot-state stamps the statuses carry: the monitor's rule runs on its own clock, and a stall of
        this process's joint-state thread holds those stamps while that clock goes on (a 0.5 s clear once read as
        0.13 s on those stamps, in a loaded CI run)."""
        stopped, start = False, None
        for _, published, s in self.driver.statuses_published(since):
            stop = s.get("protective_stop")
            if not stopped:  # a stop for a cause; not the clear run of an earlier one, still going at ``since``
                stopped = stop == "True" and not s.get("reason", "").startswith("stopped, awaiting")
                continue
            if stop == "False":
                return None if start is None or not published else (published - start) * 1e-9
            waiting = s.get("reason", "").startswith("stopped, awaiting") and published
            start = (start or published) if waiting else None
        return None

    def alive(self) -> bool:
        return not self.graph.dead()

    # ----------------------------------------------------------------- measurements
    def stop_after(self, t0: float, timeout: float) -> float | None:
        """Seconds from ``t0`` to the first protective_stop True after it (None: none within ``timeout``)."""
        d = self.driver
        self.wait(lambda: d.first(True, t0) is not None, timeout)
        t = d.first(True, t0)
        return None if t is None else t - t0

    def recover(
        self, t_fixed: float, timeout: float = 30.0, since: float | None = None
    ) -> tuple[bool, str, float | None, float | None]:
        """Wait for the stop to clear after the fault was removed at ``t_fixed``: (cleared, how, when, the clear
        period the restart rule waited). The period is read from ssm/status alone, on the times the monitor
        published them (DDS source timestamps), so this process's own delays do
        not enter it: after the first stopped status since ``since`` (the injection), from the first "stopped,
        awaiting restart" status of the last clear run to the first status with the stop released; None if not
        seen."""
        d = self.driver
        self.wait(lambda: d.first(False, t_fixed) is not None, timeout)
        t_clear = d.first(False, t_fixed)
        if t_clear is None:
            last = d.statuses(time.monotonic() - 5.0)[-3:]
            why = "; ".join(f"{s.get('reason', '')} [closest_person {s.get('closest_person', '?')}]" for _, s in last)
            return (
                False,
                f"still stopped {timeout:.0f} s after the fault was removed (the last reasons: {why})",
                None,
                None,
            )
        held = self._clear_period(t_fixed if since is None else since)
        if held is None:  # (the status stream may lag the stop stream a little)
            self.wait(lambda: self._clear_period(t_fixed if since is None else since) is not None, 2.0)
            held = self._clear_period(t_fixed if since is None else since)
        if self.params["restart_mode"] != "auto":
            return True, "manual: ssm/restart", t_clear, held
        text = "?" if held is None else f"{held:.2f} s"
        return True, f"auto, {text} clear (restart_clear_time {self.params['restart_clear_time']:g} s)", t_clear, held


# ------------------------------------------------------------------------------------------------ faults
#: allowance on top of a timeout for the detection: the camera period (0.1 s), the frame in flight through
#: mesh recovery (<= 0.2 s on the shared cores), the monitor's period (0.01 s) and DDS and scheduling on a
#: loaded 2-core machine
DETECTION_MARGIN = 0.75


def _stopped_by(rig: FaultRig, since: float, cause: str, timeout: float) -> float | None:
    """Seconds from ``since`` to the first ssm/status that stops for ``cause`` (a substring of its reason):
    the stop this fault caused, not one that a loaded machine caused a moment earlier (None: none within
    ``timeout``)."""
    d = rig.driver

    def hit(s: dict[str, str]) -> bool:
        return s.get("protective_stop") == "True" and cause in s.get("reason", "")

    rig.wait(lambda: d.first_status(since, hit) is not None, timeout)
    t = d.first_status(since, hit)
    return None if t is None else t - since


def kill_node(rig: FaultRig, name: str, hold: float = 1.0, restart_timeout: float = 90.0) -> FaultResult:
    """SIGKILL ``name`` while the graph is clear: the stop must come within its input's timeout and hold while
    the node is dead; the node is started again and the graph must recover by the restart rule."""
    p = rig.params
    param = "robot_timeout" if name == "robot_twin" else "human_timeout"
    timeout = float(p[param])
    rig.settle("far")
    d = rig.driver
    t_kill = time.monotonic()
    code = rig.graph.kill(name)
    tts = _stopped_by(rig, t_kill, "robot state" if name == "robot_twin" else "human data", timeout + 5.0)
    rig.pause(hold - (time.monotonic() - t_kill))  # dead a while: the stop must hold
    others_alive = set(rig.graph.dead()) == {name}
    t_restart = time.monotonic()
    rig.graph.restart(name)
    recovered, how, t_clear, held = rig.recover(t_restart, restart_timeout, since=t_kill)
    if t_clear is not None:
        how += f"; {t_clear - t_restart:.1f} s after the restart"
    return FaultResult(
        f"kill {name} (SIGKILL)",
        timeout,
        tts,
        recovered,
        how,
        others_alive and rig.alive(),
        # from when the stop is due (the timeout, plus the margin) until the node is started again
        d.safe_between(t_kill + timeout + DETECTION_MARGIN, t_restart, since=t_kill),
        {
            "exit_code": code,
            "reasons": d.reasons_between(t_kill, t_kill + (tts or 0.0) + 0.5),
            "restart_clear_s": held,
        },
        param,
    )


def _stale_camera(rig: FaultRig, fault: str, inject: Callable[[], None], heal: Callable[[], None], duration: float):
    """A camera fault that must make the human input stale (no frame gets through camera_ingest): the stop
    within human_timeout, held while it lasts, then the restart rule once frames flow again."""
    timeout = float(rig.params["human_timeout"])
    rig.settle("far")
    d = rig.driver
    t0 = time.monotonic()
    inject()
    tts = _stopped_by(rig, t0, "human data", duration + timeout + 5.0)
    rig.pause(duration - (time.monotonic() - t0))
    t1 = time.monotonic()
    heal()
    recovered, how, _, held = rig.recover(t1, since=t0)
    fs = d.safe_between(t0 + timeout + DETECTION_MARGIN, t1, since=t0)
    detail = {"reasons": d.reasons_between(t0, t1), "restart_clear_s": held}
    return FaultResult(fault, timeout, tts, recovered, how, rig.alive(), fs, detail, "human_timeout")


def camera_freeze(rig: FaultRig, mode: str, duration: float = 2.5) -> FaultResult:
    """The camera keeps sending its last frame: ``freeze_stamp`` (same stamp: camera_ingest drops it as
    ``stamp_order``) or ``freeze_image`` (same bytes, new stamps: dropped as ``frozen`` after one repeat)."""
    d = rig.driver
    what = "same frame and stamp" if mode == "freeze_stamp" else "same image, new stamps"
    return _stale_camera(
        rig, f"camera freezes {duration:g} s ({what})", lambda: setattr(d, "camera_mode", mode),
        lambda: setattr(d, "camera_mode", "live"), duration,
    )  # fmt: skip


def depth_all_invalid(rig: FaultRig, duration: float = 2.5) -> FaultResult:
    """Every depth pixel 0 (a blind depth sensor) for ``duration`` s: camera_ingest drops the pairs
    (``no_depth``), the human input goes stale."""
    d = rig.driver
    return _stale_camera(
        rig, f"depth all invalid {duration:g} s", lambda: setattr(d, "depth_invalid", True),
        lambda: setattr(d, "depth_invalid", False), duration,
    )  # fmt: skip


def no_depth_on_person(rig: FaultRig, duration: float = 3.0) -> FaultResult:
    """A person steps in near the robot with no valid depth on the body (black clothing for an IR stereo
    camera): detected but never placed. It must not read as "nobody in view": the stop within human_timeout."""
    timeout = float(rig.params["human_timeout"])
    rig.settle("empty")
    d = rig.driver
    t0 = time.monotonic()
    rig.show("near_no_depth")
    tts = _stopped_by(rig, t0, "human data", duration + timeout + 5.0)
    rig.pause(duration - (time.monotonic() - t0))
    t1 = time.monotonic()
    fs = d.safe_between(t0 + timeout + DETECTION_MARGIN, t1, since=t0)
    rig.show("empty")  # gone again (never placed, so it may leave unseen)
    recovered, how, _, held = rig.recover(t1, since=t0)
    return FaultResult(
        "no depth on the person (appears near the robot)",
        timeout, tts, recovered, how, rig.alive(), fs,
        {"reasons": d.reasons_between(t0, t1), "restart_clear_s": held}, "human_timeout",
    )  # fmt: skip


def _seen_near(rig: FaultRig, since: float, shown_ns: int, timeout: float = 10.0) -> float | None:
    """Seconds from ``since`` to the first ssm/status that used a frame of the person near the robot (shown
    at ``shown_ns``) and stopped (None: none within ``timeout``)."""
    d = rig.driver

    def hit(s: dict[str, str]) -> bool:
        return s.get("protective_stop") == "True" and int(s.get("human_stamp_ns") or 0) >= shown_ns

    rig.wait(lambda: d.first_status(since, hit) is not None, timeout)
    t = d.first_status(since, hit)
    return None if t is None else t - since


def occlusion(rig: FaultRig, duration: float = 2.0) -> FaultResult:
    """The person stands 0.3 m from the robot (a stop is due all along) and is hidden from the camera for
    ``duration`` s: the stop must never release (the person vanished inside the image: not gone). A false SAFE
    is any ssm/status with the stop released after the monitor first used a frame of the person near."""
    rig.settle("far")
    d = rig.driver
    t_near = time.monotonic()
    shown = rig.show("near")
    t_stopped = _seen_near(rig, t_near, shown)
    if t_stopped is None:
        raise RuntimeError(f"no stop with the person near the robot: {d.last_status().get('reason')}")
    rig.pause(1.0)  # tracked near the robot
    t0 = time.monotonic()
    rig.show("occluded")
    rig.pause(duration)
    t1 = time.monotonic()
    rig.show("near")
    rig.pause(1.5)  # seen again near the robot: still stopped
    t2 = time.monotonic()
    fs = d.safe_statuses(t_near + t_stopped, t2)
    rig.show("far")  # the person walks away: the restart rule
    recovered, how, _, held = rig.recover(t2, since=t1)
    return FaultResult(
        f"person occluded {duration:g} s, 0.3 m from the robot",
        0.0, None, recovered, how, rig.alive(), fs,
        {"reasons": d.reasons_between(t0, t1), "restart_clear_s": held, "stopped_before_s": t_stopped},
        "stop held (already stopped)",
    )  # fmt: skip


def leave_and_return(rig: FaultRig, away: float = 2.0) -> FaultResult:
    """The person walks out of the image's right edge, the cell is empty for ``away`` s (nobody in view is
    clear), the person walks back in and up to the robot: the stop (time to stop counted from the person
    shown near the robot to the first status that used such a frame; a false SAFE is any status with the stop
    released that used a later frame)."""
    rig.settle("far")
    d = rig.driver
    rig.walk_out()
    t_out = time.monotonic()
    rig.pause(away)
    t_back = time.monotonic()
    reasons_away = d.reasons_between(t_out, t_back)
    rig.walk_in()
    rig.pause(1.0)
    t_far = time.monotonic()
    t_near = time.monotonic()
    shown = rig.show("near")
    tts = _seen_near(rig, t_near, shown)
    rig.pause(1.0)
    t_end = time.monotonic()
    # the first frame after the jump is not counted: the person moved 0.9 m within one camera period (not a
    # walk), and mesh recovery may bridge that one frame with the tracked position (max_gap)
    fs = d.safe_statuses(t_near, t_end, used_after_ns=shown + int(1e9 / rig.driver.fps))
    rig.show("far")
    recovered, how, _, held = rig.recover(t_end, since=t_near)
    seen_again = any(r.startswith("separation") for r in d.reasons_between(t_back, t_far))
    return FaultResult(
        f"person leaves the view {away:g} s and comes back",
        0.0, tts, recovered, how, rig.alive(), fs,
        {"reasons_away": reasons_away, "seen_again": seen_again, "restart_clear_s": held}, "person back near the robot",
    )  # fmt: skip


def clock_jump(rig: FaultRig, back: float = 5.0) -> FaultResult:
    """The robot's joint-state stamps jump back by ``back`` s (a bag loop): the monitor stops at the next robot
    state (the input's time line broke), then the restart rule applies on the new time line."""
    rig.settle("far")
    d = rig.driver
    t0 = time.monotonic()
    d.robot_stamp_offset_ns = -int(back * 1e9)
    tts = _stopped_by(rig, t0, "clock jump", 5.0)
    t_stop = t0 + (tts or 0.0)
    recovered, how, t_clear, held = rig.recover(t_stop + 0.001, since=t0)
    return FaultResult(
        f"robot clock jumps back {back:g} s",
        0.0, tts, recovered, how, rig.alive(), 0,
        {
            "reasons": d.reasons_between(t0, t_stop + 0.2),
            "stopped_for_s": None if t_clear is None else t_clear - t_stop,
            "restart_clear_s": held,
        },
        "next robot state",
    )  # fmt: skip


def kill_monitor(rig: FaultRig, quiet: float = 1.0, restart_timeout: float = 60.0) -> FaultResult:
    """SIGKILL the separation monitor: the controller (requesting the deadline CONTROLLER_DEADLINE on
    /ssm/protective_stop) gets a deadline-missed event, again every deadline, and no further message: it must
    stop on the event, as the monitor cannot tell it any more. Started again, the monitor starts stopped and
    clears by the restart rule (its first messages may go out before the controller is matched: a controller
    treats the time before its first message as stopped, too)."""
    rig.settle("far")
    d = rig.driver
    n0 = len(d.deadline_missed)
    last_before = d.stop[-1][1] if d.stop else None
    t_kill = time.monotonic()
    code = rig.graph.kill("separation_monitor")
    rig.wait(lambda: len(d.deadline_missed) > n0, CONTROLLER_DEADLINE + 5.0)
    t_event = d.deadline_missed[n0][0] if len(d.deadline_missed) > n0 else None
    rig.pause(quiet)
    after = d.stop_since(t_event) if t_event is not None else []
    events = len(d.deadline_missed) - n0
    others_alive = set(rig.graph.dead()) == {"separation_monitor"}
    t_restart = time.monotonic()
    rig.graph.restart("separation_monitor")
    recovered, how, _, held = rig.recover(t_restart, restart_timeout, since=t_restart)
    first_after = d.stop_since(t_restart)
    return FaultResult(
        "kill separation_monitor (SIGKILL)",
        CONTROLLER_DEADLINE,
        None if t_event is None else t_event - t_kill,
        recovered,
        how,
        others_alive and rig.alive(),
        0,
        {
            "exit_code": code,
            "last_before_kill": last_before,
            "messages_after_deadline_event": len(after),
            "deadline_events": events,
            "restart_clear_s": held,
            # the restarted monitor's first message this controller received (True: it starts stopped)
            "first_after_restart": first_after[0][1] if first_after else None,
        },
        "controller's QoS deadline",
    )


ALL_FAULTS: dict[str, Callable[[FaultRig], FaultResult]] = {
    "kill camera_ingest": lambda r: kill_node(r, "camera_ingest"),
    "kill mesh_recovery": lambda r: kill_node(r, "mesh_recovery"),
    "kill robot_twin": lambda r: kill_node(r, "robot_twin"),
    "camera freeze, same stamp": lambda r: camera_freeze(r, "freeze_stamp"),
    "camera freeze, same image": lambda r: camera_freeze(r, "freeze_image"),
    "depth all invalid": depth_all_invalid,
    "no depth on the person": no_depth_on_person,
    "occlusion": occlusion,
    "leave and return": leave_and_return,
    "robot clock jump": clock_jump,
    "kill separation_monitor": kill_monitor,
}
