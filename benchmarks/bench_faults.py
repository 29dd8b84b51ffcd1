# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Faults injected into the live graph, each once (or ``--repeat N`` times), and what the graph did.

    python benchmarks/bench_faults.py [--repeat 3] [--config shipped|test] [--only "kill robot_twin" ...]

The four nodes run as processes over DDS (localhost, a domain of their own); this process is the camera
driver (rendered views of a person near and far from the UR5e), the joint-state publisher and a controller
(``ssm_testkit/faults.py``, the same code as ``test/test_faults_graph.py``). Per fault it prints the
timeout that must catch it (the monitor's configured parameters: ``--config shipped`` is
``config/separation_monitor.yaml``, the default; ``test`` the tests' relaxed timeouts), the time from the
injection to the first ``/ssm/protective_stop`` True (median / max over the repeats), whether the graph
recovered and how (the restart rule; a killed node is started again), whether every node process survived,
and the false SAFE messages (protective_stop False or speed_scale > 0 while a stop was due or an input could
not be trusted; must be 0). Times include this process's DDS hop and its scheduling on a shared machine.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time
from typing import Any

import repo_root  # noqa: F401  (the repository root on sys.path: ssm_testkit)
from results import add_results_arguments, write_requested

from rgbd_human_ssm.tools.graph_env import isolated_ros_env
from ssm_testkit import faults as F


def _fmt_s(values: list[float]) -> str:
    if not values:
        return "none"
    if len(values) == 1:
        return f"{values[0]:.2f}"
    return f"{statistics.median(values):.2f} / {max(values):.2f}"


def _row(name: str, results: list[dict[str, Any] | str], params: dict[str, Any]) -> list[str]:
    """One table row from a fault's runs: each a ``FaultResult`` as a dict (``dataclasses.asdict``, as the
    results file holds it) or the error text of a run that failed. ``params``: the monitor's parameters and
    ``controller_deadline_s``."""
    done = [r for r in results if isinstance(r, dict)]
    errors = [r for r in results if isinstance(r, str)]
    if not done:
        return [name, "", "error", "no", "?", errors[0][:80] if errors else "?"]
    r0 = done[0]
    caught = r0["covered_by"]
    if caught in params:
        caught = f"{caught} {float(params[caught]):g} s"
    elif caught == "controller's QoS deadline":
        caught = f"{caught} {float(params['controller_deadline_s']):g} s"
    stops = [r["time_to_stop_s"] for r in done if r["time_to_stop_s"] is not None]
    missing = len(done) - len(stops)
    tts = _fmt_s(stops) + (f" ({missing} without a stop)" if missing else "")
    if caught.startswith("stop held"):  # stopped before the fault: it must not release
        tts, caught = "(never released)", "stop held"
    ok = sum(r["recovered"] for r in done)
    clears = [r["detail"]["restart_clear_s"] for r in done if r["detail"].get("restart_clear_s") is not None]
    if ok == len(done):
        how = (
            f"yes, {params['restart_mode']}: clear {statistics.median(clears):.2f} s"
            if clears and params["restart_mode"] == "auto"
            else f"yes, {params['restart_mode']}"
        )
        if r0["fault"].startswith("kill"):
            how += ", the node started again"
    else:
        how = f"{ok} of {len(done)}"
    survived = "yes" if all(r["survived"] for r in done) and not errors else f"{sum(r['survived'] for r in done)}"
    false_safe = str(sum(r["false_safe"] for r in done))
    if errors:
        false_safe += f" ({len(errors)} runs failed: {errors[0][:60]})"
    return [r0["fault"], caught, tts, how, survived, false_safe]


HEAD = ["fault", "caught by (configured)", "time to stop, s (median / max)", "recovered", "nodes survived",
        "false SAFE"]  # fmt: skip


def _json_safe(x: Any) -> Any:
    """A FaultResult's detail as JSON: numpy scalars to floats, anything else unknown to its text."""
    if isinstance(x, dict):
        return {str(k): _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    if x is None or isinstance(x, (bool, int, float, str)):
        return x
    try:
        return float(x)
    except (TypeError, ValueError):
        return str(x)


def format_table(doc: dict[str, Any], provenance_line: str) -> str:
    """The README's fault table from ``results/faults.json`` (``--results faults``)."""
    res = doc["results"]
    params = {**res["params"], "controller_deadline_s": res["controller_deadline_s"]}
    runs: dict[str, list[dict[str, Any] | str]] = res["runs"]
    lines = ["| " + " | ".join(HEAD) + " |", "|" + "---|" * len(HEAD)]
    lines += ["| " + " | ".join(_row(n, v, params)) + " |" for n, v in runs.items()]
    n_runs = sum(len(v) for v in runs.values())
    n_ok = sum(1 for v in runs.values() for r in v if isinstance(r, dict) and r["survived"] and r["false_safe"] == 0)
    codes = res["exit_codes"]
    p = res["params"]
    lines += [
        "",
        f"{n_runs} faults injected, {n_ok} survived with no false SAFE; node exit codes at the end: "
        + ("all 0" if set(codes.values()) == {0} else ", ".join(f"{k} {v}" for k, v in codes.items()))
        + f". Measured {provenance_line}: the {res['config']} monitor configuration (`human_timeout` "
        f"{p['human_timeout']:g} s, `robot_timeout` {p['robot_timeout']:g} s, `restart_mode` {p['restart_mode']}, "
        f"`restart_clear_time` {p['restart_clear_time']:g} s), camera {res['camera']}, joint states at "
        f"{res['joint_rate_hz']:g} Hz, {res['repeat']} run(s) per fault, {res['total_s']:.0f} s in all "
        f"(`python benchmarks/bench_faults.py --repeat {res['repeat']} --results faults`).",
    ]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--config", choices=("shipped", "test"), default="shipped")
    ap.add_argument("--only", action="append", choices=sorted(F.ALL_FAULTS), help="run only this fault (repeatable)")
    ap.add_argument("--domain-id", type=int, default=None)
    add_results_arguments(ap)
    args = ap.parse_args()
    env = isolated_ros_env(args.domain_id)
    import rclpy
    from rclpy.context import Context

    ctx = Context()
    rclpy.init(context=ctx)
    names = args.only or list(F.ALL_FAULTS)
    results: dict[str, list[dict[str, Any] | str]] = {n: [] for n in names}
    t0 = time.monotonic()
    print(f"starting the graph (ROS_DOMAIN_ID={env['ROS_DOMAIN_ID']}, localhost only, {args.config} monitor config)")
    rig = F.FaultRig(ctx, monitor={} if args.config == "shipped" else None)
    print(f"  up and clear in {time.monotonic() - t0:.0f} s")
    try:
        for k in range(args.repeat):
            for name in names:
                t = time.monotonic()
                try:
                    r = F.ALL_FAULTS[name](rig)
                    results[name].append(_json_safe(dataclasses.asdict(r)))
                    tts = "none" if r.time_to_stop_s is None else f"{r.time_to_stop_s:.2f} s"
                    print(f"  [{k + 1}/{args.repeat}] {name}: stop after {tts}, recovered {r.recovered}, "
                          f"false SAFE {r.false_safe} ({time.monotonic() - t:.0f} s)", flush=True)  # fmt: skip
                except Exception as exc:  # one failed run is a row, not the end of the table
                    results[name].append(f"{type(exc).__name__}: {exc}")
                    print(f"  [{k + 1}/{args.repeat}] {name}: FAILED {exc}", flush=True)
    finally:
        codes = rig.close()
        rclpy.shutdown(context=ctx)
    # a node that did not exit 0 at the end: its last lines, printed and kept in the results (the evidence)
    tails = {n: rig.graph.lines.get(n, [])[-20:] for n, c in codes.items() if c != 0}
    for n, lines in tails.items():
        print(f"[{n}] exited {codes[n]}; its last lines:\n  " + "\n  ".join(lines))
    p = rig.params
    print()
    print(
        f"monitor: human_timeout {p['human_timeout']:g} s, robot_timeout {p['robot_timeout']:g} s, "
        f"restart_mode {p['restart_mode']}, restart_clear_time {p['restart_clear_time']:g} s, rate {p['rate']:g} Hz; "
        f"camera 424x240 at {F.FPS:g} FPS, joint states at {F.JOINT_RATE:g} Hz; {args.repeat} run(s) per fault"
    )
    rows = [_row(n, results[n], {**p, "controller_deadline_s": F.CONTROLLER_DEADLINE}) for n in names]
    print("| " + " | ".join(HEAD) + " |")
    print("|" + "---|" * len(HEAD))
    for row in rows:
        print("| " + " | ".join(row) + " |")
    n_runs = sum(len(v) for v in results.values())
    n_ok = sum(1 for v in results.values() for r in v if isinstance(r, dict) and r["survived"] and r["false_safe"] == 0)
    print(f"\n{n_runs} faults injected, {n_ok} survived with no false SAFE; node exit codes at the end: {codes}")
    print(f"total {time.monotonic() - t0:.0f} s")
    write_requested(
        args,
        "faults",
        {
            "config": args.config,
            "repeat": args.repeat,
            "params": _json_safe(dict(p)),
            "controller_deadline_s": F.CONTROLLER_DEADLINE,
            "camera": f"424x240 at {F.FPS:g} FPS",
            "joint_rate_hz": F.JOINT_RATE,
            "runs": results,
            "exit_codes": _json_safe(codes),
            "nonzero_exit_last_lines": tails,
            "total_s": time.monotonic() - t0,
        },
    )
    if n_ok < n_runs:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
