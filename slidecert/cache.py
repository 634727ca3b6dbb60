"""A content-addressed disk cache of the components' results (one store for all of them).

An entry is keyed by a SHA-256 of what determines the result:

- the *kind* of result (``"chain"``, ``"lmi"``, ``"simulation"``, ``"search"``, ``"audit"``,
  ``"verdicts"``) and the cache's :data:`FORMAT`;
- slidecert's version, Python's and the numerical dependencies' versions
  (:data:`DEPENDENCIES`: a new solver may answer differently);
- :func:`source_digest` of the packages that compute it (every ``.py`` file, so editing one
  source file of the computing code invalidates its entries, and only those);
- the spec's parsed values, :func:`spec_digest` (the :class:`~slidecert.spec.Spec`'s
  fields, exact rationals and all, not the file's bytes: a comment or the file's layout
  changes nothing, one coefficient changes the key);
- the options, as :func:`canonical` data.

Entries live in :func:`cache_dir`: ``SLIDECERT_CACHE_DIR``, else the user's cache directory
(``platformdirs.user_cache_dir("slidecert")``, e.g. ``~/.cache/slidecert`` on Linux).
``SLIDECERT_NO_CACHE=1`` or :func:`disabled` (the CLI's ``--no-cache``) turns the cache off.
The cache never changes a result and is never an error: an entry that cannot be read,
is corrupt, or was written by another user is ignored (and rewritten); a directory that
cannot be written is not written.

An entry is one file ``KIND-KEY.entry``: a JSON header line (format, kind, full key,
result type, size and SHA-256 of the payload) and the result pickled (protocol 5).  A
pickle is acceptable here because it is read back only under the user's own cache
directory, only from a regular file owned by the user and writable by nobody else, only
when its SHA-256 matches the header, and through an unpickler that resolves nothing but
slidecert's dataclasses and enums, :class:`~fractions.Fraction`, numpy's array and
scalar reconstruction and sympy's core expression classes (a crafted file cannot name
``os.system``); a result is stored only when it loads back under those rules.  Writes go
to a temporary file renamed into place (two writers of one key both leave a complete
entry, the last one wins); the total size is bounded by :func:`max_bytes`, the least
recently used entries evicted first.
"""

from __future__ import annotations

import contextvars
import dataclasses
import enum
import functools
import hashlib
import importlib.metadata
import importlib.util
import io
import json
import os
import pickle
import platform
import stat
import tempfile
import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager, suppress
from fractions import Fraction
from pathlib import Path, PurePath
from types import MappingProxyType
from typing import Any, TypeVar

from slidecert.errors import SpecError
from slidecert.version import __version__

__all__ = ["DEPENDENCIES", "FORMAT", "MAX_BYTES", "CacheInfo", "cache_dir", "canonical", "clear",
           "disabled", "enabled", "info", "key", "load", "max_bytes", "memo", "source_digest",
           "spec_digest", "store", "stored"]

FORMAT = 1
"""Version of the entry format (header and pickled payload); a new one misses every old key."""

MAX_BYTES = 512 * 2**20
"""Default bound of the cache's total size (``SLIDECERT_CACHE_MAX_BYTES`` overrides it)."""

DEPENDENCIES = ("numpy", "scipy", "sympy", "mpmath", "cvxpy", "clarabel", "python-flint",
                "numba", "z3-solver", "control")
"""Distributions whose versions are part of every key (they compute the results too)."""

SUFFIX = ".entry"
TEMP_PREFIX = ".tmp-"
STALE_TEMP_SECONDS = 3600.0
"""A temporary file this old is a writer that died; eviction removes it."""
LEGACY_GLOB = "verdicts-*.json"
"""The audit-verdict files of the cache before this one (removed by :func:`clear`)."""

_OFF: contextvars.ContextVar[bool] = contextvars.ContextVar("slidecert_cache_off", default=False)

T = TypeVar("T")


def cache_dir() -> Path:
    """Where the entries live: ``SLIDECERT_CACHE_DIR``, else the user's cache directory."""
    if os.environ.get("SLIDECERT_CACHE_DIR"):
        return Path(os.environ["SLIDECERT_CACHE_DIR"])
    import platformdirs

    return Path(platformdirs.user_cache_dir("slidecert", appauthor=False))


def max_bytes() -> int:
    """The bound of the cache's total size in bytes (``SLIDECERT_CACHE_MAX_BYTES``).

    Raises
    ------
    SpecError
        ``SLIDECERT_CACHE_MAX_BYTES`` is not an integer >= 0.
    """
    text = os.environ.get("SLIDECERT_CACHE_MAX_BYTES", "").strip()
    if not text:
        return MAX_BYTES
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise SpecError("SLIDECERT_CACHE_MAX_BYTES", f"SLIDECERT_CACHE_MAX_BYTES={text[:40]!r} "
                        "must be an integer number of bytes >= 0 (0: store nothing)")
    return value


