# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The one ``main()`` body every node's console script uses."""

from __future__ import annotations

import faulthandler
import signal
import sys
from collections.abc import Callable

import rclpy
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from .params import ParameterError


def parameter_type_error(exc: Exception) -> str:
    """One line for rclpy's refusal of a parameter override of the wrong type (``T_r:=fast``, or ``T_r:=1``
    where a double is declared: ROS reads ``1`` as an integer)."""
    text = str(exc).split(": ")[0] if "expecting type" in str(exc) else str(exc)
    if "of type 'INTEGER', expecting type 'DOUBLE'" in text:
        text += " (write a double with a decimal point, e.g. 1.0)"
    return text


def run_node(factory: Callable[[], Node], name: str, args: list[str] | None = None) -> int:
    """Init rclpy, build the node, spin until Ctrl-C or shutdown; exit code 1 with one line on bad
    parameters (a broken URDF, a missing file, an out-of-range value), 0 on a clean stop.

    SIGUSR1 prints every thread's Python stack to stderr (``faulthandler``) and the node goes on: the graph
    runner sends it to a node that does not exit after SIGINT, before it kills it, to show where it hangs."""
    if hasattr(signal, "SIGUSR1"):
        faulthandler.register(signal.SIGUSR1, all_threads=True)
    rclpy.init(args=args)
    node = None
    try:
        node = factory()
        rclpy.spin(node)
    except ParameterError as exc:
        print(f"[{name}] error: {exc}", file=sys.stderr)
        return 1
    except (InvalidParameterTypeException, InvalidParameterValueException) as exc:  # rclpy's own, at declare
        print(f"[{name}] error: {parameter_type_error(exc)}", file=sys.stderr)
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as exc:
        # SIGINT shuts the context down while a callback may be running: its publish or take then fails (e.g.
        # RCLError "context is invalid"). That is the requested stop, not a fault (measured: bench_faults.py
        # saw mesh_recovery and separation_monitor exit 1 this way, a CI run robot_twin); with the context
        # still up it is a real error.
        if rclpy.ok():
            raise
        _stopped_in_callback(name, exc)
    finally:
        if node is not None:
            try:
                node.destroy_node()
            except Exception as exc:  # the same race, in the node's teardown after the context went down
                if rclpy.ok():
                    raise
                _stopped_in_callback(name, exc)
        if rclpy.ok():
            rclpy.try_shutdown()
    return 0


def _stopped_in_callback(name: str, exc: Exception) -> None:
    """One line for an exception that the requested stop caused (the context shut down under a callback)."""
    print(f"[{name}] stopped while a callback ran ({type(exc).__name__})", file=sys.stderr)
