# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""``rgbd-ssm``: the package's command-line tools.

rgbd-ssm describe [URDF]       joints, limits and collision shapes (in the published order)
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

DEFAULT_URDF = "package://rgbd_human_ssm/urdf/ur5e.urdf"


def _describe(args: argparse.Namespace) -> int:
    from .core.robot_model import URDFError, load_robot_model

    try:
        m = load_robot_model(args.urdf, prefix=args.prefix, xacro_args=args.xacro_arg)
    except URDFError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(f"robot {m.name!r} from {m.source}; root link {m.root_link!r}")
    print(f"\nactuated joints ({len(m.actuated_joint_names)}), in /joint_states order of the twin:")
    for j in m.actuated_joints:
        lim = "continuous" if math.isinf(j.lower) else f"[{j.lower:+.4f}, {j.upper:+.4f}]"
        print(f"  {j.name:<28} {j.type:<10} {lim:<22} v_max {j.velocity:g}")
    for j in m.mimic_joints:
        assert j.mimic is not None
        print(f"  {j.name:<28} mimics {j.mimic.joint} x{j.mimic.multiplier:g} {j.mimic.offset:+g}")
    print(f"\ncollision shapes ({len(m.collision_shapes)}), index = position in /robot/collision_poses:")
    for s in m.collision_shapes:
        if s.kind == "box":
            dims = "size " + " ".join(f"{v:.4f}" for v in s.size)  # type: ignore[union-attr]
        elif s.kind == "mesh":
            dims = f"{len(s.faces)} triangles"  # type: ignore[arg-type]
        elif s.kind == "sphere":
            dims = f"r {s.radius:.4f}"
        else:
            dims = f"r {s.radius:.4f} length {s.length:.4f}"
        print(f"  {s.index:>3}  {s.link:<20} {s.name:<22} {s.kind:<9} {dims}")
    return 0


def _ros_env(args: argparse.Namespace) -> None:
    """Tools that join a user's graph keep discovery on this machine unless told otherwise."""
    import os

    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    if args.domain_id is not None:
        os.environ["ROS_DOMAIN_ID"] = str(args.domain_id)


def _play(args: argparse.Namespace) -> int:
    from .tools.bag_io import BagError
    from .tools.bag_play import play_bag

    _ros_env(args)
    try:
        stats = play_bag(
            args.bag,
            rate=args.rate,
            loop=args.loop,
            start_offset=args.start_offset,
            topics=args.topics or None,
            clock_hz=args.clock,
            delay=args.delay,
        )
    except BagError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 0
    total = sum(stats.published.values())
    print(
        f"published {total} messages on {len(stats.published)} topics in {stats.wall_s:.2f} s "
        f"(latest message {stats.max_lateness_s * 1e3:.1f} ms behind schedule)"
    )
    return 0


def _record(args: argparse.Namespace) -> int:
    from .tools.bag_io import BagError
    from .tools.bag_record import record

    _ros_env(args)
    try:
        counts = record(args.output, args.topics or None, args.duration, args.storage)
    except BagError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    for topic, n in sorted(counts.items()):
        print(f"  {topic:<48} {n:>8}")
    print(f"wrote {sum(counts.values())} messages to {args.output}")
    return 0


def _info(args: argparse.Namespace) -> int:
    from .tools.bag_io import BagError, bag_info, read_calibration

    try:
        info = bag_info(args.bag)
        calib = read_calibration(args.bag)
    except BagError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(f"{info.path}: {info.duration_s:.3f} s, {sum(info.counts.values())} messages")
    for topic in sorted(info.topics):
        print(f"  {topic:<48} {info.topics[topic]:<36} {info.counts[topic]:>8}")
    if calib is not None:
        print(
            f"calibration: camera {calib.camera_frame} at {list(calib.camera_position)} "
            f"{list(calib.camera_orientation)} in {calib.world_frame}"
        )
    return 0


