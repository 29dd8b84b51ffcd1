# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The package's URDF parser against yourdfpy 0.0.60: parse time, and what each makes of broken robots.

    python benchmarks/bench_urdf_parse.py [--iters 300]      (needs: pip install yourdfpy==0.0.60)

Why ``core/robot_model.py`` parses URDF itself (its module docstring gives the figures). For each shipped
robot: the time of ``load_robot_model`` (the package's parser, validation included), of yourdfpy's
``URDF.load(build_scene_graph=False, load_meshes=False)`` with and without its ``validate()``, of
pytorch-kinematics' own URDF reader (``pk.build_chain_from_urdf``, which the kinematics used to run on the
text a second time) and of ``kinematics.build_chain`` (the chain built from the parsed model), median and p95
in ms. Then a list of single edits that break the shipped UR5e (or use the one non-standard element,
``<capsule>``): what each parser does with it: ``refused`` (and whether the message names the joint or link),
``accepted``, or for yourdfpy ``invalid`` (accepted, ``validate()`` False) and ``crashed`` (an exception that
is not its ``URDFError``). Writes ``benchmarks/results/urdf_parse.json``.
"""

from __future__ import annotations

import argparse
import io
import logging
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytorch_kinematics as pk
from lxml import etree
from results import add_results_arguments, write_requested
from timing import measure

from rgbd_human_ssm.core.kinematics import build_chain
from rgbd_human_ssm.core.robot_model import URDFError, load_robot_model

REPO = Path(__file__).resolve().parents[1]
ROBOTS = {"UR5e": REPO / "urdf" / "ur5e.urdf", "Indy RP2": REPO / "urdf" / "indy_rp2.urdf"}


def _ms(samples_s: np.ndarray) -> dict[str, float]:
    return {
        "median_ms": round(float(np.median(samples_s)) * 1e3, 3),
        "p95_ms": round(float(np.percentile(samples_s, 95)) * 1e3, 3),
    }


def _edit(fn: Callable[[etree._Element], None]) -> Callable[[str], str]:
    """A text -> text edit that applies ``fn`` to the parsed robot element."""

    def apply(text: str) -> str:
        root = etree.fromstring(text.encode())
        fn(root)
        return etree.tostring(root, encoding="unicode")

    return apply


def _joint(root: etree._Element, name: str = "elbow_joint") -> etree._Element:
    return root.find(f"joint[@name='{name}']")


def _first_geometry(root: etree._Element) -> etree._Element:
    return root.find("link/collision/geometry")


def _set_geometry(xml: str) -> Callable[[str], str]:
    """The edit that makes ``xml`` the first collision's shape."""

    def fn(root: etree._Element) -> None:
        g = _first_geometry(root)
        g.remove(g[0])
        g.append(etree.fromstring(xml))

    return _edit(fn)


def _add(xml: str, to_joint: bool = False) -> Callable[[str], str]:
    """The edit that appends ``xml`` to the robot (or to the UR5e's elbow joint)."""
    return _edit(lambda r: (_joint(r) if to_joint else r).append(etree.fromstring(xml)))


def _set(tag: str, **attrs: str) -> Callable[[str], str]:
    """The edit that sets attributes of the elbow joint's ``<tag>``."""
    return _edit(lambda r: _joint(r).find(tag).attrib.update(attrs))


def _cut_after_elbow(text: str) -> str:
    end = text.index("</joint>", text.index('"elbow_joint"')) + len("</joint>")
    return text[:end]


LOOP = '<joint name="loop" type="fixed"><parent link="tool0"/><child link="base_link"/></joint>'

