# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""ROS 2 bag directories through ``rosbags`` (no rosbag2 needed), and the bag's ``calibration.yaml``.

Bags are standard rosbag2 directories (``metadata.yaml`` + mcap or sqlite3 storage, metadata version 9 as
Jazzy writes), so ``ros2 bag play``/``ros2 bag info`` read them on a full ROS install. Messages are stored
as CDR bytes made by rclpy's own serializer, so what is written is exactly what a ROS publisher sends.

``calibration.yaml`` (beside ``metadata.yaml``, optional)::

    world_frame: world                      # frame the poses below are in
    camera:
      frame_id: camera_color_optical_frame
      position: [x, y, z]                   # m, the camera optical frame's origin in world_frame
      orientation: [x, y, z, w]             # unit quaternion, optical frame -> world_frame (see below)
    robot:                                  # optional
      urdf: package://rgbd_human_ssm/urdf/ur5e.urdf
      base_position: [x, y, z]
      base_orientation: [x, y, z, w]

A quaternion whose norm is more than 1e-3 from 1 is refused with a BagError naming the key (a typo, not
rounding); one within that tolerance is normalised, with a warning when it is off by more than 1e-6
(:func:`calibration_from_dict`).
"""

from __future__ import annotations

import heapq
import importlib
import logging
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

from ..core.transforms import UNIT_QUATERNION_TOLERANCE, pose_to_matrix

__all__ = [
    "BagError",
    "BagSkip",
    "BagWriter",
    "Calibration",
    "calibration_from_dict",
    "message_class",
    "qos_from_profile",
    "qos_to_profile",
    "read_bag",
    "copy_bag",
    "read_calibration",
    "read_calibration_file",
    "write_calibration",
]


class BagError(RuntimeError):
    """A bag that cannot be read or written; the message names the path and the problem."""


def message_class(msgtype: str) -> type:
    """The rclpy message class of ``pkg/msg/Type``."""
    try:
        pkg, kind, name = msgtype.split("/")
        return getattr(importlib.import_module(f"{pkg}.{kind}"), name)
    except (ValueError, ImportError, AttributeError) as exc:
        raise BagError(f"unknown message type {msgtype!r}: {exc}") from exc


def msgtype_of(msg: object) -> str:
    """``pkg/msg/Type`` of an rclpy message instance."""
    mod = type(msg).__module__.split(".")  # e.g. sensor_msgs.msg._image
    return f"{mod[0]}/{mod[1]}/{type(msg).__name__}"


def qos_to_profile(qos: Any) -> Any:
    """rclpy QoSProfile -> rosbags Qos (what rosbag2 stores as offered_qos_profiles)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    hist = QosHistory.KEEP_ALL if qos.history == HistoryPolicy.KEEP_ALL else QosHistory.KEEP_LAST
    rel = QosReliability.BEST_EFFORT if qos.reliability == ReliabilityPolicy.BEST_EFFORT else QosReliability.RELIABLE
    dur = (
        QosDurability.TRANSIENT_LOCAL if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL else QosDurability.VOLATILE
    )
    inf = QosTime(sec=2147483647, nsec=4294967295)  # rosbag2's "infinite"
    return Qos(hist, int(qos.depth), rel, dur, inf, inf, QosLiveliness.AUTOMATIC, inf, False)


