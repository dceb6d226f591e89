"""A disk cache of LMI designs, so that a run never re-solves an LMI it has solved.

Entries are JSON files under ``$NH_MJ_CACHE_DIR/lmi`` (default ``~/.cache/nh-mj/lmi``),
keyed by every input of the design (order, D and T bit for bit, the options, the cvxpy
version, the formulations tried, and for α = auto the rule that picks α from the largest
feasible one and where its search stops). An entry read back is verified against (22) and
its recorded α before it is used; a corrupt, stale or failing entry is solved again and
overwritten.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.metadata
import json
import os
import threading
from dataclasses import asdict
from pathlib import Path

from nh_mj.core import lmi
from nh_mj.core.lmi import LMIDesign, LMIInfeasibleError, LMIOptions, design_gain, verify

_VERSION = 4  # of the entry format (3: alpha_used, alpha_max; alpha None = auto;
#              4: formulation, and the fallback W >= mu I)


def cache_dir() -> Path:
    root = os.environ.get("NH_MJ_CACHE_DIR") or Path.home() / ".cache" / "nh-mj"
    return Path(root) / "lmi"


@functools.cache
def _cvxpy_version() -> str:
    return importlib.metadata.version("cvxpy")  # reads the installed metadata: once


def _key(n: int, D: float, T: float, options: LMIOptions) -> str:
    key = {"v": _VERSION, "n": n, "D": float(D).hex(), "T": float(T).hex(),
           "opt": asdict(options), "cvxpy": _cvxpy_version(),
           "forms": [*lmi.FORMULATIONS, lmi.SCALED_W_FLOOR]}
    if options.auto:  # the design then also depends on how α is chosen
        key["auto"] = [lmi.AUTO_ALPHA_CAP, lmi.AUTO_ALPHA_FRACTION, lmi.AUTO_ALPHA_TOL,
                       lmi.ALPHA_SEARCH_MAX]
    blob = json.dumps(key, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:32]


def _from_json(d: dict) -> LMIDesign:
    d = dict(d)
    d["options"] = LMIOptions(**d["options"])
    d["K"] = tuple(d["K"])
    d["P"] = tuple(tuple(r) for r in d["P"])
    d["closed_loop_eigs"] = tuple(tuple(e) for e in d["closed_loop_eigs"])
    return LMIDesign(**d)


_READ: dict[Path, tuple[tuple[int, int], LMIDesign]] = {}
"""Entries read and verified in this process, by path, with the file's (mtime, size) then:
a sweep builds hundreds of laws with one design; a file changed since is read again."""


def cached_design(n: int, D: float, T: float, options: LMIOptions) -> LMIDesign:
    """The design of :func:`nh_mj.core.lmi.design_gain`, from the disk cache when there."""
    path = cache_dir() / f"{_key(n, D, T, options)}.json"
    if path.is_file():
        stamp = path.stat()
        seen = _READ.get(path)
        if seen is not None and seen[0] == (stamp.st_mtime_ns, stamp.st_size):
            return seen[1]  # this very file was read and verified in this process
        try:
            design = _from_json(json.loads(path.read_text()))
            verify(design)
            _READ[path] = ((stamp.st_mtime_ns, stamp.st_size), design)
            return design
        except (ValueError, KeyError, TypeError, LMIInfeasibleError):
            pass  # corrupt, stale or wrong: solve again and overwrite it
    design = design_gain(n, D, T, options)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        # Named by process and thread: no two live writers (processes, such as pytest-xdist
        # workers, or the threads of one, such as a Dask worker's) write the same temp file.
        tmp = path.with_suffix(f".tmp{os.getpid()}-{threading.get_ident()}")
        try:
            tmp.write_text(json.dumps(asdict(design)))
            tmp.replace(path)  # atomic: concurrent runs never read a half-written entry
        except BaseException:
            tmp.unlink(missing_ok=True)  # no temp file left behind
            raise
    except OSError:
        pass  # a read-only home still gets the design, just not cached
    return design
