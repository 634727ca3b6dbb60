"""``slidecert cache info|clear``: the result cache (:mod:`slidecert.cache`).

``info`` prints where the cache is, how many entries it holds (per kind of result) and
their size against the bound; ``clear`` removes every entry.  Exit status 0; 2 when the
cache's place is not a directory or cannot be emptied.
"""

from __future__ import annotations

import argparse

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("action", choices=["info", "clear"],
                        help="info: where, how many entries, size; clear: remove every entry")


def _size(n: int) -> str:
    """``n`` bytes in bytes, KiB or MiB."""
    if n < 1024:
        return f"{n} bytes"
    return f"{n / 1024:.1f} KiB" if n < 1024**2 else f"{n / 1024**2:.1f} MiB"


def run(args: argparse.Namespace) -> int:
    from slidecert import cache
    from slidecert.jsonout import dumps

    if args.action == "clear":
        removed = cache.clear()
        if args.json:
            print(dumps({"directory": cache.cache_dir(), "removed": removed}))
        else:
            print(f"removed {removed} entr{'y' if removed == 1 else 'ies'} from {cache.cache_dir()}")
        return 0
    info = cache.info()
    if args.json:
        print(dumps(info))
        return 0
    kinds = ", ".join(f"{k} {n}" for k, n in info.by_kind.items())
    print(f"directory: {info.directory}\nentries:   {info.entries}"
          + (f" ({kinds})" if kinds else "")
          + f"\nsize:      {_size(info.bytes)} of at most {_size(info.max_bytes)}")
    return 0