def qos_from_profile(profile: Any | None, default_depth: int = 10) -> Any:
    """rosbags Qos -> rclpy QoSProfile (reliable, volatile, keep last ``default_depth`` if none stored)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rosbags.interfaces import QosDurability, QosReliability

    if profile is None:
        return QoSProfile(depth=default_depth)
    rel = (
        ReliabilityPolicy.BEST_EFFORT
        if profile.reliability == QosReliability.BEST_EFFORT
        else ReliabilityPolicy.RELIABLE
    )
    dur = (
        DurabilityPolicy.TRANSIENT_LOCAL
        if profile.durability == QosDurability.TRANSIENT_LOCAL
        else DurabilityPolicy.VOLATILE
    )
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=max(int(profile.depth), default_depth), reliability=rel, durability=dur
    )


class BagWriter:
    """Write a rosbag2 directory. ``write`` takes an rclpy message or its CDR bytes.

    Args:
        path: the bag directory to create (must not exist).
        storage: ``mcap`` (Jazzy's default) or ``sqlite3``.
        compress: zstd-compress each message (rosbag2's message compression mode).
    """

    def __init__(self, path: str | Path, storage: str = "mcap", compress: bool = False) -> None:
        from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore

        self.path = Path(path)
        if self.path.exists():
            raise BagError(f"{self.path}: exists already")
        plugins = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
        if storage not in plugins:
            raise BagError(f"storage must be mcap or sqlite3, got {storage!r}")
        self._typestore = get_typestore(Stores.ROS2_JAZZY)
        self._writer = Writer(self.path, version=9, storage_plugin=plugins[storage])
        if compress:  # rosbag2's per-message zstd (ros2 bag play decompresses it with the zstd plugin)
            self._writer.set_compression(CompressionMode.MESSAGE, CompressionFormat.ZSTD)
        self._writer.open()
        self._connections: dict[str, Any] = {}
        self.counts: dict[str, int] = {}

    def add_topic(self, topic: str, msgtype: str, qos: Any | None = None) -> None:
        """Declare a topic (``msgtype`` like ``sensor_msgs/msg/Image``; ``qos`` an rclpy QoSProfile)."""
        if topic in self._connections:
            return
        profiles = [qos_to_profile(qos)] if qos is not None else []
        try:
            self._connections[topic] = self._writer.add_connection(
                topic, msgtype, typestore=self._typestore, offered_qos_profiles=profiles
            )
        except Exception as exc:  # rosbags raises its own errors for unknown types
            raise BagError(f"{self.path}: cannot add {topic} ({msgtype}): {exc}") from exc
        self.counts[topic] = 0

    def write(self, topic: str, t_ns: int, msg: object, qos: Any | None = None) -> None:
        """Append one message at bag time ``t_ns`` (ns). A message object declares its topic if needed."""
        if isinstance(msg, (bytes, bytearray, memoryview)):
            if topic not in self._connections:
                raise BagError(f"{topic}: add_topic() before writing raw bytes")
            data = bytes(msg)
        else:
            from rclpy.serialization import serialize_message

            self.add_topic(topic, msgtype_of(msg), qos)
            data = serialize_message(msg)
        self._writer.write(self._connections[topic], int(t_ns), data)
        self.counts[topic] += 1

    def close(self) -> None:
        self._writer.close()

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass(frozen=True)
class BagMessage:
    """One stored message: topic, type, bag time (ns) and CDR bytes."""

    topic: str
    msgtype: str
    t_ns: int
    data: bytes

    def decode(self) -> Any:
        from rclpy.serialization import deserialize_message

        return deserialize_message(self.data, message_class(self.msgtype))


@dataclass
class BagInfo:
    """What a bag holds: per topic its type, count and offered QoS (a rosbags Qos or None)."""

    path: Path
    start_ns: int
    end_ns: int
    topics: dict[str, str] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    qos: dict[str, Any] = field(default_factory=dict)

    @property
    def duration_s(self) -> float:
        return (self.end_ns - self.start_ns) * 1e-9


def bag_info(path: str | Path) -> BagInfo:
    """Read a bag's metadata (raises BagError for a missing or broken bag)."""
    from rosbags.rosbag2 import Reader

    path = Path(path)
    try:
        with Reader(path) as reader:
            info = BagInfo(path, reader.start_time, reader.end_time)
            for c in reader.connections:
                info.topics[c.topic] = c.msgtype
                info.counts[c.topic] = info.counts.get(c.topic, 0) + c.msgcount
                profiles = getattr(c.ext, "offered_qos_profiles", [])
                info.qos[c.topic] = profiles[0] if profiles else None
    except Exception as exc:
        raise BagError(f"{path}: cannot open the bag: {exc}") from exc
    return info


@dataclass(frozen=True)
class BagSkip:
    """A part of a bag that could not be read and was skipped.

    Attributes:
        path: the storage file.
        what: ``chunk k/n at byte b`` (an mcap chunk), ``message`` (one message that would not decompress)
            or ``rest of the file`` (a storage that failed mid-way: sqlite3, an unindexed mcap).
        t_start_ns, t_end_ns: the bag-time range it covered (0, 0 when unknown).
        counts: per wanted topic, the messages lost (empty when unknown).
        error: why.
    """

    path: Path
    what: str
    t_start_ns: int
    t_end_ns: int
    counts: dict[str, int]
    error: str

    def __str__(self) -> str:
        span = f", bag time {self.t_start_ns * 1e-9:.3f}-{self.t_end_ns * 1e-9:.3f} s" if self.t_end_ns else ""
        lost = (
            f": {sum(self.counts.values())} messages ({', '.join(f'{t} {c}' for t, c in sorted(self.counts.items()))})"
            if self.counts
            else ""
        )
        return f"{self.path.name}: skipped {self.what}{span}{lost}: {self.error}"


def _log_skip(skip: BagSkip) -> None:
    logging.getLogger("rgbd_human_ssm.bag").warning("%s", skip)


def _guarded(gen: Iterator[Any], on_error: Callable[[Exception], None]) -> Iterator[Any]:
    """``gen``'s items until it raises; the error goes to ``on_error`` instead of the consumer."""
    try:
        yield from gen
    except Exception as exc:  # a corrupt chunk raises anything: ReaderError, struct.error, zstd, lz4, ...
        on_error(exc)


def _storage_messages(
    reader: Any, conns: list[Any], start: int | None, stop: int | None, skip: Callable[[BagSkip], None]
) -> Iterator[tuple[Any, int, bytes]]:
    """``reader.messages`` with one corrupt mcap chunk (or message) skipped instead of ending the read.

    rosbags' own merge of the chunks stops at the first chunk that fails to decompress or parse; here each
    chunk is read on its own (rosbags' ``msgsrc``: a chunk is decompressed and parsed whole before any of its
    messages is yielded, so a bad chunk loses exactly its own messages) and the chunks are merged by time.
    Storages that are not indexed mcap files (sqlite3, unindexed mcap) are read by rosbags; an error there
    skips the rest of that file.
    """
    from rosbags.rosbag2.reader import DirectoryReader
    from rosbags.rosbag2.storage_mcap import McapReader, msgsrc

    directory = reader.storage
    if not isinstance(directory, DirectoryReader):  # a single storage file, not a bag directory
        yield from reader.messages(connections=conns, start=start, stop=stop)
        return
    per_message = directory.metadata.compression_mode == "message"
    for storage in directory.storages:
        # rosbags' DirectoryReader.messages: the storage's connections matching the requested ones
        connmap = {}
        for x in storage.connections:
            conn = next(
                (
                    y
                    for y in conns
                    if y.topic == x.topic
                    and y.msgtype == x.msgtype
                    and y.ext == x.ext
                    and (not x.digest or not y.digest or y.digest == x.digest)
                ),
                None,
            )
            if conn is not None:
                connmap[x.id] = conn
        if not connmap:
            continue
        storage_conns = [x for x in storage.connections if x.id in connmap]
        file = Path(getattr(storage, "path", directory.path))
        if isinstance(storage, McapReader) and storage.chunks:
            channel_map = {c.id: c for c in storage_conns}
            gens = []
            chunks = sorted(storage.chunks, key=lambda c: (c.message_start_time, c.chunk_start_offset))
            for k, ch in enumerate(chunks):
                if start is not None and ch.message_end_time + 1 <= start:
                    continue
                if stop is not None and ch.message_start_time >= stop:
                    continue
                if not any(ch.channel_count.get(cid, 0) for cid in channel_map):
                    continue
                counts = {connmap[cid].topic: ch.channel_count[cid] for cid in channel_map if ch.channel_count.get(cid)}

                where = BagSkip(
                    file,
                    f"chunk {k + 1}/{len(chunks)} at byte {ch.chunk_start_offset}",
                    ch.message_start_time,
                    ch.message_end_time,
                    counts,
                    "",
                )

                def on_error(exc: Exception, where: BagSkip = where) -> None:
                    skip(replace(where, error=f"{type(exc).__name__}: {exc}"))

                src = msgsrc(
                    ch,
                    channel_map,
                    ch.message_start_time if start is None else start,
                    ch.message_end_time + 1 if stop is None else stop,
                    storage.bio,
                )
                gens.append(_guarded(src, on_error))
            # the key keeps heapq from comparing connections (two chunks at one time and offset)
            merged = heapq.merge(*gens, key=lambda m: (m.timestamp, m.offset))
            items: Iterator[tuple[Any, int, bytes]] = (
                (m.connection, m.timestamp, m.data) for m in merged if m.offset and m.connection is not None
            )
        else:
            items = _guarded_rest(storage.messages(storage_conns, start, stop), file, skip, connmap)
        for sconn, t_ns, data in items:
            if per_message:
                try:
                    data = _zstd_decompress(data)
                except Exception as exc:
                    topic = connmap[sconn.id].topic
                    skip(BagSkip(file, "message", t_ns, t_ns, {topic: 1}, f"{type(exc).__name__}: {exc}"))
                    continue
            yield connmap[sconn.id], t_ns, data


def _guarded_rest(
    gen: Iterator[tuple[Any, int, bytes]], file: Path, skip: Callable[[BagSkip], None], connmap: dict[int, Any]
) -> Iterator[tuple[Any, int, bytes]]:
    last = 0
    try:
        for item in gen:
            last = item[1]
            yield item
    except Exception as exc:  # sqlite3 / unindexed mcap: the storage cannot go on past the fault
        skip(BagSkip(file, f"the rest of the file after bag time {last * 1e-9:.3f} s", 0, 0, {}, str(exc)))


def _zstd_decompress(data: bytes) -> bytes:
    try:
        from compression import zstd  # type: ignore[import-not-found]  # Python >= 3.14
    except ImportError:
        from backports import zstd  # type: ignore[import-not-found,no-redef]
    return zstd.decompress(data)


def read_bag(
    path: str | Path,
    topics: Iterable[str] | None = None,
    start_ns: int | None = None,
    stop_ns: int | None = None,
    on_skip: Callable[[BagSkip], None] | None = None,
) -> Iterator[BagMessage]:
    """Messages of a bag in time order, optionally only some topics and a time window (bag time, ns).

    Topics the bag does not have yield nothing. A corrupt part of the bag does not end the read: an mcap
    chunk that cannot be decompressed or parsed is skipped whole (its messages are lost, the others are
    read), and so is a message that will not decompress; each skip is passed to ``on_skip`` as a
    :class:`BagSkip` (default: a warning on the ``rgbd_human_ssm.bag`` logger). Messages are returned as
    stored: a chunk without a checksum may hold altered bytes, so decoding them can still fail.

    Raises:
        BagError: the bag cannot be opened, or something was skipped and no message could be read.
    """
    from rosbags.rosbag2 import Reader

    path = Path(path)
    wanted = set(topics) if topics is not None else None
    skips: list[BagSkip] = []

    def skip(s: BagSkip) -> None:
        skips.append(s)
        (on_skip or _log_skip)(s)

    try:
        reader = Reader(path)
        reader.open()
    except Exception as exc:
        raise BagError(f"{path}: cannot open the bag: {exc}") from exc
    n = 0
    try:
        conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
        if conns:  # (rosbags reads every topic for an empty list)
            for conn, t_ns, data in _storage_messages(reader, conns, start_ns, stop_ns, skip):
                n += 1
                yield BagMessage(conn.topic, conn.msgtype, t_ns, bytes(data))
    except Exception as exc:  # whatever else fails in the storage layer ends the read here, reported
        skip(BagSkip(path, "the rest of the bag", 0, 0, {}, f"{type(exc).__name__}: {exc}"))
    finally:
        reader.close()
    if skips and n == 0:
        raise BagError(f"{path}: no message could be read ({len(skips)} part(s) skipped; first: {skips[0]})")


def copy_bag(
    src: str | Path,
    dst: str | Path,
    exclude: Iterable[str] = (),
    storage: str = "mcap",
    compress: bool = True,
) -> dict[str, int]:
    """Copy the bag ``src`` into the new bag directory ``dst`` without the topics ``exclude`` (e.g. a camera-only
    copy of a recording: ``exclude=["/joint_states"]``). Messages keep their bag times (ns) and their bytes;
    topics keep their types and offered QoS. Only the bag itself is copied (not ``calibration.yaml`` or a
    ``background.npz`` beside it); ``src`` is only read. Returns the messages written per topic.

    Raises:
        BagError: ``src`` cannot be read, or ``dst`` exists.
    """
    info = bag_info(src)
    drop = set(exclude)
    with BagWriter(dst, storage, compress=compress) as w:
        for topic, msgtype in info.topics.items():
            if topic not in drop:
                profile = info.qos.get(topic)
                w.add_topic(topic, msgtype, qos_from_profile(profile) if profile is not None else None)
        for m in read_bag(src, [t for t in info.topics if t not in drop]):
            w.write(m.topic, m.t_ns, m.data)
        return dict(w.counts)


# ------------------------------------------------------------------------------------ calibration


@dataclass(frozen=True)
class Calibration:
    """A bag's calibration: the camera (and optionally the robot base) placed in ``world_frame``."""

    world_frame: str = "world"
    camera_frame: str = "camera_color_optical_frame"
    camera_position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    camera_orientation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    robot_urdf: str = ""
    robot_base_position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    robot_base_orientation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)

    @property
    def T_world_camera(self) -> NDArray[np.float64]:
        return pose_to_matrix(self.camera_position, self.camera_orientation, strict=True)

    @property
    def T_world_robot(self) -> NDArray[np.float64]:
        return pose_to_matrix(self.robot_base_position, self.robot_base_orientation, strict=True)


#: A calibration quaternion whose norm differs from 1 by more than this (but at most by
#: ``transforms.UNIT_QUATERNION_TOLERANCE``) is normalised with a warning; below it, silently (rounding).
QUATERNION_WARN_TOLERANCE = 1e-6


def _vec(data: dict, key: str, n: int, where: str, default: Sequence[float]) -> tuple[float, ...]:
    val = data.get(key, default)
    if isinstance(val, (str, bytes, dict)):
        raise BagError(f"{where}: {key} must be a list of {n} numbers, got {val!r}")
    try:
        out = tuple(float(v) for v in val)
    except (TypeError, ValueError, OverflowError) as exc:
        raise BagError(f"{where}: {key} must be {n} numbers, got {val!r}") from exc
    if len(out) != n or not all(np.isfinite(out)):
        raise BagError(f"{where}: {key} must be {n} finite numbers, got {val!r}")
    return out


def _quat(data: dict, key: str, where: str) -> tuple[float, float, float, float]:
    """A calibration quaternion: refused beyond the unit-norm tolerance, normalised within it."""
    q = np.array(_vec(data, key, 4, where, (0, 0, 0, 1)))
    with np.errstate(over="ignore"):
        norm = float(np.linalg.norm(q))
    if not abs(norm - 1.0) <= UNIT_QUATERNION_TOLERANCE:  # (also a norm that overflows)
        raise BagError(
            f"{where}: {key} {q.tolist()} is not of unit norm (norm {norm:.6g}; allowed "
            f"1 +- {UNIT_QUATERNION_TOLERANCE:g}): a typo, not rounding"
        )
    if abs(norm - 1.0) > QUATERNION_WARN_TOLERANCE:
        logging.getLogger("rgbd_human_ssm.bag").warning(
            "%s: %s %s has norm %.6g: normalised", where, key, q.tolist(), norm
        )
    return tuple(float(v) for v in q / norm)  # type: ignore[return-value]


def _frame(data: dict, key: str, where: str, default: str) -> str:
    val = data.get(key, default)
    if not isinstance(val, str) or not val.strip():
        raise BagError(f"{where}: {key} must be a non-empty string, got {val!r}")
    return val


def _section(data: dict, key: str, where: str) -> dict:
    val = data.get(key)
    if val is None:
        return {}
    if not isinstance(val, dict):
        raise BagError(f"{where}: {key} must be a mapping, got {val!r}")
    return val


def calibration_from_dict(data: Any, where: str = "calibration") -> Calibration:
    """A :class:`Calibration` from the parsed ``calibration.yaml`` (see the module docstring).

    Quaternions: one whose norm is further than ``transforms.UNIT_QUATERNION_TOLERANCE`` (1e-3) from 1 is
    refused (a typo, not rounding); within it, it is normalised (with a warning on the
    ``rgbd_human_ssm.bag`` logger when the norm is off by more than ``QUATERNION_WARN_TOLERANCE``, i.e. more
    than the rounding of the printed digits), so the stored quaternions are unit ones.

    Raises:
        BagError: naming the key and the problem (not a mapping, not numbers, not finite, wrong length, a
            non-unit quaternion, an empty frame name).
    """
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise BagError(f"{where}: expected a mapping, got {type(data).__name__}")
    cam = _section(data, "camera", where)
    robot = _section(data, "robot", where)
    urdf = robot.get("urdf", "")
    if not isinstance(urdf, str):
        raise BagError(f"{where} robot: urdf must be a string, got {urdf!r}")
    return Calibration(
        world_frame=_frame(data, "world_frame", where, "world"),
        camera_frame=_frame(cam, "frame_id", f"{where} camera", "camera_color_optical_frame"),
        camera_position=_vec(cam, "position", 3, f"{where} camera", (0, 0, 0)),  # type: ignore[arg-type]
        camera_orientation=_quat(cam, "orientation", f"{where} camera"),
        robot_urdf=urdf,
        robot_base_position=_vec(robot, "base_position", 3, f"{where} robot", (0, 0, 0)),  # type: ignore[arg-type]
        robot_base_orientation=_quat(robot, "base_orientation", f"{where} robot"),
    )


def read_calibration(bag_dir: str | Path) -> Calibration | None:
    """``<bag>/calibration.yaml`` (None if absent), as :func:`calibration_from_dict` reads it.

    Raises:
        BagError: unreadable or invalid YAML, or a bad key (named), e.g. a non-unit quaternion.
    """
    path = Path(bag_dir) / "calibration.yaml"
    if not path.is_file():
        return None
    return read_calibration_file(path)


def read_calibration_file(path: str | Path) -> Calibration:
    """A calibration file of the ``calibration.yaml`` schema anywhere (the module docstring), or a folder's
    ``calibration.yaml`` when ``path`` is a folder (a bag's, for instance). Only reads.

    Raises:
        BagError: no such file, unreadable or invalid YAML, or a bad key (named).
    """
    path = Path(path)
    if path.is_dir():
        path = path / "calibration.yaml"
    if not path.is_file():
        raise BagError(f"{path}: no such calibration file")
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise BagError(f"{path}: not valid YAML: {exc}") from exc
    return calibration_from_dict(data, str(path))


def write_calibration(bag_dir: str | Path, calib: Calibration) -> Path:
    """Write ``<bag>/calibration.yaml``."""
    path = Path(bag_dir) / "calibration.yaml"
    data = {
        "world_frame": calib.world_frame,
        "camera": {
            "frame_id": calib.camera_frame,
            "position": list(calib.camera_position),
            "orientation": list(calib.camera_orientation),
        },
    }
    if calib.robot_urdf:
        data["robot"] = {
            "urdf": calib.robot_urdf,
            "base_position": list(calib.robot_base_position),
            "base_orientation": list(calib.robot_base_orientation),
        }
    path.write_text(
        "# Camera (and robot base) in world_frame; see rgbd_human_ssm/tools/bag_io.py\n"
        + yaml.safe_dump(data, sort_keys=False)
    )
    return path