class _SynthScenarios:
    """``simulation.synth.SCENARIOS`` as ``--scenario``'s choices, imported only when argparse checks or lists them
    (the synth module imports torch: every other command would pay seconds for it)."""

    def _names(self) -> tuple[str, ...]:
        from .simulation.synth import SCENARIOS

        return SCENARIOS

    def __iter__(self):  # type: ignore[no-untyped-def]
        return iter(self._names())

    def __len__(self) -> int:
        return len(self._names())

    def __contains__(self, name: object) -> bool:
        return name in self._names()


def _synth_people(value: str) -> tuple[int, ...]:
    """``--people 1,2``: distinct person indices >= 0 (which the scenario has is checked when it is built)."""
    try:
        keep = tuple(int(v) for v in value.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"comma-separated person indices, got {value!r}") from None
    if min(keep) < 0 or len(set(keep)) != len(keep):
        raise argparse.ArgumentTypeError(f"distinct person indices >= 0, got {value!r}")
    return keep


def _synth(args: argparse.Namespace) -> int:

    from .core.body_model import Phenotype
    from .simulation.synth import RESOLUTIONS, SynthConfig, camera_from_height_tilt, demo_config, generate
    from .tools.bag_io import BagError

    if args.preset == "demo":
        cfg = demo_config()
    else:
        try:
            pheno = Phenotype(
                height_m=args.person_height, build=args.build, gender=args.gender, age_years=args.age,
                muscle=args.muscle,
            )  # fmt: skip
        except ValueError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 1
        cfg = SynthConfig(
            scenario=args.scenario,
            duration=args.duration,
            fps=args.fps,
            camera=RESOLUTIONS[args.resolution],
            seed=args.seed,
            urdf=args.urdf,
            phenotype=pheno,
            gt_mesh_every=args.gt_mesh_every,
            storage=args.storage,
            compress=not args.no_compress,
            path_x=args.path_x,
            start=args.start,
            variation=args.variation,
            people=args.people,
        )
        if args.camera_height is not None:
            pos, tgt = camera_from_height_tilt(args.camera_height, args.tilt, args.camera_distance)
            cfg = SynthConfig(**{**cfg.__dict__, "camera_position": pos, "camera_target": tgt})
    from .tools.progress import ProgressBar

    progress = ProgressBar("synth")
    print(
        f"synth {cfg.scenario}: {cfg.duration:g} s at {cfg.fps:g} FPS, {cfg.camera.width}x{cfg.camera.height}, "
        f"seed {cfg.seed} -> {args.output}"
    )
    try:
        st = generate(cfg, args.output, progress)
    except (ValueError, BagError) as exc:
        progress.close()
        print(f"error: {exc}", file=sys.stderr)
        return 1
    import numpy as np

    print(
        f"wrote {st.frames} frames and {st.joint_states} joint states in {st.seconds:.1f} s "
        f"({st.seconds / max(st.frames, 1) * 1e3:.0f} ms a frame; render median {np.median(st.render_ms):.0f} ms); "
        f"bag {st.bag_bytes / 1e6:.1f} MB; closest approach {st.min_distance_m:.3f} m"
    )
    return 0


def _evaluate_mesh(args: argparse.Namespace) -> int:
    from .tools.bag_io import BagError
    from .tools.evaluate_mesh import evaluate_bag
    from .tools.mesh_report import format_summary, write_mesh_report
    from .tools.progress import ProgressBar

    progress = ProgressBar("evaluate-mesh")
    try:
        ev = evaluate_bag(args.bag, max_frames=args.max_frames, progress=progress)
    except BagError as exc:
        progress.close()
        print(f"error: {exc}", file=sys.stderr)
        return 1
    if ev.frames == 0:
        print(f"error: {args.bag}: no frame with colour, depth and ground-truth keypoints", file=sys.stderr)
        return 1
    metrics = write_mesh_report(ev, args.out)
    print(format_summary(metrics))
    print(
        f"report: {Path(args.out).resolve()} "
        "(metrics.json, pelvis_trajectory.png, right_hand_depth.png, joint_errors.png)"
    )
    return 0