def enabled() -> bool:
    """False under :func:`disabled` or with ``SLIDECERT_NO_CACHE`` set (non-empty)."""
    return not (_OFF.get() or os.environ.get("SLIDECERT_NO_CACHE"))


@contextmanager
def disabled() -> Iterator[None]:
    """Inside the block nothing is read from or written to the cache (``--no-cache``)."""
    token = _OFF.set(True)
    try:
        yield
    finally:
        _OFF.reset(token)


# -- keys ---------------------------------------------------------------------------------

def canonical(obj: Any) -> Any:
    """JSON data that determines ``obj``'s value exactly, each value tagged with its type.

    Dataclasses give their class and the fields that take part in equality
    (``compare=True``); Fractions and integers are exact (hexadecimal, so a 5,000-digit
    numerator is no problem); floats their ``repr``; sympy expressions their ``srepr``.

    Raises
    ------
    TypeError
        A value of another type (the caller then computes without the cache).
    """
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return ["D", f"{type(obj).__module__}.{type(obj).__qualname__}",
                [[f.name, canonical(getattr(obj, f.name))] for f in dataclasses.fields(obj)
                 if f.compare]]
    if isinstance(obj, enum.Enum):
        return ["E", f"{type(obj).__module__}.{type(obj).__qualname__}", canonical(obj.value)]
    if obj is None or isinstance(obj, bool | str):
        return obj
    if isinstance(obj, int):
        return ["i", format(obj, "x")]
    if isinstance(obj, Fraction):
        return ["q", format(obj.numerator, "x"), format(obj.denominator, "x")]
    if isinstance(obj, float):
        return ["f", repr(obj)]
    if isinstance(obj, complex):
        return ["c", repr(obj.real), repr(obj.imag)]
    if isinstance(obj, list | tuple):
        return ["t", [canonical(x) for x in obj]]
    if isinstance(obj, Mapping):
        items = [[canonical(k), canonical(v)] for k, v in obj.items()]
        return ["m", sorted(items, key=lambda kv: json.dumps(kv[0]))]
    if isinstance(obj, PurePath):
        return ["p", str(obj)]
    module = type(obj).__module__
    if module == "numpy" or module.startswith("numpy."):
        import numpy as np

        if isinstance(obj, np.ndarray):
            return ["a", obj.dtype.str, list(obj.shape), canonical(obj.tolist())]
        if isinstance(obj, np.generic):
            return canonical(obj.item())
    if module.startswith("sympy."):
        import sympy

        if isinstance(obj, sympy.Basic):
            return ["s", sympy.srepr(obj)]
    raise TypeError(f"no canonical form for {type(obj).__name__}")


def _digest(data: Any) -> str:
    return hashlib.sha256(json.dumps(data, separators=(",", ":")).encode()).hexdigest()


def spec_digest(spec: Any) -> str:
    """SHA-256 of a spec's parsed values: its fields except ``sha256`` (the file's bytes) and
    those left out of equality (``raw``, the TOML as read)."""
    fields = [[f.name, canonical(getattr(spec, f.name))] for f in dataclasses.fields(spec)
              if f.compare and f.name != "sha256"]
    return _digest(["D", type(spec).__qualname__, fields])


def _package_files(name: str) -> list[tuple[str, Path]]:
    """(relative name, path) of the ``.py`` files of package or module ``name``."""
    spec = importlib.util.find_spec(name)
    if spec is None:
        return []
    if spec.submodule_search_locations:
        return [(f"{name}/{p.relative_to(root).as_posix()}", p)
                for root in map(Path, spec.submodule_search_locations)
                for p in sorted(Path(root).rglob("*.py"))]  # subpackages too (analysis/lmi, ...)
    return [(name, Path(spec.origin))] if spec.origin else []


@functools.lru_cache(maxsize=64)
def source_digest(packages: tuple[str, ...]) -> str:
    """SHA-256 of the source of ``packages`` (each a package, all its subpackages, or a
    module): the code that computes a result.  Memoised for the process (the code that
    runs is the code imported)."""
    h = hashlib.sha256()
    for name in packages:
        for rel, path in _package_files(name):
            h.update(rel.encode() + b"\0")
            h.update(hashlib.sha256(path.read_bytes()).digest())
    return h.hexdigest()


@functools.lru_cache(maxsize=1)
def _environment() -> tuple[tuple[str, str], ...]:
    out = [("slidecert", __version__), ("python", platform.python_version())]
    for dist in DEPENDENCIES:
        try:
            out.append((dist, importlib.metadata.version(dist)))
        except importlib.metadata.PackageNotFoundError:
            out.append((dist, "-"))
    return tuple(out)


