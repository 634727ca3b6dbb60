"""The audit's verdicts for the claims a certificate rests on, memoised by :mod:`slidecert.cache`.

The audit is deterministic: its verdicts depend only on the source of the checkers
(``slidecert.proofs``), of the analysis they call (``slidecert.analysis``) and of the
vocabulary both use (``slidecert.vocabulary``: the paper's symbols, the verdicts), on the
norm of A3/A4, and on the claims asked for.  The entry's key holds exactly those (with the
versions every key of :mod:`slidecert.cache` holds), so editing any checker invalidates
it.  ``SLIDECERT_NO_CACHE=1`` (or ``--no-cache``) turns it off; ``SLIDECERT_CACHE_DIR``
(default: the user's cache directory) moves it.  A cache that cannot be read or written is
ignored, never an error.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

from slidecert import cache
from slidecert.cache import cache_dir

__all__ = ["AUDIT_CODE", "cache_dir", "cached_verdicts"]

AUDIT_CODE = ("slidecert.proofs", "slidecert.analysis", "slidecert.vocabulary", "slidecert.limits",
              "slidecert.cache")
"""The packages whose source decides the audit's verdicts."""


def _source_digest() -> str:
    return cache.source_digest(AUDIT_CODE)


def cached_verdicts(refs: Iterable[str], norm: int | str,
                    compute: Callable[[tuple[str, ...], int | str], dict[str, str]]
                    ) -> dict[str, str]:
    """``compute(refs, norm)`` (ref -> verdict value), memoised on disk by source digest."""
    key_refs = tuple(dict.fromkeys(refs))

    def computed() -> dict[str, str]:
        out = compute(key_refs, norm)
        return {r: str(out[r]) for r in key_refs}

    if not cache.enabled():
        return computed()
    key = cache.key("verdicts", code=_source_digest(),
                    options={"refs": key_refs, "norm": str(norm)})
    data = cache.load("verdicts", key, dict)
    if data is not None and list(data) == list(key_refs):
        return {r: str(data[r]) for r in key_refs}
    result = computed()
    cache.store("verdicts", key, result)
    return result
