"""A progress bar on stderr that costs nothing until it shows."""

from __future__ import annotations

import sys
import time


class LazyBar:
    """A tqdm bar on stderr of ``total`` units, shown once its work has taken ``delay_s`` seconds.

    tqdm's own ``delay`` hides a bar for its first seconds, but importing tqdm costs 0.06-0.08 s here (it reads its
    version from the installed metadata), a tenth of a short run's whole process: this bar imports it only when it
    is to be shown, so work done within the delay never pays for it. ``update``, ``set_postfix_str`` and ``close``
    as tqdm's.
    """

    def __init__(self, total: int | None, desc: str, unit: str, *, delay_s: float = 2.0):
        self.total, self.desc, self.unit, self.delay_s = total, desc, unit, delay_s
        self.n = 0
        self._start = time.monotonic()
        self._bar = None
        self._postfix = ""

    def update(self, n: int = 1) -> None:
        self.n += n
        if self._bar is not None:
            self._bar.update(n)
        elif time.monotonic() - self._start >= self.delay_s:
            from tqdm import tqdm

            self._bar = tqdm(total=self.total, initial=self.n, desc=self.desc, unit=self.unit, file=sys.stderr)
            if self._postfix:
                self._bar.set_postfix_str(self._postfix)

    def set_postfix_str(self, text: str) -> None:
        self._postfix = text
        if self._bar is not None:
            self._bar.set_postfix_str(text, refresh=False)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