def key(kind: str, *, code: str, spec: Any = None, options: Mapping[str, Any] | None = None) -> str:
    """The key of a result of ``kind`` computed by code of digest ``code`` (see the module
    docstring); ``TypeError`` when an option has no :func:`canonical` form."""
    return _digest([FORMAT, kind, _environment(), code,
                    None if spec is None else spec_digest(spec),
                    canonical(dict(options or {}))])


# -- entries ------------------------------------------------------------------------------

def _mapping_proxy(data: dict[Any, Any]) -> MappingProxyType[Any, Any]:
    """Rebuild a read-only mapping (pickle cannot name ``mappingproxy`` itself)."""
    return MappingProxyType(data)


class _Pickler(pickle.Pickler):
    def reducer_override(self, obj: Any) -> Any:
        if type(obj) is MappingProxyType:
            return _mapping_proxy, (dict(obj),)
        return NotImplemented


_GLOBALS = {
    ("fractions", "Fraction"), ("builtins", "complex"), ("builtins", "set"),
    ("builtins", "frozenset"), ("builtins", "slice"), ("numpy", "dtype"), ("numpy", "ndarray"),
    ("numpy._core.numeric", "_frombuffer"), ("numpy.core.numeric", "_frombuffer"),
    ("numpy._core.multiarray", "_reconstruct"), ("numpy.core.multiarray", "_reconstruct"),
    ("numpy._core.multiarray", "scalar"), ("numpy.core.multiarray", "scalar"),
    ("slidecert.cache", "_mapping_proxy"),
}
"""Globals an entry may name, besides slidecert's dataclasses and enums and sympy's core
expression classes (:meth:`_Unpickler.find_class`)."""

_SYMPY_MODULES = ("sympy.core.numbers", "sympy.core.add", "sympy.core.mul", "sympy.core.power",
                  "sympy.core.symbol")


class _Unpickler(pickle.Unpickler):
    def find_class(self, module: str, name: str) -> Any:
        if (module, name) in _GLOBALS:
            return super().find_class(module, name)
        if module.startswith("slidecert.") and "." not in name:
            obj = super().find_class(module, name)
            if isinstance(obj, type) and (dataclasses.is_dataclass(obj) or issubclass(obj, enum.Enum)):
                return obj
        elif module in _SYMPY_MODULES and "." not in name:
            import sympy

            obj = super().find_class(module, name)
            if isinstance(obj, type) and issubclass(obj, sympy.Basic):
                return obj
        raise pickle.UnpicklingError(f"a cache entry may not name {module}.{name}")


def _loads(payload: bytes) -> Any:
    return _Unpickler(io.BytesIO(payload)).load()


def _entry_path(kind: str, k: str) -> Path:
    return cache_dir() / f"{kind}-{k[:40]}{SUFFIX}"


def _type_name(cls: type) -> str:
    return f"{cls.__module__}.{cls.__qualname__}"


def load(kind: str, k: str, expect: type[T]) -> T | None:
    """The entry of ``kind`` and key ``k`` if there is a valid one (an instance of
    ``expect``), else None; a hit marks the entry as recently used."""
    path = _entry_path(kind, k)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
    except OSError:
        return None
    try:
        with os.fdopen(fd, "rb") as fh:
            st = os.fstat(fh.fileno())
            if (not stat.S_ISREG(st.st_mode) or st.st_mode & 0o022
                    or (hasattr(os, "getuid") and st.st_uid != os.getuid())):
                return None  # not the user's own file: never unpickled
            if st.st_size > max_bytes():
                return None  # larger than any entry stored: not read into memory
            data = fh.read()
        line, _, payload = data.partition(b"\n")
        header = json.loads(line)
        if (not isinstance(header, dict) or header.get("format") != FORMAT
                or header.get("kind") != kind or header.get("key") != k
                or header.get("type") != _type_name(expect) or header.get("size") != len(payload)
                or header.get("sha256") != hashlib.sha256(payload).hexdigest()):
            return None
        value = _loads(payload)
    except Exception:  # a truncated, corrupt or foreign entry is a miss, rewritten after it
        return None
    if not isinstance(value, expect):
        return None
    with suppress(OSError):
        os.utime(path)
    return value


