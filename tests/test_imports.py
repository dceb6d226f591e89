"""Every module of nh_mj.core imports on its own, first, in a fresh interpreter: a cycle
among the modules that register themselves (realism, drive_train, sense_chain,
pose_estimate, the laws) fails here whatever order the rest of the suite imports them in.
(nh_mj.core has no MuJoCo: the check costs a fraction of a second per module.)"""

from __future__ import annotations

import pkgutil
import subprocess
import sys

import pytest

import nh_mj.core

MODULES = sorted(m.name for m in pkgutil.walk_packages(nh_mj.core.__path__, "nh_mj.core."))


def test_every_core_module_imports_first_on_its_own():
    script = ("import subprocess, sys\n"
              "bad = []\n"
              f"for m in {MODULES!r}:\n"
              "    r = subprocess.run([sys.executable, '-c', 'import ' + m],\n"
              "                       capture_output=True, text=True)\n"
              "    if r.returncode:\n"
              "        bad.append(m + ': ' + r.stderr.strip().splitlines()[-1])\n"
              "print('\\n'.join(bad))\n")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=600, check=True).stdout.strip()
    assert not out, out


@pytest.mark.parametrize("name", ["nh_mj.core.realism", "nh_mj.core.controllers"])
def test_the_registries_are_found(name):
    assert name in MODULES
