# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""How often the pose network (BlazePose) finds the person in a bag with ground truth (was ``rgbd-ssm
detect-check``).

    python benchmarks/detection_check.py BAG [--min-visible 0.5] [--min-in-view 0.5]

BAG is a generated one (``rgbd-ssm synth``: it holds ``/ground_truth/separation`` and the keypoints). A frame
counts when the person is in view and at least half visible; the person is found when the 12 limb landmarks
lie near the true keypoints (``ssm_testkit/detection_check.py`` says how near).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import repo_root  # noqa: F401  (the repository root on sys.path: ssm_testkit)

from rgbd_human_ssm.tools.bag_io import BagError
from rgbd_human_ssm.tools.progress import ProgressBar
from ssm_testkit.detection_check import check_bag


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("bag")
    ap.add_argument("--min-visible", type=float, default=0.5, help="least visible fraction of the body counted")
    ap.add_argument("--min-in-view", type=float, default=0.5, help="least fraction of the body inside the image")
    args = ap.parse_args(argv)
    progress = ProgressBar("detect-check")
    try:
        rep = check_bag(args.bag, args.min_visible, args.min_in_view, progress)
    except BagError as exc:
        progress.close()
        print(f"error: {exc}", file=sys.stderr)
        return 1
    err = np.asarray(rep.errors_px) if rep.errors_px else np.array([np.nan])
    print(f"{args.bag}: {rep.frames} frames, {rep.eligible} with the person in view and at least half visible")
    print(f"  found in {rep.found} of them: {100 * rep.rate:.1f} %  (any detection in {rep.detected_any} frames)")
    print(
        f"  2D limb error median {np.median(err):.1f} px, p95 {np.percentile(err, 95):.1f} px; "
        f"BlazePose {np.median(rep.ms):.1f} ms a frame (median)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