def store(kind: str, k: str, value: Any) -> bool:
    """Write ``value`` as the entry of ``kind`` and key ``k`` (atomically; then evict past
    :func:`max_bytes`).  False when it was not stored: it does not pickle, would not load
    back, is larger than the bound, or the directory cannot be written."""
    limit = max_bytes()
    try:
        buf = io.BytesIO()
        _Pickler(buf, protocol=5).dump(value)
        payload = buf.getvalue()
        _loads(payload)  # stored only if it loads back under the unpickler's rules
    except Exception:
        return False
    header = json.dumps({"format": FORMAT, "kind": kind, "key": k, "type": _type_name(type(value)),
                         "size": len(payload), "sha256": hashlib.sha256(payload).hexdigest()})
    data = header.encode() + b"\n" + payload
    if len(data) > limit:
        return False
    path = _entry_path(kind, k)
    tmp: str | None = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
        fd, tmp = tempfile.mkstemp(prefix=TEMP_PREFIX, suffix=SUFFIX, dir=path.parent)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
        tmp = None
    except OSError:
        return False
    finally:
        if tmp is not None:
            with suppress(OSError):
                os.unlink(tmp)
    _evict(path.parent, limit)
    return True


def _entries(root: Path) -> list[tuple[float, int, Path]]:
    """(mtime, size, path) of the entries; stale temporary files are removed on the way."""
    out = []
    now = time.time()
    with suppress(OSError):
        for p in root.iterdir():
            try:
                st = p.lstat()
            except OSError:  # removed meanwhile by another process
                continue
            if p.name.startswith(TEMP_PREFIX):
                if now - st.st_mtime > STALE_TEMP_SECONDS:
                    with suppress(OSError):
                        p.unlink()
            elif p.name.endswith(SUFFIX) and stat.S_ISREG(st.st_mode):
                out.append((st.st_mtime, st.st_size, p))
    return out


def _evict(root: Path, limit: int) -> None:
    entries = sorted(_entries(root))  # oldest (least recently used) first
    total = sum(size for _, size, _ in entries)
    for _, size, p in entries:
        if total <= limit:
            break
        with suppress(OSError):
            p.unlink()
        total -= size


def memo(kind: str, compute: Callable[[], T], *, expect: type[T], code: tuple[str, ...],
         spec: Any = None, options: Mapping[str, Any] | None = None,
         final: Callable[[T], bool] = lambda value: True) -> T:
    """``compute()``, or the stored result of the same ``kind``, ``spec``, ``options`` and
    source of the packages ``code``.  A result is stored only when ``final(result)`` (a
    certificate stopped by its time limit is not final: it is computed again next time)."""
    if not enabled():
        return compute()
    max_bytes()  # a bad SLIDECERT_CACHE_MAX_BYTES is said before the work, not after it
    try:
        k = key(kind, code=source_digest(code), spec=spec, options=options)
    except TypeError:  # an option without a canonical form: not cacheable
        return compute()
    hit = load(kind, k, expect)
    if hit is not None:
        return hit
    value = compute()
    if final(value):
        store(kind, k, value)
    return value


def stored(kind: str, *, expect: type[T], code: tuple[str, ...], spec: Any = None,
           options: Mapping[str, Any] | None = None) -> T | None:
    """The result :func:`memo` would serve for these arguments, or None (nothing computed)."""
    if not enabled():
        return None
    try:
        return load(kind, key(kind, code=source_digest(code), spec=spec, options=options), expect)
    except TypeError:
        return None


# -- inspection ---------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True, slots=True, kw_only=True)
class CacheInfo:
    """Where the cache is, how many entries it holds and their size."""

    directory: Path
    entries: int
    bytes: int
    max_bytes: int
    by_kind: Mapping[str, int] = dataclasses.field(default_factory=dict)


def info() -> CacheInfo:
    """The cache's place, entries, total size and bound (nothing is created)."""
    entries = _entries(cache_dir())
    kinds: dict[str, int] = {}
    for _, _, p in entries:
        kind = p.name.rsplit("-", 1)[0]
        kinds[kind] = kinds.get(kind, 0) + 1
    return CacheInfo(directory=cache_dir(), entries=len(entries),
                     bytes=sum(size for _, size, _ in entries), max_bytes=max_bytes(),
                     by_kind=dict(sorted(kinds.items())))


def clear() -> int:
    """Remove every entry (and the audit's files of the former cache); the number removed.

    Raises
    ------
    SpecError
        The cache directory exists but is not a directory.
    """
    root = cache_dir()
    if root.exists() and not root.is_dir():
        raise SpecError("SLIDECERT_CACHE_DIR", f"{str(root)!r} is not a directory (the cache's "
                        "place): nothing was removed")
    removed = 0
    if not root.is_dir():
        return 0
    for p in [*root.glob(f"*{SUFFIX}"), *root.glob(f"{TEMP_PREFIX}*"), *root.glob(LEGACY_GLOB)]:
        try:
            p.unlink()
        except FileNotFoundError:
            continue
        except OSError as exc:
            raise SpecError("SLIDECERT_CACHE_DIR", f"cannot remove {str(p)!r}: "
                            f"{exc.strerror or exc}") from None
        if not p.name.startswith(TEMP_PREFIX):
            removed += 1
    return removed
