# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Fuzz the message decoders and validators: the properties of ``test/test_decoders_property.py``, much longer.

The contracts and the strategies are ``ssm_testkit/decoder_properties.py``'s, which the property tests use too.

Two kinds of input, per decoder:

* ``hypothesis``: the property tests' strategies (arbitrary Image, CameraInfo, PointCloud2, JointState,
  PoseArray, poses, intrinsics and calibration dicts, calibration.yaml text, robot_description XML, byte-mutated
  mcap bags), many more examples;
* ``cdr``: valid messages serialised by rclpy, their bytes mutated at random (bytes overwritten, 4-byte
  lengths set to 0 / 2^31 / 2^32-1, truncated, extended, spliced), fed through
  ``rclpy.serialization.deserialize_message`` and then our decoder (what a subscriber gets from the wire).

Each input either gives a well-formed result (``accepted``), is refused with the decoder's documented error
(``rejected``), or -- cdr only -- is refused by rclpy's deserializer (``cdr-rejected``: rclpy's RMWError, a
RuntimeError); anything else is ``unexpected`` and makes the exit code 1.

    .venv/bin/python benchmarks/fuzz_decoders.py --seconds 150     # ~2.5 min, split over the decoders
    .venv/bin/python benchmarks/fuzz_decoders.py --examples 2000   # that many inputs per decoder and mode
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import os
import random
import shutil
import sys
import tempfile
import time
import traceback
from collections import Counter
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import repo_root  # noqa: F401  (the repository root on sys.path: ssm_testkit)
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st
from results import add_results_arguments, write_requested

from ssm_testkit import decoder_properties as P


@contextlib.contextmanager
def quiet_stderr() -> Iterator[None]:
    """Silence fd 2: rclpy's C deserializer prints a line for every malformed message."""
    sys.stderr.flush()
    saved = os.dup(2)
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 2)
    try:
        yield
    finally:
        sys.stderr.flush()
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


class Tally:
    def __init__(self) -> None:
        self.counts: Counter[str] = Counter()
        self.unexpected: list[str] = []
        self.cdr_errors: Counter[str] = Counter()

    def run(self, check: Callable[..., str], *args: Any) -> None:
        try:
            self.counts[check(*args)] += 1
        except Exception as exc:  # an assertion of the contract, or an undocumented error type
            self.counts["unexpected"] += 1
            if len(self.unexpected) < 5:
                self.unexpected.append(f"{type(exc).__name__}: {exc}\n  input: {_short(args)}\n{_tb(exc)}")


def _short(args: Any) -> str:
    text = repr(args)
    return text if len(text) < 400 else text[:400] + "..."


def _tb(exc: BaseException) -> str:
    return "".join(traceback.format_exception(exc)[-4:])


# ------------------------------------------------------------------------------------------------ hypothesis

TMP = Path(tempfile.mkdtemp(prefix="fuzz_decoders_"))
atexit.register(shutil.rmtree, TMP, ignore_errors=True)


def _cal_yaml(text: str) -> str:
    folder = Path(tempfile.mkdtemp(dir=TMP))
    return P.check_calibration_yaml(text, folder)


def _bag(data: st.DataObject) -> str:
    bag = Path(tempfile.mkdtemp(dir=TMP)) / "b"
    P.mutate_bag(data, bag, P.seed_bag(bag), edits=4, chunk=32)
    return P.check_bag(bag)


HYPOTHESIS: dict[str, tuple[Any, Callable[..., str]]] = {
    "decode_color_msg": (P.images(), P.check_color),
    "decode_depth_msg": (P.images(), P.check_depth),
    "camera_from_info": (P.camera_infos(), P.check_camera_info),
    "CameraIntrinsics.from_dict": (P.intrinsics_dicts(), P.check_intrinsics_dict),
    "cloud_fields": (
        st.tuples(P.clouds(), st.sampled_from([("x", "y", "z"), ("x", "y", "z", "part")])),
        lambda a: P.check_cloud(*a),
    ),
    "RobotTwin.update (JointState)": (P.joint_states(), P.check_joint_state),
    "transforms_from_pose_array": (P.pose_arrays(), P.check_pose_array),
    "pose_to_matrix (camera pose)": (
        st.tuples(st.lists(st.one_of(P.small_floats, P.floats), min_size=3, max_size=3), P.quaternions()),
        lambda a: P.check_pose(*a),
    ),
    "calibration_from_dict": (P.calib_dicts, P.check_calibration_dict),
    "read_calibration (yaml text)": (P.mutated_text(P.calibration_text(), 6), _cal_yaml),
    "load_robot_model (URDF text)": (P.mutated_text(P.UR5E_XML, 4), P.check_urdf),
    "read_bag (mutated mcap)": (st.data(), _bag),
}


