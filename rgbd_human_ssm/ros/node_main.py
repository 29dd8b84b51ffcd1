# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The one ``main()`` body every node's console script uses."""

from __future__ import annotations

import faulthandler
import os
import signal
import sys
import threading
from collections.abc import Callable
from typing import Any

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


def run_node(factory: Callable[[], Node], name: str, args: list[str] | None = None) -> int:
    """Init rclpy, build the node, spin until SIGINT, SIGTERM or shutdown; exit code 1 with one line on bad
    parameters (a broken URDF, a missing file, an out-of-range value), 0 on a clean stop.

    The stop is serialized (:class:`_StopSignals`): SIGINT or SIGTERM only asks for it, the callback that runs
    finishes, and then this thread destroys the node and shuts the context down. rclpy's own signal handler
    (not installed) shuts the context down from its own thread while a callback or ``rcl_wait`` uses it, which
    made a node's stop fail (measured: publish "context is invalid", exit 1) or crash (a clean-clone CI run saw
    robot_twin exit -11, SIGSEGV, on SIGINT; the race of ros2/rclpy#1352, ros-controls/ros2_controllers#1933).
    A second SIGINT while a callback hangs leaves at once (KeyboardInterrupt).

    SIGUSR1 prints every thread's Python stack to stderr (``faulthandler``) and the node goes on: the graph
    runner sends it to a node that does not exit after SIGINT, before it kills it, to show where it hangs. A
    fatal signal (SIGSEGV, SIGABRT) prints the stacks too, before the process dies."""
    faulthandler.enable(all_threads=True)
    if hasattr(signal, "SIGUSR1"):
        faulthandler.register(signal.SIGUSR1, all_threads=True)
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = _StopSignals()
    node = None
    executor = SingleThreadedExecutor()
    try:
        node = factory()
        executor.add_node(node)
        stop.wake_through(node)
        while not stop.requested.is_set() and rclpy.ok():
            executor.spin_once()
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
        stop.close()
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


class _StopSignals:
    """SIGINT and SIGTERM as a stop request that wakes the executor (call from the main thread).

    Python runs a signal handler only when the main thread is back from ``rcl_wait``, which may block for
    good on an idle node; so the interpreter's wakeup fd (written at the signal itself) is read by a thread
    that sets :attr:`requested` and triggers a guard condition of the node, which ends the wait. The Python
    handler raises KeyboardInterrupt on the second signal (a callback that hangs)."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.requested = threading.Event()
        self._guard: Any = None
        self._lock = threading.Lock()
        self._count = 0
        self._numbers = {int(s) for s in self.SIGNALS}  # the wakeup fd's bytes are the signal numbers
        self._r, self._w = os.pipe()
        os.set_blocking(self._w, False)
        self._old_fd = signal.set_wakeup_fd(self._w, warn_on_full_buffer=False)
        self._old = {sig: signal.signal(sig, self._handler) for sig in self.SIGNALS}
        self._thread = threading.Thread(target=self._read, name="stop-signals", daemon=True)
        self._thread.start()

    def _handler(self, signum: int, frame: object) -> None:
        self._count += 1
        self.requested.set()
        if self._count > 1:
            raise KeyboardInterrupt

    def _read(self) -> None:
        while True:
            try:
                data = os.read(self._r, 64)
            except OSError:
                return
            if not data:
                return  # the write end closed: run_node is done
            if self._numbers.intersection(data):
                self.requested.set()
                with self._lock:
                    if self._guard is not None:
                        self._guard.trigger()

    def wake_through(self, node: Node) -> None:
        """From now a stop request wakes ``node``'s executor (an empty guard-condition callback runs)."""
        with self._lock:
            self._guard = node.create_guard_condition(lambda: None)
        if self.requested.is_set():
            self._guard.trigger()

    def close(self) -> None:
        """The old handlers and wakeup fd back, the reader thread ended (before the node is destroyed)."""
        signal.set_wakeup_fd(self._old_fd)
        for sig, old in self._old.items():
            signal.signal(sig, old)
        os.close(self._w)
        self._thread.join(timeout=2.0)
        os.close(self._r)
        with self._lock:
            self._guard = None


def _stopped_in_callback(name: str, exc: Exception) -> None:
    """One line for an exception that the requested stop caused (the context shut down under a callback)."""
    print(f"[{name}] stopped while a callback ran ({type(exc).__name__})", file=sys.stderr)
