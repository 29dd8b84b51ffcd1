# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The evaluation report: the verdict by the strict rule, the stop causes and episodes, the 3D scenes (glTF
checked against analytic geometry, plotly's frame menu), and the whole report opened in headless Chromium
(no script errors, the verdict and the 3D view present)."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest

from rgbd_human_ssm.tools.report_figures import Series, cause_fractions, stop_cause, stop_episodes
from rgbd_human_ssm.tools.scene_export import Z_UP_TO_Y_UP, Scene, scene_glb, scenes_figure
from rgbd_human_ssm.tools.ssm_report import _all_figures_rows, verdict

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"


@pytest.mark.unit
@pytest.mark.parametrize(
    ("reason", "cause"),
    [
        ("no human data yet", "no data yet"),
        ("no robot state", "no data yet"),
        ("stopped, awaiting restart (no human data yet)", "restart latch"),
        ("stopped, awaiting restart (separation 0.342 m, S_p at standstill 0.312 m)", "restart latch"),
        ("contact: 0.000 m <= 0.000 m", "contact"),
        ("separation 0.485 m, S_p at standstill 0.541 m", "separation below S_p"),
        ("human data 0.612 s old (timeout 0.5 s)", "input fault"),
        ("robot state 1.048 s old (timeout 0.1 s)", "input fault"),
    ],
)
def test_stop_causes_from_the_monitors_reasons(reason, cause):
    assert stop_cause(reason) == cause


def _series(states, reasons, dt=0.1):
    n = len(states)
    z = np.zeros(n)
    return Series("x", np.arange(n) * dt, z, z, z, list(states), list(reasons))


@pytest.mark.unit
def test_stop_episodes_begin_with_their_cause_and_sum_the_time_held():
    lat = "stopped, awaiting restart (separation 0.3 m, S_p at standstill 0.4 m)"
    s = _series(
        ["STOP", "STOP", "STOP", "CLEAR", "CLEAR", "STOP", "STOP"],
        ["separation 0.3 m, S_p at standstill 0.4 m", lat, lat, "", "", "contact: 0.000 m <= 0.000 m", "contact"],
    )
    eps = stop_episodes(s)
    assert [(e["cause"], round(e["start_s"], 6), round(e["end_s"], 6)) for e in eps] == [
        ("separation below S_p", 0.0, 0.3),
        ("contact", 0.5, 0.6),
    ]
    assert eps[0]["held_s"] == pytest.approx({"separation below S_p": 0.1, "restart latch": 0.2})
    assert not eps[0]["ends_run"] and eps[1]["ends_run"]
    fr = cause_fractions(s)
    assert sum(fr.values()) == pytest.approx(1.0)
    assert fr["CLEAR"] == pytest.approx(0.2 / 0.6)


def _metrics(unsafe=0, between=0, truth=True):
    if not truth:
        return {"safety": {}, "state_fractions": {"STOP": 0.5}}
    event = {"t_s": 1.5, "scale": 0.8, "true_safe_scale": 0.2, "true_distance_m": 0.31, "est_distance_m": 0.9,
             "true_part": "hand_right", "true_link": "wrist_3_link", "layer": "mesh"}  # fmt: skip
    return {
        "safety": {
            "unsafe_evaluations": unsafe, "unsafe_between_frames": between, "evaluations_judged": 100,
            "unsafe_events": [event] * unsafe, "stop_fraction_frames": 0.5, "stop_fraction_truth_fed": 0.25,
            "stop_fraction_truth_fed_causal": 0.3, "stop_excess": {"restart_latch": 0.25},
            "closest_true_approach": {"t_s": 2.0, "true_distance_m": 0.2, "est_distance_m": 0.1,
                                      "true_part": "hand_left", "true_link": "forearm_link", "state": "STOP",
                                      "scale": 0.0, "true_safe_scale": 0.0},
        }
    }  # fmt: skip


