"""Check the import layers of slidecert with import-linter (``make lint`` runs this).

The contract lives in ``pyproject.toml`` (``[tool.importlinter]``).  import-linter (grimp)
finds a package's modules by walking its folder, but slidecert's build maps the top-level
folders ``analysis/``, ``sim/``, ``proofs/``, ``reports/`` into the ``slidecert`` namespace
(``[tool.setuptools.package-dir]``).  So this script lays the namespace out as one tree in
a temporary directory, following that mapping, and runs import-linter on the tree.

Usage: ``python tools/lint_layers.py [--inject MODULE:LINE]``; ``--inject`` appends a line
to a module of the copied tree first (``make lint`` never passes it; the test of the
contract does, to show that a back-arrow fails the check).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def lay_out(dest: Path) -> Path:
    """Copy the sources into ``dest`` as the installed ``slidecert`` namespace; return the config."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    package_dir: dict[str, str] = project["tool"]["setuptools"]["package-dir"]
    for package, folder in sorted(package_dir.items(), key=lambda kv: kv[0].count(".")):
        target = dest.joinpath(*package.split("."))
        shutil.copytree(ROOT / folder, target, dirs_exist_ok=True,
                        ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "templates"))
    config = dest / "pyproject.toml"  # the contract is its [tool.importlinter] table
    shutil.copy(ROOT / "pyproject.toml", config)
    return config


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--inject", metavar="MODULE:LINE",
                        help="append LINE to MODULE in the copied tree (to test the contract)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="slidecert-layers-") as tmp:
        dest = Path(tmp)
        config = lay_out(dest)
        if args.inject:
            module, line = args.inject.split(":", 1)
            path = dest.joinpath(*module.split("."))
            path = path / "__init__.py" if path.is_dir() else path.with_suffix(".py")
            path.write_text(path.read_text() + "\n" + line + "\n")
        env = dict(os.environ, PYTHONPATH=str(dest))
        exe = Path(sys.executable).with_name("lint-imports")
        cmd = [str(exe) if exe.exists() else "lint-imports", "--no-cache", str(config)]
        return subprocess.call(cmd, cwd=dest, env=env)


if __name__ == "__main__":
    raise SystemExit(main())