#: (what is wrong, the element a good message names, the edit of the UR5e's text)
EDITS: list[tuple[str, str, Callable[[str], str]]] = [
    ("truncated text (half the file)", "", lambda t: t[: len(t) // 2]),
    ("truncated after a </joint>", "", _cut_after_elbow),
    ("root element <model>", "", lambda t: t.replace("<robot ", "<model ").replace("</robot>", "</model>")),
    ("a link defined twice", "forearm_link", _add('<link name="forearm_link"/>')),
    ("joint parent is no link", "elbow_joint", _edit(lambda r: _joint(r).find("parent").set("link", "ghost"))),
    ("two root links", "wrist_3_link", _edit(lambda r: r.remove(_joint(r, "wrist_3_joint")))),
    ("a cycle", "", _add(LOOP)),
    ("revolute joint without <limit>", "elbow_joint", _edit(lambda r: _joint(r).remove(_joint(r).find("limit")))),
    ("floating joint", "elbow_joint", _edit(lambda r: _joint(r).set("type", "floating"))),
    ("<origin xyz> of 2 numbers", "elbow_joint", _set("origin", xyz="0 0")),
    ("<origin xyz> of 4 numbers", "elbow_joint", _set("origin", xyz="0 0 0.4 1")),
    ("<origin xyz> with nan", "elbow_joint", _set("origin", xyz="nan 0 0")),
    ("<axis> of zeros", "elbow_joint", _set("axis", xyz="0 0 0")),
    ("<limit> lower above upper", "elbow_joint", _set("limit", lower="1", upper="-1")),
    ("<mimic> of an unknown joint", "elbow_joint", _add('<mimic joint="ghost"/>', to_joint=True)),
    ("negative radius", "base_link", _set_geometry('<cylinder radius="-0.1" length="0.2"/>')),
    ("radius not a number", "base_link", _set_geometry('<cylinder radius="abc" length="0.2"/>')),
    (
        "<collision> without <geometry>",
        "base_link",
        _edit(lambda r: _first_geometry(r).getparent().remove(_first_geometry(r))),
    ),
    ("mesh file that does not exist", "base_link", _set_geometry('<mesh filename="meshes/nowhere.stl"/>')),
    ("<capsule> (valid here, not URDF)", "", _set_geometry('<capsule radius="0.1" length="0.2"/>')),
]


def _ours(text: str, element: str) -> dict[str, Any]:
    try:
        load_robot_model(robot_description=text)
    except URDFError as exc:
        return {"outcome": "refused", "names_element": bool(element) and repr(element) in str(exc), "message": str(exc)}
    return {"outcome": "accepted", "names_element": False, "message": ""}


def _yourdfpy(text: str, element: str) -> dict[str, Any]:
    import yourdfpy

    try:
        u = yourdfpy.URDF.load(io.BytesIO(text.encode()), build_scene_graph=False, load_meshes=False)
        valid = u.validate()
    except yourdfpy.URDFError as exc:
        return {"outcome": "refused", "names_element": bool(element) and element in str(exc), "message": str(exc)}
    except Exception as exc:  # what it raises on these inputs is the measurement
        msg = f"{type(exc).__name__}: {exc}"
        return {"outcome": "crashed", "names_element": bool(element) and element in msg, "message": msg}
    if not valid:
        msg = "; ".join(str(e) for e in u.errors)
        return {"outcome": "invalid", "names_element": bool(element) and element in msg, "message": msg}
    return {"outcome": "accepted", "names_element": False, "message": ""}


def bench_robot(text: str, iters: int) -> dict[str, dict[str, float]]:
    """Parse and chain-building times of one robot's URDF ``text``, ms."""
    import yourdfpy

    model = load_robot_model(robot_description=text)
    root = etree.fromstring(text.encode())  # what the kinematics gave pytorch-kinematics before: no geometry
    for link in root.findall("link"):
        for el in link.findall("visual") + link.findall("collision"):
            link.remove(el)
    kin_xml = etree.tostring(root, encoding="unicode")

    def yourdfpy_load() -> yourdfpy.URDF:
        return yourdfpy.URDF.load(io.BytesIO(text.encode()), build_scene_graph=False, load_meshes=False)

    cases: dict[str, Callable[[], object]] = {
        "load_robot_model (this package)": lambda: load_robot_model(robot_description=text),
        "yourdfpy URDF.load": yourdfpy_load,
        "yourdfpy URDF.load + validate()": lambda: yourdfpy_load().validate(),
        "pk.build_chain_from_urdf (the second parse, before)": lambda: pk.build_chain_from_urdf(kin_xml),
        "kinematics.build_chain (from the model, now)": lambda: build_chain(model),
    }
    return {label: _ms(measure(fn, iters, warmup=10)) for label, fn in cases.items()}


def _cell(r: dict[str, Any]) -> str:
    return r["outcome"] + (" (names it)" if r["names_element"] else "")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iters", type=int, default=300)
    add_results_arguments(ap)
    args = ap.parse_args(argv)
    import yourdfpy

    logging.getLogger("yourdfpy").setLevel(logging.CRITICAL)  # it logs the XML error it then recovers from
    print(f"parse time, ms (median / p95 of {args.iters})")
    timing = {}
    for robot, path in ROBOTS.items():
        timing[robot] = bench_robot(path.read_text(), args.iters)
        for label, t in timing[robot].items():
            print(f"  {robot:<9} {label:<52} {t['median_ms']:7.3f} / {t['p95_ms']:7.3f}")

    print("\nbroken UR5e: this package | yourdfpy (load + validate)")
    base = ROBOTS["UR5e"].read_text()
    edits = []
    for what, element, edit in EDITS:
        text = edit(base)
        row = {"edit": what, "element": element, "ours": _ours(text, element), "yourdfpy": _yourdfpy(text, element)}
        edits.append(row)
        print(f"  {what:<36} {_cell(row['ours']):<20} | {_cell(row['yourdfpy']):<20} {row['yourdfpy']['message'][:70]}")
    broken = [e for e in edits if not e["edit"].startswith("<capsule>")]
    counts = {}
    for who in ("ours", "yourdfpy"):
        refused = [e for e in broken if e[who]["outcome"] != "accepted"]
        counts[who] = {
            "of": len(broken),
            "refused": len(refused),
            "refused_naming_the_element": sum(e[who]["names_element"] for e in refused),
            "accepted": len(broken) - len(refused),
        }
    print(f"\n{counts}")
    results = {
        "yourdfpy": yourdfpy.__version__,
        "iters": args.iters,
        "timing": timing,
        "edits": edits,
        "counts": counts,
    }
    write_requested(args, "urdf_parse", results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