@pytest.mark.unit
def test_the_verdict_counts_every_unsafe_evaluation_and_names_the_worst_moment():
    ok = verdict(_metrics())
    assert ok["status"] == "safe" and "kept safe" in ok["headline"]
    assert any("50 %" in line and "25 %" in line for line in ok["lines"])  # the stop fraction and its baseline
    assert any("hand_left to forearm_link" in line for line in ok["lines"])
    for m in (_metrics(unsafe=1), _metrics(between=1)):  # one evaluation is enough, frame or between frames
        v = verdict(m)
        assert v["status"] == "unsafe" and "NOT" in v["headline"]
    v = verdict(_metrics(unsafe=2))
    assert any("hand_right to wrist_3_link" in line and "0.80" in line for line in v["lines"])
    assert verdict(_metrics(truth=False))["status"] == "not judged"
    assert verdict({"mode": "perception_only"})["status"] == "not judged"


@pytest.mark.unit
def test_the_all_figures_table_gives_lengths_in_cm_and_never_prints_inf():
    rows = {r[0]: r[1:] for r in _all_figures_rows({"a_m": 0.25, "b_m": math.inf, "c_ms": 3.0, "d": math.nan})}
    assert rows["a"] == ["25", "cm"]
    assert rows["b"] == ["nobody in view", "cm"]
    assert rows["c_ms"] == ["3", "ms"]
    assert rows["d"] == ["n/a", ""]


def _box_scene(with_line=True):
    import trimesh

    box = trimesh.creation.box(extents=(0.2, 0.4, 0.6))
    box.apply_translation((1.0, 0.0, 0.3))  # a robot link standing on the floor at x = 1 m
    human_v = np.array([[0.0, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 1.7], [0.0, 0.5, 1.7]])
    human_f = np.array([[0, 1, 2], [1, 3, 2]])
    line = (np.array([0.0, 0.2, 0.8]), np.array([0.9, 0.2, 0.5])) if with_line else None
    return Scene("t = 1.00 s", human_v, human_f, [(np.asarray(box.vertices), np.asarray(box.faces))], {}, line)


@pytest.mark.unit
def test_the_glb_holds_the_human_the_robot_and_the_line_where_they_are(tmp_path):
    import trimesh

    path = tmp_path / "scene.glb"
    path.write_bytes(scene_glb(_box_scene()))
    loaded = trimesh.load(path)
    assert set(loaded.geometry) == {"human", "robot", "closest_points"}
    back = np.linalg.inv(Z_UP_TO_Y_UP)  # glTF is +Y up; back to the world's +Z up

    def world_bounds(name):
        g = loaded.geometry[name].copy()
        g.apply_transform(back @ loaded.graph.get(name)[0])
        return g.bounds

    np.testing.assert_allclose(world_bounds("robot"), [[0.9, -0.2, 0.0], [1.1, 0.2, 0.6]], atol=1e-6)
    np.testing.assert_allclose(world_bounds("human"), [[0.0, 0.0, 0.0], [0.0, 0.5, 1.7]], atol=1e-6)
    lo, hi = world_bounds("closest_points")  # a 5 mm cylinder from (0, 0.2, 0.8) to (0.9, 0.2, 0.5)
    assert lo[0] == pytest.approx(0.0, abs=0.01) and hi[0] == pytest.approx(0.9, abs=0.01)
    assert lo[2] == pytest.approx(0.5, abs=0.01) and hi[2] == pytest.approx(0.8, abs=0.01)
    # the world's up is glTF's +Y: the human's head (z = 1.7 m) is at y = 1.7 in the file
    assert loaded.bounds[1][1] == pytest.approx(1.7, abs=1e-6)


@pytest.mark.unit
def test_a_scene_with_nothing_in_it_is_refused():
    with pytest.raises(ValueError, match="nothing to export"):
        scene_glb(Scene("empty", None, None, [], {}, None))


