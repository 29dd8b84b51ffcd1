# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""``rgbd-ssm background BAG``: learn the empty cell's depth background from a bag.

The bag's depth frames (``/camera/aligned_depth_to_color/image_raw``, the first ``seconds`` or all) are
sampled on the analysis grid; at each depth stamp the robot is posed from the latest ``/joint_states`` (as
``rgbd-ssm evaluate`` poses it, :class:`RobotTwin` on calibration.yaml's robot and base) and its collision
geometry is rendered, so the cells where the robot was (dilated by ``mask_dilation`` grid cells, for the
joint-state lag) are left out of that frame: a moving robot does not become background. A cell measured more
than :data:`IN_FRONT_OF_ROBOT` in front of the rendered robot is kept: what stands between the robot and the
camera (the render does not know what hides the robot). The per-cell median
over the frames is the background (:meth:`BackgroundModel.learn`); cells never observed fall back to the
floor plane (world z = ``floor_height``) or stay unknown. The model is written as ``background.npz`` beside
the bag's ``calibration.yaml`` unless ``out`` is given.

Record the bag of the empty cell (a person passing briefly is removed by the median; one standing still
for most of it becomes background). Frames before the first joint state (robot pose unknown) are skipped.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..core.camera import CameraIntrinsics
from ..core.depth_scene import SOURCE_UNKNOWN, AnalysisGrid, BackgroundModel, RobotDepthRenderer
from ..core.joint_state import JointStateRejected
from ..core.robot_model import load_robot_model
from ..core.robot_twin import RobotTwin
from .bag_frames import decode_part
from .bag_io import BagError, BagSkip, bag_info, read_bag, read_calibration

DEPTH, INFO, JOINTS = "/camera/aligned_depth_to_color/image_raw", "/camera/color/camera_info", "/joint_states"
#: m: a cell measured this much in front of the robot's rendered collision geometry is not the robot but what
#: stands between it and the camera (a table edge from a low camera, a fixture): learned, not masked out. The
#: render does not know what hides the robot; masked in every frame, such a cell stayed unknown, and at run time
#: it was unknown occupancy in front of the robot (three_people's table face below the robot: a stop all along)
IN_FRONT_OF_ROBOT = 0.1


def learn_from_bag(
    bag: str | Path,
    seconds: float | None = None,
    decimation: int = 4,
    out: str | Path | None = None,
    *,
    urdf: str = "",
    floor_height: float = 0.0,
    mask_dilation: int = 1,
    report: Callable[[str], None] = print,
    progress: Callable[[int, int], None] | None = None,
) -> Path:
    """Learn the background of ``bag`` and save it; returns the file written (see the module docstring).

    Args:
        seconds: only the depth frames of the first ``seconds`` s (from the first depth frame); None = all.
        decimation: the analysis grid's px step (the monitor's ``SceneConfig.decimation`` must match).
        out: the ``.npz`` to write (default: ``<bag>/background.npz``).
        urdf: the robot (default: calibration.yaml's); a calibration without a robot learns unmasked.
        report: gets the summary lines (default: print).
        progress: ``progress(done, total)`` after each depth frame read.

    Raises:
        BagError: no calibration.yaml, no camera_info or depth frames, no joint states for a robot.
        URDFError: the robot cannot be loaded.
        ValueError: bad arguments.
    """
    if seconds is not None and not seconds > 0:
        raise ValueError(f"seconds must be > 0, got {seconds}")
    bag = Path(bag)
    calib = read_calibration(bag)
    if calib is None:
        raise BagError(f"{bag}: no calibration.yaml (the camera's pose in world is needed)")
    info = bag_info(bag)
    missing = [t for t in (DEPTH, INFO) if info.counts.get(t, 0) == 0]
    urdf = urdf or calib.robot_urdf
    if urdf and info.counts.get(JOINTS, 0) == 0:
        missing.append(JOINTS)
    if missing:
        raise BagError(f"{bag}: no messages on {', '.join(missing)}")
    from ..ros.conversions import stamp_to_ns

    skipped_parts: list[str] = []

    def on_skip(s: BagSkip) -> None:
        skipped_parts.append(str(s))
        print(f"warning: {s}", file=sys.stderr)

    # pass 1: camera and joint states
    cam: CameraIntrinsics | None = None
    joints: list[tuple[int, list[str], list[float]]] = []
    for m in read_bag(bag, [INFO, JOINTS] if urdf else [INFO], on_skip=on_skip):
        try:
            msg = m.decode()
            if m.topic == INFO:
                cam = cam or CameraIntrinsics.from_k(msg.width, msg.height, msg.k)
            else:
                joints.append((stamp_to_ns(msg.header.stamp), list(msg.name), list(msg.position)))
        except Exception as exc:  # an undecodable message is skipped (as rgbd-ssm evaluate does)
            print(f"warning: skipped a {m.topic} message: {type(exc).__name__}: {exc}", file=sys.stderr)
    if cam is None:
        raise BagError(f"{bag}: no valid {INFO} could be read")
    grid = AnalysisGrid(cam, decimation)
    T_wc = calib.T_world_camera
    twin = renderer = None
    if urdf:
        if not joints:
            raise BagError(f"{bag}: no {JOINTS} message could be read")
        joints.sort(key=lambda j: j[0])
        model = load_robot_model(urdf)
        twin = RobotTwin(model, calib.T_world_robot)
        renderer = RobotDepthRenderer(model.collision_shapes, cam, decimation)
    kernel = np.ones((2 * mask_dilation + 1,) * 2, np.uint8) if mask_dilation > 0 else None

    # pass 2: depth frames, each with the robot's mask at its stamp
    frames: list[np.ndarray] = []
    masks: list[np.ndarray | None] = []
    no_pose = bad = 0
    robot_cells = 0
    t0: int | None = None
    ji = 0
    state = None
    total = info.counts.get(DEPTH, 0)
    for k, m in enumerate(read_bag(bag, [DEPTH], on_skip=on_skip)):
        if progress is not None:
            progress(k + 1, total)
        try:
            msg = m.decode()
            st = stamp_to_ns(msg.header.stamp)
            depth = decode_part("depth", msg)
        except Exception as exc:  # an image that fails validation, or bad CDR (rclpy raises its own errors)
            bad += 1
            if bad == 1:
                print(f"warning: skipped a {DEPTH} message: {type(exc).__name__}: {exc}", file=sys.stderr)
            continue
        if np.shape(depth) != (cam.height, cam.width):
            bad += 1
            continue
        t0 = st if t0 is None else t0
        if seconds is not None and st - t0 > seconds * 1e9:
            break
        zg = grid.sample(np.asarray(depth)).astype(np.float32)
        mask = None
        if twin is not None and renderer is not None:
            while ji < len(joints) and joints[ji][0] <= st:
                try:
                    state = twin.update(joints[ji][1], joints[ji][2], joints[ji][0]) or state
                except JointStateRejected:
                    pass
                ji += 1
            if state is None:
                no_pose += 1
                continue
            rd = renderer.render(state.shape_poses, T_wc)[0]
            mask = np.isfinite(rd)
            if kernel is not None:
                import cv2

                mask = cv2.dilate(mask.view(np.uint8), kernel).view(bool)
            with np.errstate(invalid="ignore"):  # (no rendered robot there, the dilated ring: NaN, masked)
                mask &= ~(zg < rd - IN_FRONT_OF_ROBOT)
            robot_cells += int(mask.sum())
        frames.append(zg)
        masks.append(mask)
    if not frames:
        raise BagError(f"{bag}: no depth frame could be used ({no_pose} before the first joint state, {bad} bad)")
    model_bg = BackgroundModel.learn(frames, cam, T_wc, decimation, masks, floor_height=floor_height)
    path = model_bg.save(Path(out) if out is not None else bag / "background.npz")
    f = model_bg.fractions()
    report(
        f"background of {bag}: {len(frames)} depth frames"
        + (f" (first {seconds:g} s)" if seconds is not None else "")
        + f", grid {grid.w}x{grid.h} (decimation {decimation})"
    )
    if twin is not None:
        report(
            f"  robot masked out: {robot_cells / (len(frames) * grid.w * grid.h) * 100:.1f} % of the cells per frame "
            f"on average; {no_pose} frames skipped before the first joint state"
        )
    else:
        report("  no robot in calibration.yaml: nothing masked out")
    if bad or skipped_parts:
        report(f"  {bad} depth messages unusable, {len(skipped_parts)} corrupt part(s) of the bag skipped")
    report(
        f"  cells learned {f['learned'] * 100:.1f} %, floor plane {f['floor'] * 100:.1f} %, "
        f"unknown {f['unknown'] * 100:.1f} % (anything measured there is foreground)"
    )
    behind = robot_hidden_cells(model_bg, masks)
    if behind:
        report(
            f"  {behind} cells ({behind / (grid.w * grid.h) * 100:.1f} %) were behind the robot in every frame (its "
            "base, and wherever it stood all along): if its program moves it off them, what the camera sees there "
            "is unknown occupancy next to the robot (a stop); record the empty cell over the robot's whole program"
        )
    report(f"wrote {path}")
    return path


def robot_hidden_cells(model: BackgroundModel, masks: list[np.ndarray | None]) -> int:
    """The grid cells left unknown (never observed, not floor) that the robot's mask covered in every frame:
    the empty cell behind them was never seen."""
    if not masks or any(m is None for m in masks):
        return 0
    return int(np.count_nonzero(np.logical_and.reduce(masks) & (model.source == SOURCE_UNKNOWN)))