def _evaluate(args: argparse.Namespace) -> int:
    import json

    from .core.robot_model import URDFError
    from .tools.bag_io import BagError
    from .tools.evaluate import RunConfig, run_bag
    from .tools.progress import ProgressBar
    from .tools.ssm_report import format_run_summary, write_report

    progress = ProgressBar("evaluate")

    try:
        layers = tuple(x.strip() for x in args.layers.split(",") if x.strip())
        cfg = RunConfig(
            max_frames=args.max_frames, urdf=args.urdf, layers=layers, background=args.background,
            calibration=args.calibration, robot_at=args.robot_at, perception_only=args.perception_only,
            scene_at=tuple(args.scene_at), max_people=args.max_people,
        )  # fmt: skip
        if args.set:
            cfg = _apply_settings(cfg, args.set)
        res = run_bag(args.bag, cfg, progress=progress)
        progress.close()
        metrics = write_report(res, args.out, res.urdf)  # (the run's robot: --urdf or the calibration's)
    except (BagError, URDFError, ValueError) as exc:
        progress.close()
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(format_run_summary(metrics))
    print(f"report: {(Path(args.out) / 'index.html').resolve()} (and metrics.json)")
    if args.compare:
        from .tools.ssm_report import compare_metrics

        other = json.loads(Path(args.compare).read_text())
        print(compare_metrics(metrics, other, ("this run", Path(args.compare).parent.name or "other")))
    return 0


#: The separation monitor's node parameters that ``--set monitor.<name>=v`` gives ``evaluate``.
MONITOR_SETTINGS = ("human_timeout", "robot_timeout", "distance_reuse_tolerance", "max_rate")


def _apply_settings(cfg, settings: list[str]):  # type: ignore[no-untyped-def]
    """``mesh.<field>=v`` / ``ssm.<field>=v`` / ``monitor.<name>=v`` overrides of a RunConfig (numbers,
    true/false, strings)."""
    from dataclasses import fields, replace

    mesh, ssm = cfg.mesh, cfg.ssm
    for item in settings:
        key, sep, raw = item.partition("=")
        group, _, name = key.partition(".")
        if sep and group == "monitor" and name in MONITOR_SETTINGS:  # RunConfig checks the range
            cfg = replace(cfg, **{name: float(raw)})
            continue
        target = {"mesh": mesh, "ssm": ssm}.get(group)
        if not sep or target is None or name not in {f.name for f in fields(target)}:
            raise ValueError(
                f"--set {item!r}: use mesh.<field>=value, ssm.<field>=value or monitor.<name>=value "
                f"({', '.join(MONITOR_SETTINGS)})"
            )
        cur = getattr(target, name)
        if isinstance(cur, bool):
            val: object = raw.lower() in ("1", "true", "yes")
        elif isinstance(cur, (int, float, str)):
            val = type(cur)(raw)
        else:
            val = raw
        if group == "mesh":
            mesh = replace(mesh, **{name: val})
        else:
            ssm = replace(ssm, **{name: val})
    return replace(cfg, mesh=mesh, ssm=ssm)


def _compare(args: argparse.Namespace) -> int:
    import json

    from .tools.ssm_report import compare_metrics

    a, b = (
        json.loads((Path(p) / "metrics.json" if Path(p).is_dir() else Path(p)).read_text()) for p in (args.a, args.b)
    )
    print(compare_metrics(a, b, (Path(args.a).name, Path(args.b).name)))
    return 0


