"""The ``nh_mj.dcmotor`` MuJoCo engine plugin: loading it, and reading its state and config.

The plugin itself is C (``dcmotor.c`` beside this file, compiled by the package install into
``libnh_mj_dcmotor.so``); its header comment states the model and the time stepping. This
module must stay importable while ``import mujoco`` is still running (the ``mujoco.plugins``
entry point calls :func:`load` from inside it), so it never imports mujoco at run time.

Units: current in A, configuration in SI (L in H, R in Ω, Ka in V·s/rad, KN in N·m/A,
Imax in A); motor-shaft quantities, the actuator's ``gear`` maps them to the joint.
"""

from __future__ import annotations

import ctypes
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import mujoco

PLUGIN_NAME = "nh_mj.dcmotor"
LIBRARY_PATH = Path(__file__).with_name("libnh_mj_dcmotor.so")

_library: ctypes.CDLL | None = None


def load() -> ctypes.CDLL:
    """Load the compiled plugin library, which registers ``nh_mj.dcmotor`` with MuJoCo.

    Idempotent: later calls return the same handle. Only dlopens the library (its
    constructor calls ``mjp_registerPlugin``), so it is safe during ``import mujoco``.

    Raises:
        FileNotFoundError: the library was not built (reinstall the package).
    """
    global _library
    if _library is None:
        if not LIBRARY_PATH.is_file():
            raise FileNotFoundError(
                f"{LIBRARY_PATH} is missing: the DC-motor plugin is built by the package "
                "install; run `pip install -e .` (or `pip install .`) again")
        _library = ctypes.CDLL(str(LIBRARY_PATH))
    return _library


def attributes() -> tuple[str, ...]:
    """The plugin's config keys, in the order MuJoCo stores them (read from the library)."""
    library = load()
    count = ctypes.c_int.in_dll(library, "nh_mj_dcmotor_nattribute").value
    names = (ctypes.c_char_p * count).in_dll(library, "nh_mj_dcmotor_attributes")
    return tuple(name.decode() for name in names)


def _instance(model: mujoco.MjModel, actuator: int) -> int:
    """Plugin instance id behind an actuator id; ValueError if it is not a plugin actuator."""
    instance = int(model.actuator_plugin[actuator])
    if instance < 0:
        raise ValueError(f"actuator {actuator} is not driven by a plugin")
    return instance


def config(model: mujoco.MjModel, actuator: int) -> dict[str, float | None]:
    """Configuration of the plugin instance driving ``actuator`` (an actuator id).

    Returns every config key, with None where the MJCF left an optional key out. The values
    are parsed from ``mjModel.plugin_attr``, i.e. from the compiled model; the plugin has
    already validated them, so they are finite numbers.
    """
    instance = _instance(model, actuator)
    keys = attributes()
    start = int(model.plugin_attradr[instance])
    values = model.plugin_attr[start:].tobytes().split(b"\0")
    return {key: float(text) if text else None for key, text in zip(keys, values, strict=False)}


def state_address(model: mujoco.MjModel, actuator: int) -> int:
    """Index of the armature current of ``actuator`` (an actuator id) in ``data.plugin_state``."""
    return int(model.plugin_stateadr[_instance(model, actuator)])


def currents(model: mujoco.MjModel, data: mujoco.MjData, actuators: list[int]) -> np.ndarray:
    """Armature currents (A) of the given actuator ids, read from ``data.plugin_state``.

    This is the motor state I of the present ``data``: after ``mj_step``, the current at the
    end of the step, which is also the current whose torque KN·I (``data.actuator_force``,
    times the gear at the joint) that step applied. With L = 0 it is the algebraic current
    (V − Ka ω)/R of the last step.
    """
    return np.array([data.plugin_state[state_address(model, a)] for a in actuators])
