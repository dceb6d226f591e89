"""The Python files a scenario names in ``plugins:``, imported before the rest is read:
where a user's own controller, reference or disturbance registers itself."""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path
from typing import Any

from nh_mj.io.schema_errors import ScenarioError

NO_PLUGINS_ENV = "NH_MJ_NO_PLUGINS"
"""Set to 1 (``--no-plugins``), a file that names plug-ins is refused before any is
imported; in the environment, so that a sweep's worker processes refuse them too."""


def load_plugins(paths: list[Any], file: str) -> None:
    """Import the Python files a scenario names in ``plugins`` (relative to the scenario
    file), once each: they register their controllers. Importing runs the file's code,
    as pytest runs a conftest.py: a scenario from someone else can run anything, which
    ``NH_MJ_NO_PLUGINS=1`` (``--no-plugins``) refuses. ScenarioError naming the entry."""
    base = Path(file).parent
    if paths and os.environ.get(NO_PLUGINS_ENV) == "1":
        raise ScenarioError(file, "plugins", f"names {len(paths)} Python file(s), which would "
                            "run as code; refused by --no-plugins (read them, then run "
                            "without it)")
    for i, entry in enumerate(paths):
        key = f"plugins[{i}]"
        if not isinstance(entry, str):
            raise ScenarioError(file, key, f"must be a path to a Python file, got {entry!r}")
        path = (base / entry).resolve()
        if not path.is_file():
            raise ScenarioError(file, key, f"no file {path}")
        name = f"nh_mj_plugin_{path.stem}_{abs(hash(str(path))):x}"
        if name in sys.modules:
            continue
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        try:
            spec.loader.exec_module(module)
        except Exception as exc:  # a user's file: any error is theirs to fix, in one line
            del sys.modules[name]
            raise ScenarioError(file, key, f"importing {path} failed: "
                                f"{type(exc).__name__}: {exc}") from None