def _demo(args: argparse.Namespace) -> int:
    from .core.robot_model import URDFError
    from .tools.bag_io import BagError
    from .tools.demo import run_demo

    if args.foxglove:
        from .nodes.foxglove_bridge_node import PIP_INSTALL, foxglove_available

        if not foxglove_available():
            print(f"error: --foxglove needs the Foxglove SDK: {PIP_INSTALL}", file=sys.stderr)
            return 1
        print(f"Foxglove: connect the app to ws://localhost:{args.foxglove_port} (layout: config/foxglove_layout.json)")
    try:
        code, _ = run_demo(
            args.bag, args.out, log=(lambda s: None) if args.quiet else print, rate=args.rate,
            foxglove_port=args.foxglove_port if args.foxglove else None,
        )  # fmt: skip
    except (BagError, URDFError, RuntimeError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return code


def _run(args: argparse.Namespace) -> int:
    import time

    from .tools.bag_io import BagError, read_calibration
    from .tools.graph_env import isolated_ros_env
    from .tools.graph_run import FOXGLOVE_BRIDGE, NODES, Graph, NodeSpec, bag_graph, foxglove_spec

    if args.foxglove_port is not None and not args.foxglove:
        print("error: --foxglove-port needs --foxglove", file=sys.stderr)
        return 2
    if args.foxglove:
        from .nodes.foxglove_bridge_node import PIP_INSTALL, foxglove_available

        if not foxglove_available():
            print(f"error: --foxglove needs the Foxglove SDK: {PIP_INSTALL}", file=sys.stderr)
            return 1
    if args.domain_id is not None or args.isolated:
        env = isolated_ros_env(args.domain_id)
        print(f"ROS_DOMAIN_ID={env['ROS_DOMAIN_ID']}, discovery on localhost only")
    if args.calibration_from:
        try:
            calib = read_calibration(args.calibration_from)
        except BagError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 1
        if calib is None:
            print(f"error: {args.calibration_from}: no calibration.yaml", file=sys.stderr)
            return 1
        bg = Path(args.calibration_from) / "background.npz"
        specs = bag_graph(calib, args.urdf or calib.robot_urdf, args.use_sim_time, str(bg) if bg.is_file() else "")
    else:
        specs = [NodeSpec(n) for n in NODES]
    specs = [s for s in specs if s.name not in args.without]
    if args.foxglove:  # a viewer beside the nodes: its exit is reported, the four nodes go on without it
        specs.append(foxglove_spec(args.foxglove_port))
        url = f"ws://localhost:{args.foxglove_port}" if args.foxglove_port else "the URL foxglove_bridge logs"
        print(f"Foxglove: connect the app to {url} (layout: config/foxglove_layout.json)")
    graph = Graph(specs, args.config_dir or None, args.use_sim_time)
    graph.start()
    t0 = time.monotonic()
    bridge_reported = False
    try:
        while not (set(graph.dead()) - {FOXGLOVE_BRIDGE}) and (
            args.duration is None or time.monotonic() - t0 < args.duration
        ):
            if not bridge_reported and FOXGLOVE_BRIDGE in graph.dead():
                bridge_reported = True
                print(f"{FOXGLOVE_BRIDGE} exited ({graph.dead()[FOXGLOVE_BRIDGE]}): no live view; the nodes go on")
            time.sleep(0.2)
    except KeyboardInterrupt:
        pass
    died = graph.dead()
    codes = graph.stop()
    for name, code in codes.items():
        print(f"{name}: exit {code}" + (" (died during the run)" if name in died else ""))
    return 1 if died or any(c != 0 for c in codes.values()) else 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="rgbd-ssm", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("describe", help="list a robot's joints and collision shapes")
    p.add_argument("urdf", nargs="?", default=DEFAULT_URDF, help="URDF/xacro path or package:// URI")
    p.add_argument("--prefix", default="", help="prefix for link and joint names")
    p.add_argument("--xacro-arg", action="append", default=[], metavar="NAME:=VALUE")
    p.set_defaults(func=_describe)
    p = sub.add_parser("play", help="publish a bag with its original timing")
    p.add_argument("bag")
    p.add_argument("--rate", type=float, default=1.0, help="speed factor")
    p.add_argument("--loop", action="store_true")
    p.add_argument("--start-offset", type=float, default=0.0, help="seconds into the bag")
    p.add_argument("--topics", nargs="*", default=[], help="only these topics")
    p.add_argument("--clock", type=float, default=100.0, help="/clock rate, Hz (0: none)")
    p.add_argument("--delay", type=float, default=0.5, help="seconds for discovery before the first message")
    p.add_argument("--domain-id", type=int, default=None)
    p.set_defaults(func=_play)
    p = sub.add_parser("record", help="subscribe and write a bag")
    p.add_argument("topics", nargs="*", help="topics (default: every topic seen)")
    p.add_argument("-o", "--output", required=True, help="bag directory to create")
    p.add_argument("--storage", choices=["mcap", "sqlite3"], default="mcap")
    p.add_argument("--duration", type=float, default=None, help="seconds (default: until Ctrl-C)")
    p.add_argument("--domain-id", type=int, default=None)
    p.set_defaults(func=_record)
    p = sub.add_parser("synth", help="render a synthetic RGB-D scenario with ground truth into a bag")
    p.add_argument("-o", "--output", required=True, help="bag directory to create")
    p.add_argument("--preset", choices=["demo"], default=None, help="the shipped demo bag's settings")
    p.add_argument(  # a metavar: argparse would list the choices (import the synth module) when adding it
        "--scenario", choices=_SynthScenarios(), default="walk_past", metavar="NAME", help="%(choices)s"
    )
    p.add_argument("--duration", type=float, default=None, help="s (default: the scenario's)")
    p.add_argument("--start", type=float, default=0.0, help="scene time of the first frame, s (skip into the scene)")
    p.add_argument("--variation", type=float, default=1.0, help="scale of the seed's motion variation (0: none)")
    p.add_argument(
        "--people",
        type=_synth_people,
        default=None,
        metavar="I,J",
        help="keep only these of the scene's people (0: person0; they keep their names and truth topics)",
    )
    p.add_argument("--fps", type=float, default=30.0)
    p.add_argument("--resolution", choices=["640x480", "424x240"], default="640x480")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--urdf", default=DEFAULT_URDF)
    p.add_argument("--path-x", type=float, default=1.4, help="walk_poses: x of the straight path, m")
    p.add_argument("--person-height", type=float, default=1.75, help="m")
    p.add_argument("--build", type=float, default=0.45, help="0 slim .. 1 heavy")
    p.add_argument("--gender", type=float, default=0.0, help="0 male .. 1 female")
    p.add_argument("--age", type=float, default=30.0, help="years (18-90)")
    p.add_argument("--muscle", type=float, default=0.5, help="0 .. 1 (with --build 1, 0 is a heavy, soft body)")
    p.add_argument("--camera-height", type=float, default=None, help="m (default: the scenario's camera)")
    p.add_argument("--tilt", type=float, default=20.0, help="deg down, with --camera-height")
    p.add_argument("--camera-distance", type=float, default=3.2, help="m from the robot, with --camera-height")
    p.add_argument("--gt-mesh-every", type=int, default=1, help="write the body mesh truth every N frames")
    p.add_argument("--storage", choices=["mcap", "sqlite3"], default="mcap")
    p.add_argument("--no-compress", action="store_true", help="no zstd message compression")
    p.set_defaults(func=_synth)
    p = sub.add_parser("evaluate-mesh", help="mesh recovery vs skeleton baseline on a bag with ground truth")
    p.add_argument("bag")
    p.add_argument("-o", "--out", default="mesh_report", help="folder for metrics.json and the figures")
    p.add_argument("--max-frames", type=int, default=None)
    p.set_defaults(func=_evaluate_mesh)
    p = sub.add_parser("evaluate", help="the whole pipeline offline on a bag, with the report")
    p.add_argument("bag")
    p.add_argument("-o", "--out", default="out/evaluate", help="report folder (index.html, metrics.json, figures)")
    p.add_argument("--urdf", default="", help="the robot (default: calibration.yaml's)")
    p.add_argument("--max-frames", type=int, default=None)
    p.add_argument(
        "--set",
        action="append",
        default=[],
        help="mesh.<field>=v, ssm.<field>=v or monitor.human_timeout=v (repeatable)",
    )
    p.add_argument("--compare", default="", help="another run's metrics.json, shown side by side")
    p.add_argument(
        "--layers",
        default="mesh,person_points,unknown_points",
        help="separation layers, comma-separated: mesh (always), person_points, unknown_points (needs a "
        "background; left out without one); default: all, as the live graph",
    )
    p.add_argument("--background", default="", help="background.npz of the empty cell (default: beside the bag)")
    p.add_argument(
        "--max-people",
        type=int,
        default=4,
        help="people detected per frame, each tracked and meshed (the mesh_recovery node's max_people; 1: "
        "mediapipe's single-person solution)",
    )
    p.add_argument(
        "--calibration",
        default="",
        metavar="FILE",
        help="camera and robot poses from FILE (calibration.yaml's schema, or a folder with one) instead of "
        "BAG/calibration.yaml; the bag folder is only read",
    )
    p.add_argument(
        "--scene-at",
        type=float,
        action="append",
        default=[],
        metavar="T",
        help="also show the frame at T s (from the first camera frame) in the report's 3D view and write it as "
        "a .glb scene (repeatable)",
    )
    camera_only = p.add_mutually_exclusive_group()
    camera_only.add_argument(
        "--robot-at",
        default="",
        metavar="JOINTS",
        help="a bag without /joint_states: the robot stands still at JOINTS for the whole bag: name=value,... "
        "for every joint, the values in the URDF's joint order (rad or m; --robot-at=-1.57,... when the first "
        "is negative), zeros, or mid (the middle of the limits)",
    )
    camera_only.add_argument(
        "--perception-only",
        action="store_true",
        help="no robot: mesh recovery and the accuracy figures, no SSM evaluated (e.g. a camera-only bag)",
    )
    p.set_defaults(func=_evaluate)
    p = sub.add_parser("compare", help="two evaluation runs side by side (report folders or metrics.json)")
    p.add_argument("a")
    p.add_argument("b")
    p.set_defaults(func=_compare)
    p = sub.add_parser("demo", help="the main job: the graph on a bag over DDS, recorded, then the report")
    p.add_argument("--bag", default=str(Path(__file__).resolve().parents[1] / "bags" / "demo_walk_past"))
    p.add_argument("-o", "--out", default="out/demo")
    p.add_argument("--quiet", action="store_true", help="do not forward the nodes' logs")
    p.add_argument(
        "--rate", type=float, default=1.0, help="playback speed (0.5 = half; for a machine slower than the bag)"
    )
    p.add_argument("--foxglove", action="store_true", help="also serve the replay to the Foxglove app (a viewer)")
    p.add_argument("--foxglove-port", type=int, default=8765, help="its WebSocket port (default 8765)")
    p.set_defaults(func=_demo)
    p = sub.add_parser("run", help="start the four nodes as processes (the pip-world ssm.launch.py)")
    p.add_argument("--config-dir", default="", help="folder of <node>.yaml parameter files (default: config/)")
    p.add_argument("--use-sim-time", action="store_true", help="run every node on /clock (a replayed bag)")
    p.add_argument("--calibration-from", default="", help="a bag folder whose calibration.yaml sets the poses")
    p.add_argument("--urdf", default="", help="with --calibration-from: the robot (default: the calibration's)")
    p.add_argument("--without", action="append", default=[], help="do not start this node (repeatable)")
    p.add_argument("--duration", type=float, default=None, help="stop after this many s (default: Ctrl-C)")
    p.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID (implies --isolated)")
    p.add_argument("--isolated", action="store_true", help="localhost discovery in a random domain")
    p.add_argument(
        "--foxglove", action="store_true", help="also serve the scene to the Foxglove app (pip install foxglove-sdk)"
    )
    p.add_argument("--foxglove-port", type=int, default=None, help="its WebSocket port (default 8765)")
    p.set_defaults(func=_run)
    p = sub.add_parser("info", help="describe a bag")
    p.add_argument("bag")
    p.set_defaults(func=_info)
    p = sub.add_parser("background", help="learn the empty cell's depth background from a bag (background.npz)")
    p.add_argument("bag")
    p.add_argument("--seconds", type=float, default=None, help="only the first S seconds of depth (default: all)")
    p.add_argument("--decimation", type=int, default=4, help="analysis grid step, px (the monitor's must match)")
    p.add_argument("-o", "--output", default=None, help="file to write (default: BAG/background.npz)")
    p.set_defaults(func=_background)
    p = sub.add_parser(
        "calibrate-floor", help="check the camera calibration against the floor in a bag's depth (height, tilt)"
    )
    p.add_argument("bag")
    p.add_argument(
        "--calibration", default="", metavar="PATH",
        help="the calibration to check (calibration.yaml's schema, or a folder with one; default: BAG's)",
    )  # fmt: skip
    p.add_argument("--write", default="", metavar="PATH", help="write the corrected calibration.yaml there")
    p.add_argument("--json", action="store_true", help="print the check as JSON")
    p.add_argument("--floor-height", type=float, default=0.0, help="world z of the floor, m (default 0)")
    p.add_argument("--decimation", type=int, default=4, help="analysis grid step, px")
    p.add_argument("--max-frames", type=int, default=300, help="depth frames used at most (evenly spread)")
    p.set_defaults(func=_calibrate_floor)
    p = sub.add_parser("scene", help="the 3D scene of a recorded run at a time, as .glb (any glTF viewer)")
    p.add_argument("bag", help="a recorded run: rgbd-ssm demo's <out>/outputs, or a bag of the graph's outputs")
    p.add_argument("--at", type=float, required=True, help="s from the first /human/mesh (the nearest mesh)")
    p.add_argument("-o", "--output", default="scene.glb", help="file to write (default: scene.glb)")
    p.set_defaults(func=_scene)
    return parser


def _scene(args: argparse.Namespace) -> int:
    from .core.robot_model import URDFError
    from .tools.bag_io import BagError
    from .tools.scene_export import scene_from_outputs, scene_glb

    try:
        scene, t = scene_from_outputs(args.bag, args.at)
        Path(args.output).write_bytes(scene_glb(scene))
    except (BagError, URDFError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    line = "no closest-point line" if scene.line is None else "with the closest-point line"
    who = "nobody in view" if scene.human_vertices is None else f"{len(scene.human_vertices)} mesh vertices"
    print(f"{args.output}: the scene at t = {t:.3f} s ({who}, {len(scene.robot)} robot shapes, {line})")
    return 0


def _background(args: argparse.Namespace) -> int:
    from .core.robot_model import URDFError
    from .tools.background import learn_from_bag
    from .tools.bag_io import BagError
    from .tools.progress import ProgressBar

    progress = ProgressBar("background", "depth frame")
    try:
        learn_from_bag(
            args.bag, args.seconds, args.decimation, args.output, report=lambda line: (progress.close(), print(line)),
            progress=progress,
        )  # fmt: skip
    except (BagError, URDFError, ValueError) as exc:
        progress.close()
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


def _calibrate_floor(args: argparse.Namespace) -> int:
    import json

    from .core.floor import FloorCheck, floor_report, floor_report_lines
    from .tools.bag_io import BagError
    from .tools.calibrate_floor import NoFloor, calibrate_floor, save
    from .tools.progress import ProgressBar

    progress = ProgressBar("calibrate-floor", "depth frame")
    try:
        fc = calibrate_floor(
            args.bag, args.calibration, check=FloorCheck(floor_height=args.floor_height),
            decimation=args.decimation, max_frames=args.max_frames, progress=None if args.json else progress,
        )  # fmt: skip
        progress.close()
        written = str(save(fc.proposed, args.write)) if args.write else None
    except NoFloor as exc:  # no depth, or no floor in it
        progress.close()
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (BagError, ValueError, OSError) as exc:
        progress.close()
        print(f"error: {exc}", file=sys.stderr)
        return 1
    if args.json:
        doc = {"bag": str(args.bag), "calibration": str(fc.calibration_path), "frames": fc.frames}
        print(json.dumps({**doc, **floor_report(fc.result), "written": written}, indent=1))
        return 0
    print(f"{args.bag}: floor fitted in the median depth of {fc.frames} frames; calibration {fc.calibration_path}")
    for line in floor_report_lines(fc.result):
        print(line)
    q = fc.proposed.camera_orientation
    print(f"  proposed camera orientation [{q[0]:.6f}, {q[1]:.6f}, {q[2]:.6f}, {q[3]:.6f}] (x, y, z, w)")
    if written:
        print(f"wrote the corrected calibration to {written}")
    return 0


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
