# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The shipped SROS2 policy (config/sros2/policy.xml) against the nodes themselves: each node (ssm_bridge with
every adapter), built in-process with sim time on, publishes, subscribes and serves only what its enclave allows (else
the node would be denied at run time under ``ROS_SECURITY_STRATEGY=Enforce``), and the enclave allows
nothing the node never uses (least privilege)."""

from __future__ import annotations

from pathlib import Path

import pytest
from lxml import etree
from rclpy.parameter import Parameter

from conftest import REPO, URDF_DIR

POLICY = REPO / "config" / "sros2" / "policy.xml"
NODES = ("camera_ingest", "robot_twin", "mesh_recovery", "separation_monitor", "ssm_bridge")
#: the monitor's safety outputs: nobody else may publish them
SAFETY_OUTPUTS = {"/ssm/speed_scale", "/ssm/protective_stop", "/ssm/min_distance", "/ssm/status"}


def _expand(name: str, ns: str, node: str) -> str:
    if name.startswith("~/"):
        return f"{ns.rstrip('/')}/{node}/{name[2:]}"
    return name if name.startswith("/") else f"{ns.rstrip('/')}/{name}"


def _policy(path: Path) -> dict[str, dict[str, set[str]]]:
    """``{node: {"publish"|"subscribe"|"reply"|"request": fully qualified names}}`` per profile."""
    root = etree.parse(str(path)).getroot()
    assert root.tag == "policy" and root.get("version") == "0.2.0"
    out: dict[str, dict[str, set[str]]] = {}
    for enclave in root.iterfind("enclaves/enclave"):
        for prof in enclave.iterfind("profiles/profile"):
            ns, node = prof.get("ns"), prof.get("node")
            assert enclave.get("path") == f"/rgbd_human_ssm/{node}"
            rules = out.setdefault(node, {k: set() for k in ("publish", "subscribe", "reply", "request")})
            for group in prof:
                assert group.tag in ("topics", "services"), group.tag
                for kind, value in group.attrib.items():
                    assert value == "ALLOW", f"{node}: only ALLOW rules (the default is deny)"
                    rules[kind] |= {_expand(el.text.strip(), ns, node) for el in group}
    return out


def _make(name: str, ctx: object) -> object:
    sim = [Parameter("use_sim_time", value=True)]
    if name == "camera_ingest":
        from rgbd_human_ssm.nodes.camera_ingest_node import CameraIngestNode

        params = {"source": "topics", "input_depth_info_topic": "/input/depth/camera_info"}
        overrides = sim + [Parameter(k, value=v) for k, v in params.items()]
        return CameraIngestNode(context=ctx, parameter_overrides=overrides)
    if name == "robot_twin":
        from rgbd_human_ssm.nodes.robot_twin_node import RobotTwinNode

        urdf = Parameter("urdf_path", value=str(URDF_DIR / "ur5e.urdf"))
        return RobotTwinNode(context=ctx, parameter_overrides=[*sim, urdf])
    if name == "mesh_recovery":
        from rgbd_human_ssm.nodes.mesh_recovery_node import MeshRecoveryNode

        return MeshRecoveryNode(context=ctx, parameter_overrides=sim)
    if name == "ssm_bridge":
        from rgbd_human_ssm.nodes.ssm_bridge_node import SsmBridgeNode

        params = {
            "adapters": ["jtc", "ur_slider", "percent"],
            "reported_scaling_topic": "/speed_scaling_state_broadcaster/speed_scaling",
        }
        return SsmBridgeNode(context=ctx, parameter_overrides=sim + [Parameter(k, value=v) for k, v in params.items()])
    from rgbd_human_ssm.nodes.separation_monitor_node import SeparationMonitorNode

    return SeparationMonitorNode(context=ctx, parameter_overrides=sim)


def _used(node: object) -> dict[str, set[str]]:
    """What the ROS graph shows of the node (also rcl's own /rosout publisher, which rclpy does not list)."""
    name, ns = node.get_name(), node.get_namespace()  # type: ignore[attr-defined]
    g = node  # type: ignore[assignment]
    return {
        "publish": {t for t, _ in g.get_publisher_names_and_types_by_node(name, ns)},  # type: ignore[attr-defined]
        "subscribe": {t for t, _ in g.get_subscriber_names_and_types_by_node(name, ns)},  # type: ignore[attr-defined]
        "reply": {s for s, _ in g.get_service_names_and_types_by_node(name, ns)},  # type: ignore[attr-defined]
        "request": {s for s, _ in g.get_client_names_and_types_by_node(name, ns)},  # type: ignore[attr-defined]
    }


@pytest.fixture(scope="module")
def policy() -> dict[str, dict[str, set[str]]]:
    return _policy(POLICY)


@pytest.mark.unit
def test_policy_has_an_enclave_per_node_and_a_controller(policy):
    assert set(policy) == {*NODES, "controller"}
    ctl = policy["controller"]
    assert ctl["publish"] >= {"/rosout"} and ctl["request"] == {"/ssm/restart"}
    assert {"/ssm/speed_scale", "/ssm/protective_stop"} <= ctl["subscribe"]
    # nobody but the monitor may publish the safety outputs (the bridge publishes its own status under ssm/)
    assert SAFETY_OUTPUTS <= policy["separation_monitor"]["publish"]
    for name, rules in policy.items():
        if name != "separation_monitor":
            assert not rules["publish"] & SAFETY_OUTPUTS, name


@pytest.mark.node
@pytest.mark.parametrize("name", NODES)
def test_each_node_uses_exactly_what_its_enclave_allows(name, policy, rclpy_context):
    node = _make(name, rclpy_context)
    try:
        used = _used(node)
    finally:
        node.destroy_node()  # type: ignore[attr-defined]
    allowed = policy[name]
    for kind in used:
        denied = used[kind] - allowed[kind]
        assert not denied, f"{name} would be denied to {kind} {sorted(denied)}"
        unused = allowed[kind] - used[kind]
        assert not unused, f"{name}'s enclave allows {kind} {sorted(unused)}, which it never uses"
