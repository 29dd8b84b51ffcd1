# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The one ``main()`` body every node's console script uses."""

from __future__ import annotations

import faulthandler
import signal
import sys
import threading
from collections.abc import Callable

import rclpy
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from .params import ParameterError


def parameter_type_error(exc: Exception) -> str:
    """One line for rclpy's refusal of a parameter override of the wrong type (``T_r:=fast``, or ``T_r:=1``
    where a double is declared: ROS reads ``1`` as an integer)."""
    text = str(exc).split(": ")[0] if "expecting type" in str(exc) else str(exc)
    if "of type 'INTEGER', expecting type 'DOUBLE'" in text:
        text += " (write a double with a decimal point, e.g. 1.0)"
    return text


#: Seconds the executor waits for work before it looks at a requested stop again: the longest SIGINT waits
#: on an idle node (Python runs a signal handler only when the main thread is back from rcl_wait).
STOP_POLL_S = 0.2


def run_node(factory: Callable[[], Node], name: str, args: list[str] | None = None) -> int:
    """Init rclpy, build the node, spin until SIGINT, SIGTERM or shutdown; exit code 1 with one line on bad
    parameters (a broken URDF, a missing file, an out-of-range value), 0 on a clean stop.

    The stop is serialized: SIGINT or SIGTERM only sets a flag, the callback that runs finishes, and then this
    thread destroys the node and shuts the context down. rclpy's own signal handler (not installed) shuts the
    context down from its own thread while a callback or ``rcl_wait`` uses it, which made a node's stop fail
    (measured: publish "context is invalid", exit 1) or crash (a clean-clone CI run saw robot_twin exit -11,
    SIGSEGV, on SIGINT; the race of ros2/rclpy#1352, ros-controls/ros2_controllers#1933). A second SIGINT
    while a callback hangs leaves at once (KeyboardInterrupt).

    SIGUSR1 prints every thread's Python stack to stderr (``faulthandler``) and the node goes on: the graph
    runner sends it to a node that does not exit after SIGINT, before it kills it, to show where it hangs. A
    fatal signal (SIGSEGV, SIGABRT) prints the stacks too, before the process dies."""
    faulthandler.enable(all_threads=True)
    if hasattr(signal, "SIGUSR1"):
        faulthandler.register(signal.SIGUSR1, all_threads=True)
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    _on_stop_signals(stop)
    node = None
    executor = SingleThreadedExecutor()
    try:
        node = factory()
        executor.add_node(node)
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=STOP_POLL_S)
    except ParameterError as exc:
        print(f"[{name}] error: {exc}", file=sys.stderr)
        return 1
    except (InvalidParameterTypeException, InvalidParameterValueException) as exc:  # rclpy's own, at declare
        print(f"[{name}] error: {parameter_type_error(exc)}", file=sys.stderr)
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as exc:
        # A context shut down under a callback (the node called rclpy.shutdown, or a second SIGINT left a
        # callback half way): its publish or take then fails (RCLError "context is invalid"). That is a
        # requested stop, not a fault; with the context still up it is a real error.
        if rclpy.ok():
            raise
        _stopped_in_callback(name, exc)
    finally:
        executor.shutdown(timeout_sec=0)
        if node is not None:
            try:
                node.destroy_node()
            except Exception as exc:  # the same, in the node's teardown after the context went down
                if rclpy.ok():
                    raise
                _stopped_in_callback(name, exc)
        rclpy.try_shutdown()
    return 0


def _on_stop_signals(stop: threading.Event) -> None:
    """SIGINT and SIGTERM set ``stop``; a second one while the first waits raises KeyboardInterrupt."""

    def request_stop(signum: int, frame: object) -> None:
        if stop.is_set():
            raise KeyboardInterrupt
        stop.set()

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, request_stop)


def _stopped_in_callback(name: str, exc: Exception) -> None:
    """One line for an exception that the requested stop caused (the context shut down under a callback)."""
    print(f"[{name}] stopped while a callback ran ({type(exc).__name__})", file=sys.stderr)
