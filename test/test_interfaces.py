# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The controller interfaces ssm_bridge speaks (interfaces/: control_msgs/msg/SpeedScalingFactor,
ur_msgs/srv/SetSpeedSliderFraction) match upstream on the wire: their RIHS01 type hashes, as installed and as
the middleware announces them, equal the hashes computed here from the upstream definitions (REP 2016: sha256
of the type description's JSON, default values left out), written out by hand below."""

from __future__ import annotations

import hashlib
import importlib
import json
from pathlib import Path

import pytest
import rclpy

from rgbd_human_ssm.ros.qos import LATCHED_QOS

from conftest import spin_until

# type_description_interfaces/msg/FieldType ids (REP 2016)
NESTED, UINT8, INT32, UINT32, INT64, DOUBLE, BOOLEAN = 1, 3, 6, 7, 8, 11, 15
ARRAY, BOUNDED_SEQUENCE = 48, 96

SLIDER = "ur_msgs/srv/SetSpeedSliderFraction"
#: the service's hash in upstream ur_msgs' own generated code (rosidl_generator_c's description.c)
UPSTREAM_SLIDER_HASH = "RIHS01_04ad37ccb229fa4bce24db36230f09f416a1a637d3b29602907f5675125d402a"


def _field(name: str, type_id: int, capacity: int = 0, nested: str = "") -> dict:
    return {
        "name": name,
        "type": {"type_id": type_id, "capacity": capacity, "string_capacity": 0, "nested_type_name": nested},
    }


def _type(name: str, fields: list[dict]) -> dict:
    return {"type_name": name, "fields": fields}


def rihs01(main: dict, referenced: list[dict]) -> str:
    """REP 2016's RIHS01 of a type description (without default values) and its referenced types."""
    doc = {"type_description": main, "referenced_type_descriptions": sorted(referenced, key=lambda t: t["type_name"])}
    return "RIHS01_" + hashlib.sha256(json.dumps(doc, separators=(", ", ": ")).encode()).hexdigest()


def expected_hashes() -> dict[str, str]:
    """From the upstream definitions: control_msgs 5.8.0 ``float64 factor``; ur_msgs ``float64
    speed_slider_fraction --- bool success``, with the service's implicit event type (service_msgs)."""
    scaling = _type("control_msgs/msg/SpeedScalingFactor", [_field("factor", DOUBLE)])
    req = _type(SLIDER + "_Request", [_field("speed_slider_fraction", DOUBLE)])
    res = _type(SLIDER + "_Response", [_field("success", BOOLEAN)])
    stamp = _type("builtin_interfaces/msg/Time", [_field("sec", INT32), _field("nanosec", UINT32)])
    info = _type(
        "service_msgs/msg/ServiceEventInfo",
        [
            _field("event_type", UINT8),
            _field("stamp", NESTED, nested="builtin_interfaces/msg/Time"),
            _field("client_gid", UINT8 + ARRAY, 16),
            _field("sequence_number", INT64),
        ],
    )
    event = _type(
        SLIDER + "_Event",
        [
            _field("info", NESTED, nested="service_msgs/msg/ServiceEventInfo"),
            _field("request", NESTED + BOUNDED_SEQUENCE, 1, SLIDER + "_Request"),
            _field("response", NESTED + BOUNDED_SEQUENCE, 1, SLIDER + "_Response"),
        ],
    )
    srv = _type(
        SLIDER,
        [
            _field("request_message", NESTED, nested=SLIDER + "_Request"),
            _field("response_message", NESTED, nested=SLIDER + "_Response"),
            _field("event_message", NESTED, nested=SLIDER + "_Event"),
        ],
    )
    return {
        "control_msgs/msg/SpeedScalingFactor": rihs01(scaling, []),
        SLIDER: rihs01(srv, [stamp, info, event, req, res]),
        SLIDER + "_Request": rihs01(req, []),
        SLIDER + "_Response": rihs01(res, []),
    }


def _installed(package: str, kind: str, name: str) -> dict[str, str]:
    """The installed type description's hashes (<prefix>/share/<package>/<kind>/<name>.json, the prefix the
    package's Python module is installed under: a venv, or /opt/ros/<distro>)."""
    module = importlib.import_module(package)
    prefix = Path(module.__file__).resolve().parents[4]  # <prefix>/lib/pythonX.Y/site-packages/<package>/__init__.py
    doc = json.loads((prefix / "share" / package / kind / f"{name}.json").read_text())
    return {h["type_name"]: h["hash_string"] for h in doc["type_hashes"]}


@pytest.mark.unit
def test_the_oracle_gives_upstreams_own_hash():
    assert expected_hashes()[SLIDER] == UPSTREAM_SLIDER_HASH


@pytest.mark.unit
def test_the_installed_types_have_the_upstream_hashes():
    exp = expected_hashes()
    scaling = _installed("control_msgs", "msg", "SpeedScalingFactor")
    assert scaling["control_msgs/msg/SpeedScalingFactor"] == exp["control_msgs/msg/SpeedScalingFactor"]
    slider = _installed("ur_msgs", "srv", "SetSpeedSliderFraction")
    for name in (SLIDER, SLIDER + "_Request", SLIDER + "_Response"):
        assert slider[name] == exp[name], name


@pytest.mark.node
def test_the_middleware_announces_the_upstream_hash(rclpy_context):
    from control_msgs.msg import SpeedScalingFactor

    node = rclpy.create_node("hash_probe", context=rclpy_context)
    try:
        node.create_publisher(SpeedScalingFactor, "/hash_probe/speed_scaling_input", LATCHED_QOS)
        ex = rclpy.executors.SingleThreadedExecutor(context=rclpy_context)
        ex.add_node(node)
        assert spin_until(ex, lambda: bool(node.get_publishers_info_by_topic("/hash_probe/speed_scaling_input")))
        info = node.get_publishers_info_by_topic("/hash_probe/speed_scaling_input")[0]
        assert info.topic_type == "control_msgs/msg/SpeedScalingFactor"
        assert str(info.topic_type_hash) == expected_hashes()["control_msgs/msg/SpeedScalingFactor"]
    finally:
        node.destroy_node()
