"""A disk cache of the audit's verdicts for the claims a certificate rests on.

The audit is deterministic: its verdicts depend only on the source of the checkers
(``slidecert.proofs``), of the analysis they call (``slidecert.analysis``) and of the
vocabulary both use (``slidecert.vocabulary``: the paper's symbols, the verdicts), on the
norm of A3/A4, and on the claims asked for.  The cache key is a SHA-256 of exactly
those, so editing any checker invalidates it.  ``SLIDECERT_NO_CACHE=1`` turns it off;
``SLIDECERT_CACHE_DIR`` (default ``$XDG_CACHE_HOME/slidecert`` or ``~/.cache/slidecert``)
moves it.  A cache that cannot be read or written is ignored, never an error.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path

__all__ = ["cache_dir", "cached_verdicts"]


def cache_dir() -> Path:
    if os.environ.get("SLIDECERT_CACHE_DIR"):
        return Path(os.environ["SLIDECERT_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "slidecert"


def _source_digest() -> str:
    h = hashlib.sha256()
    for pkg in ("slidecert.proofs", "slidecert.analysis", "slidecert.vocabulary"):
        spec = importlib.util.find_spec(pkg)
        if spec is None or not spec.submodule_search_locations:
            continue
        for root in spec.submodule_search_locations:
            for path in sorted(Path(root).rglob("*.py")):  # subpackages too (analysis/lmi, ...)
                h.update(path.relative_to(root).as_posix().encode())
                h.update(path.read_bytes())
    return h.hexdigest()


def cached_verdicts(refs: Iterable[str], norm: int | str,
                    compute: Callable[[tuple[str, ...], int | str], dict[str, str]]
                    ) -> dict[str, str]:
    """``compute(refs, norm)`` (ref -> verdict value), memoised on disk by source digest."""
    key_refs = tuple(dict.fromkeys(refs))
    if os.environ.get("SLIDECERT_NO_CACHE"):
        computed = compute(key_refs, norm)
        return {r: computed[r] for r in key_refs}
    key = hashlib.sha256(json.dumps([_source_digest(), str(norm), key_refs]).encode()).hexdigest()
    path = cache_dir() / f"verdicts-{key[:32]}.json"
    try:
        data = json.loads(path.read_text())
        if isinstance(data, dict) and set(data) == set(key_refs):
            return {r: str(data[r]) for r in key_refs}
    except (OSError, ValueError):
        pass
    computed = compute(key_refs, norm)
    result = {r: computed[r] for r in key_refs}
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile("w", dir=path.parent, delete=False,
                                         suffix=".tmp") as fh:
            json.dump(result, fh)
        os.replace(fh.name, path)
    except OSError:
        pass
    return result
