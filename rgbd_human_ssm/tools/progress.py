# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The progress bar of the offline passes (``evaluate``, the demo's offline evaluation, ``synth``)."""

from __future__ import annotations

from typing import Any

__all__ = ["ProgressBar"]


class ProgressBar:
    """A ``progress(done, total)`` callback that draws a tqdm bar on stderr. The bar appears at the first call
    (an error before it stays one line on stderr, with no bar) and closes at ``done >= total`` or
    :meth:`close` (call it before printing an error, so that the error starts its own line)."""

    def __init__(self, desc: str, unit: str = "frame") -> None:
        self.desc, self.unit = desc, unit
        self._bar: Any = None

    def __call__(self, done: int, total: int) -> None:
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(total=total, desc=self.desc, unit=self.unit, dynamic_ncols=True, mininterval=0.5)
        self._bar.total = total
        self._bar.update(done - self._bar.n)
        if done >= total:
            self.close()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None
