"""The long profile of the CLI fuzz test (tests/test_fuzz_cli.py): 2000 randomized examples.

``make bench`` runs it with the other benchmarks; ``SLIDECERT_FUZZ_EXAMPLES=N`` sets the
number.  It prints the examples run and their exit statuses, and fails (exit 1) with
hypothesis' shrunk example when one breaks a rule of the test.
"""

from __future__ import annotations

import importlib.util
import os
import sys
import time
from pathlib import Path

if __name__ == "__main__":
    os.environ.setdefault("SLIDECERT_FUZZ_EXAMPLES", "2000")
    path = Path(__file__).resolve().parents[1] / "tests" / "test_fuzz_cli.py"
    spec = importlib.util.spec_from_file_location("test_fuzz_cli", path)
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    start = time.perf_counter()
    failed = False
    try:
        module.test_fuzz_cli()
    except Exception as exc:  # an assertion of the test, or hypothesis reporting one
        failed = True
        print(f"fuzz: FAILED: {exc}", file=sys.stderr)
    finally:
        counts = ", ".join(f"{k} {v}" for k, v in sorted(module.STATS.items()))
        print(f"fuzz: {counts} ({time.perf_counter() - start:.0f} s)")
    if failed:
        raise SystemExit(1)