@pytest.mark.unit
def test_the_3d_figure_shows_one_scene_at_a_time():
    a, b = _box_scene(), _box_scene(with_line=False)
    b.label = "t = 2.00 s"
    fig = scenes_figure([a, b])
    owner = [0, 0, 0, 1, 1]  # human, robot, line; human, robot
    assert [bool(t.visible) for t in fig.data] == [o == 0 for o in owner]
    buttons = fig.layout.updatemenus[0].buttons
    assert [bt.label for bt in buttons] == ["t = 1.00 s", "t = 2.00 s"]
    assert buttons[1].args[0]["visible"] == [o == 1 for o in owner]


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    """The report of a short generated run (a reach toward the robot, with ground truth)."""
    from rgbd_human_ssm.simulation.synth import D455_424x240, SynthConfig, generate, legacy_motion
    from rgbd_human_ssm.tools.bag_io import read_calibration
    from rgbd_human_ssm.tools.evaluate import RunConfig, run_bag
    from rgbd_human_ssm.tools.ssm_report import write_report

    root = tmp_path_factory.mktemp("report")
    bag = root / "reach"
    cfg = SynthConfig(
        scenario="reach", duration=3.0, fps=10, camera=D455_424x240, seed=4, motion=legacy_motion("reach")
    )
    generate(cfg, bag)
    res = run_bag(bag, RunConfig(scene_at=(1.05,)))  # a frame asked for: the first at or after 1.05 s
    out = root / "report"
    # an earlier report in the same folder: its scenes (named by their times) and older releases' figures
    out.mkdir()
    for stale in ("scene_9_t99.00.glb", "distance.png", "speed_scale.png"):
        (out / stale).write_bytes(b"old")
    m = write_report(res, out, read_calibration(bag).robot_urdf)
    return out, m


@pytest.mark.slow
@pytest.mark.unit
def test_a_report_replaces_the_earlier_one_in_its_folder(report_dir):
    out, _ = report_dir
    assert not any((out / f).exists() for f in ("scene_9_t99.00.glb", "distance.png", "speed_scale.png"))


@pytest.mark.slow
@pytest.mark.unit
def test_the_report_leads_with_the_verdict_and_shows_its_context(report_dir):
    out, m = report_dir
    text = (out / "index.html").read_text()
    assert text.index("id='verdict'") < text.index("<h2>Over time</h2>") < text.index("<h2>Context</h2>")
    assert m["verdict"]["status"] in ("safe", "unsafe")
    for needle in ("SSM Z_d", "SSM T_r", "SSM restart_mode", "commit", "date (UTC)", "rgbd_human_ssm version"):
        assert needle in text, needle
    assert " inf " not in text and "d = inf" not in text
    glbs = sorted(out.glob("scene_*.glb"))
    assert glbs and all(g.stat().st_size > 1000 for g in glbs)
    assert any(g.name.endswith("_t1.10.glb") for g in glbs), glbs  # 10 FPS: the frame at 1.1 s
    assert "asked for t = 1.05 s" in text
    for png in ("timeline.png", "views.png", "joint_errors.png"):
        assert (out / png).stat().st_size > 1000, png


@pytest.mark.graph
def test_the_report_renders_in_headless_chromium_without_script_errors(report_dir):
    from playwright.sync_api import sync_playwright

    assert shutil.which(CHROMIUM), f"{CHROMIUM} not found: `make setup` installs Debian's chromium"
    out, m = report_dir
    errors: list[str] = []
    with sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path=CHROMIUM,
            args=["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
                  "--disable-sync", "--no-first-run"],
        )  # fmt: skip
        try:
            page = browser.new_page()
            page.on("pageerror", lambda e: errors.append(f"page error: {e}"))
            page.on("console", lambda msg: errors.append(f"console: {msg.text}") if msg.type == "error" else None)
            page.on("requestfailed", lambda r: errors.append(f"request failed: {r.url}"))
            page.goto((out / "index.html").as_uri())
            page.wait_for_selector("#scene3d .main-svg", timeout=60_000)  # plotly drew the 3D view, offline
            verdict_el = page.locator("#verdict")
            assert verdict_el.get_attribute("data-status") == m["verdict"]["status"]
            assert m["verdict"]["headline"] in verdict_el.inner_text()
            assert page.locator("#scene3d .updatemenu-container").count() == 1  # the frame menu
            broken = page.evaluate("[...document.images].filter(i => !i.complete || i.naturalWidth === 0).length")
            assert broken == 0
        finally:
            browser.close()
    assert errors == []
