# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Sampling profiles of running node processes with py-spy, and their flame summaries.

``soak.py --profile S`` attaches ``py-spy record`` to every node process for ``S`` s while the load runs
(after the first window, so the start-up is not in it) and writes each node's collapsed stacks
(``<workdir>/profile/<node>.txt``, the input of any flame-graph tool) and a summary into the metrics: per node
the samples taken, and the functions with the largest share of the working samples, by their own time
(``self``: the innermost frame) and including what they call (``total``). The waits py-spy still samples
(:data:`IDLE_LEAVES`) are left out; the network's inference runs in mediapipe's native threads, which
py-spy does not see (its time is in mesh_recovery's own ``network_median_ms``).
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from collections import Counter
from pathlib import Path
from typing import Any

_FRAME = re.compile(r"^(?P<func>.*?) \((?P<file>[^()]*)\)$")
#: innermost frames that are waits, not work: py-spy (without --native) counts a thread blocked inside the
#: executor's wait set or a condition as running here (a node at 26 % CPU showed 77 % of its samples "on the
#: CPU", a third of them in the executor's wait), so their samples are left out of the shares
IDLE_LEAVES = (
    "executors:Executor._wait_for_ready_callbacks",
    "threading:Condition.wait",
    "threading:Event.wait",
    "threading:Thread.join",
    "threading:Thread._wait_for_tstate_lock",
)


#: frames every stack of a node passes through (the executor's loop, main): left out of the ``total`` list
WRAPPERS = re.compile(
    r"^(executors:|task:|__init__:spin|ros/node_main:|threading:Thread\.|thread:_worker)|:<module>$|:main$"
)


def py_spy() -> str | None:
    """The py-spy executable next to this interpreter, else on PATH (None: not installed)."""
    here = Path(sys.executable).parent / "py-spy"
    return str(here) if here.is_file() else shutil.which("py-spy")


def start(pid: int, out: Path, seconds: float, rate: int = 100) -> subprocess.Popen[bytes]:
    """Start ``py-spy record`` on ``pid`` for ``seconds`` s at ``rate`` samples/s, collapsed stacks to ``out``."""
    exe = py_spy()
    if exe is None:
        raise RuntimeError("py-spy is not installed (make setup installs it)")
    out.parent.mkdir(parents=True, exist_ok=True)
    cmd = [exe, "record", "--pid", str(pid), "--duration", str(max(1, round(seconds))), "--rate", str(rate),
           "--format", "raw", "--nolineno", "--nonblocking", "--output", str(out)]  # fmt: skip
    return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def _short(frame: str) -> str:
    """``func (path/to/module.py)`` -> ``module.func`` (the package's own files keep their folder)."""
    m = _FRAME.match(frame.strip())
    if not m:
        return frame.strip()
    f = m["file"].replace("\\", "/")
    if "rgbd_human_ssm/" in f:
        f = f[f.rindex("rgbd_human_ssm/") + len("rgbd_human_ssm/") :]
    elif "site-packages/" in f:
        f = f[f.rindex("site-packages/") + len("site-packages/") :]
    else:
        f = f.rsplit("/", 1)[-1]
    return f"{f.removesuffix('.py')}:{m['func']}"


def summarize(path: Path, top: int = 12) -> dict[str, Any]:
    """The flame summary of a collapsed-stack file: ``samples`` (working: those whose innermost frame is not
    one of :data:`IDLE_LEAVES`), ``idle_samples``, and the top functions' shares (0-1) of the working samples
    by ``self`` and by ``total`` (each stack counts a function once however often it recurs in it)."""
    own: Counter[str] = Counter()
    incl: Counter[str] = Counter()
    n = idle = 0
    if path.is_file():
        for line in path.read_text().splitlines():
            stack, _, count = line.rpartition(" ")
            if not stack or not count.isdigit():
                continue
            c = int(count)
            frames = [_short(f) for f in stack.split(";") if f.strip()]
            frames = [f for f in frames if not f.startswith("process ") and not f.startswith("thread ")]
            if not frames:
                continue
            if frames[-1] in IDLE_LEAVES:
                idle += c
                continue
            n += c
            own[frames[-1]] += c
            for f in set(frames):
                incl[f] += c
    return {
        "samples": n,
        "idle_samples": idle,
        "self": [[f, c / n] for f, c in own.most_common(top)] if n else [],
        "total": [[f, c / n] for f, c in incl.most_common() if not WRAPPERS.search(f)][:top] if n else [],
    }


def format_summary(profiles: dict[str, dict[str, Any]], top: int = 8) -> str:
    """Lines for a terminal: per node its top functions by self and by total share."""
    lines = []
    for name, s in profiles.items():
        if "error" in s:
            lines.append(f"  {name}: no profile ({s['error']})")
            continue
        lines.append(f"  {name} ({s['samples']} samples working, {s.get('idle_samples', 0)} waiting)")
        lines.append("    self:  " + "; ".join(f"{f} {100 * p:.0f} %" for f, p in s["self"][:top]))
        lines.append("    total: " + "; ".join(f"{f} {100 * p:.0f} %" for f, p in s["total"][:top]))
    return "\n".join(lines)