def fuzz_hypothesis(name: str, seconds: float | None, examples: int | None) -> Tally:
    strategy, check = HYPOTHESIS[name]
    tally = Tally()
    batch = examples if examples is not None else 500
    deadline = time.monotonic() + (seconds or 0.0)
    while True:

        @settings(
            max_examples=batch,
            deadline=None,
            database=None,
            suppress_health_check=list(HealthCheck),
            phases=[Phase.generate],  # (shrinking would replay inputs into the counts)
        )
        @given(strategy)
        def prop(value: Any) -> None:
            tally.run(check, value)

        with quiet_stderr():
            prop()  # tally.run catches everything, so hypothesis never sees a failure
        if examples is not None or time.monotonic() >= deadline:
            return tally


# ------------------------------------------------------------------------------------------------ cdr


def _seeds() -> dict[str, tuple[Any, Callable[[Any], str]]]:
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import CameraInfo, JointState
    from std_msgs.msg import Header, String

    from rgbd_human_ssm.core.camera import CameraIntrinsics
    from rgbd_human_ssm.core.robot_twin import RobotTwin
    from rgbd_human_ssm.ros.conversions import camera_info_msg, color_msg, depth_msg, image_msg, point_cloud, pose_array

    rng = np.random.default_rng(0)
    hdr = Header(frame_id="camera_color_optical_frame")
    hdr.stamp.sec = 1_700_000_000
    rgb = rng.integers(0, 255, (4, 5, 3), dtype=np.uint8)
    padded = np.hstack([rgb.reshape(4, 15), np.zeros((4, 1), np.uint8)])
    depth = rng.uniform(0.3, 5.0, (4, 5)).astype(np.float32)
    twin = RobotTwin(P.UR5E)
    state = twin.update(P.NAMES, [0.1, -1.0, 1.2, 0.3, 0.2, 0.1], 1)
    assert state is not None
    pose = PoseStamped(header=hdr)
    pose.pose.position.x, pose.pose.orientation.x, pose.pose.orientation.w = 3.0, 0.6, 0.8
    cloud = point_cloud(rng.normal(size=(6, 3)), hdr, {"part": np.arange(6.0)})
    return {
        "decode_color_msg": (
            [
                image_msg(rgb, "rgb8", hdr, padded.tobytes(), 16),
                color_msg(rgb, hdr, "bgr8"),
                image_msg(rgb[:, :, 0], "mono8", hdr),
            ],
            P.check_color,
        ),
        "decode_depth_msg": ([depth_msg(depth, hdr, "16UC1"), depth_msg(depth, hdr, "32FC1")], P.check_depth),
        "camera_from_info": (
            [
                camera_info_msg(CameraIntrinsics(424, 240, 215.0, 215.0, 211.5, 119.5, "plumb_bob", (0.0,) * 5), hdr),
                CameraInfo(),  # all zero: an uncalibrated camera
            ],
            P.check_camera_info,
        ),
        "cloud_fields": ([cloud], lambda m: P.check_cloud(m, ("x", "y", "z", "part"))),
        "RobotTwin.update (JointState)": (
            [JointState(header=hdr, name=P.NAMES, position=[0.1] * 6, velocity=[0.0] * 6)],
            P.check_joint_state,
        ),
        "transforms_from_pose_array": ([pose_array(state.positions, state.quaternions, hdr)], P.check_pose_array),
        "pose_to_matrix (camera pose)": (
            [pose],
            lambda m: P.check_pose(
                [m.pose.position.x, m.pose.position.y, m.pose.position.z],
                [m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w],
            ),
        ),
        "load_robot_model (URDF text)": ([String(data=P.UR5E_XML)], lambda m: P.check_urdf(m.data)),
    }


SPECIAL = [b"\x00\x00\x00\x00", b"\xff\xff\xff\xff", b"\xff\xff\xff\x7f", b"\x00\x00\x00\x80", b"\x01\x00\x00\x00"]


def mutate(data: bytes, rnd: random.Random) -> bytes:
    b = bytearray(data)
    for _ in range(rnd.choice((1, 1, 2, 3, 6))):
        op = rnd.randrange(7)
        if op == 0 and b:  # one byte
            b[rnd.randrange(len(b))] = rnd.randrange(256)
        elif op == 1 and len(b) > 8:  # a 4-byte field (lengths, sizes, steps): a special value
            i = rnd.randrange(4, len(b) - 3) & ~3
            b[i : i + 4] = rnd.choice(SPECIAL)
        elif op == 2 and b:  # truncate
            del b[rnd.randrange(len(b)) :]
        elif op == 3:  # extend
            b += bytes(rnd.randrange(256) for _ in range(rnd.randint(1, 64)))
        elif op == 4 and len(b) > 2:  # delete a span
            i = rnd.randrange(len(b))
            del b[i : i + rnd.randint(1, 16)]
        elif op == 5:  # insert a span
            i = rnd.randrange(len(b) + 1)
            b[i:i] = bytes(rnd.randrange(256) for _ in range(rnd.randint(1, 16)))
        elif op == 6 and len(b) > 8:  # a burst of random bytes
            i = rnd.randrange(len(b))
            b[i : i + 8] = bytes(rnd.randrange(256) for _ in range(8))
    return bytes(b)


def fuzz_cdr(name: str, seeds: list[Any], check: Callable[[Any], str], seconds: float | None, examples: int | None,
             rnd: random.Random) -> Tally:  # fmt: skip
    from rclpy.serialization import deserialize_message, serialize_message

    raw = [(type(m), serialize_message(m)) for m in seeds]
    tally = Tally()
    deadline = time.monotonic() + (seconds or 0.0)
    n = 0
    with quiet_stderr():
        while (examples is not None and n < examples) or (examples is None and time.monotonic() < deadline):
            n += 1
            cls, data = rnd.choice(raw)
            try:
                msg = deserialize_message(mutate(data, rnd), cls)
            except RuntimeError as exc:  # rclpy's RMWError: the wire bytes are not a message of this type
                tally.counts["cdr-rejected"] += 1
                tally.cdr_errors[type(exc).__name__] += 1
                continue
            except Exception as exc:  # (e.g. a string that is not UTF-8): the deserializer's, not ours
                tally.counts["cdr-rejected"] += 1
                tally.cdr_errors[type(exc).__name__] += 1
                continue
            tally.run(check, msg)
    return tally


# ------------------------------------------------------------------------------------------------ main


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--seconds", type=float, help="total time budget, split over the decoders (default 150)")
    g.add_argument("--examples", type=int, help="inputs per decoder and mode")
    ap.add_argument("--mode", choices=("both", "hypothesis", "cdr"), default="both")
    ap.add_argument("--seed", type=int, default=None, help="seed of the cdr mutations (default: random)")
    add_results_arguments(ap)
    args = ap.parse_args(argv)
    seconds = args.seconds if args.seconds is not None else (None if args.examples else 150.0)
    seeds = _seeds() if args.mode in ("both", "cdr") else {}
    jobs = [("hypothesis", n) for n in HYPOTHESIS if args.mode in ("both", "hypothesis")]
    jobs += [("cdr", n) for n in seeds]
    share = seconds / len(jobs) if seconds is not None else None
    seed = args.seed if args.seed is not None else random.randrange(2**32)
    rnd = random.Random(seed)
    print(f"fuzz_decoders: {len(jobs)} runs, {f'{share:.1f} s each' if share else f'{args.examples} inputs each'}, "
          f"cdr seed {seed}", flush=True)  # fmt: skip
    head = (
        f"{'decoder':32s} {'mode':10s} {'tried':>8s} {'accepted':>9s} {'rejected':>9s} {'cdr-rej.':>9s} {'unexp.':>7s}"
    )
    print(head)
    print("-" * len(head))
    total_unexpected = 0
    t0 = time.monotonic()
    rows: list[dict[str, object]] = []
    for mode, name in jobs:
        if mode == "hypothesis":
            tally = fuzz_hypothesis(name, share, args.examples)
        else:
            msgs, check = seeds[name]
            tally = fuzz_cdr(name, msgs, check, share, args.examples, rnd)
        c = tally.counts
        tried = sum(c.values())
        total_unexpected += c["unexpected"]
        cdr = str(c["cdr-rejected"]) if mode == "cdr" else "-"
        rows.append({"decoder": name, "mode": mode, "tried": tried, **{k: int(v) for k, v in c.items()}})
        print(f"{name:32s} {mode:10s} {tried:8d} {c['accepted']:9d} {c['rejected']:9d} {cdr:>9s} {c['unexpected']:7d}",
              flush=True)  # fmt: skip
        for u in tally.unexpected:
            print("    UNEXPECTED " + u.replace("\n", "\n    "))
    print(f"{time.monotonic() - t0:.0f} s; unexpected exceptions: {total_unexpected}")
    write_requested(
        args,
        "fuzz_decoders",
        {"seconds": seconds, "examples": args.examples, "mode": args.mode, "cdr_seed": seed, "runs": rows,
         "wall_s": time.monotonic() - t0},
    )  # fmt: skip
    return 1 if total_unexpected else 0


if __name__ == "__main__":
    sys.exit(main())
