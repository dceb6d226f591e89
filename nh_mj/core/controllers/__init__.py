"""The registry of tracking laws: ``controller.kind`` in a scenario names one of these.

Adding a law is one module with one :class:`~nh_mj.core.controllers.base.Controller`
subclass plus one :func:`register` call (here for the shipped laws; in the user's own file
for theirs, see examples/). A kind that is not registered is a loud error.
"""

from __future__ import annotations

from nh_mj.core.controllers.base import (
    Controller,
    ControllerConfigError,
    ControllerContext,
)
from nh_mj.core.options import option

REGISTRY: dict[str, type[Controller]] = {}
DEFAULT_KIND = "fu2018"


def register(cls: type[Controller]) -> type[Controller]:
    """Register a law under ``cls.kind`` (usable as a class decorator)."""
    kind = getattr(cls, "kind", None)
    if not (isinstance(kind, str) and kind.isidentifier()):
        raise ValueError(f"{cls.__name__}.kind must be an identifier, got {kind!r}")
    if REGISTRY.get(kind, cls) is not cls:
        raise ValueError(f"controller kind {kind!r} is registered already "
                         f"({REGISTRY[kind].__module__}.{REGISTRY[kind].__name__})")
    for attr in ("summary", "Options"):
        if not hasattr(cls, attr):
            raise ValueError(f"{cls.__name__} has no {attr}")
    REGISTRY[kind] = cls
    return cls


def controller_class(kind: str) -> type[Controller]:
    """The registered law ``kind``; KeyError naming the known kinds."""
    try:
        return REGISTRY[kind]
    except KeyError:
        raise KeyError(f"unknown controller kind {kind!r}; known: "
                       f"{', '.join(sorted(REGISTRY))}") from None


def _register_shipped() -> None:
    from nh_mj.core.controllers.fu2018 import FuController
    from nh_mj.core.controllers.fu2018_adaptive import FuAdaptiveController
    from nh_mj.core.controllers.fu2018_bounded import FuBoundedController
    from nh_mj.core.controllers.fu2018_torque import FuTorqueController
    from nh_mj.core.controllers.fu2018_trailer import FuTrailerController
    from nh_mj.core.controllers.jiang_nijmeijer import JiangNijmeijerController
    from nh_mj.core.controllers.kanayama import KanayamaController

    for cls in (FuController, FuTorqueController,
                KanayamaController,
                JiangNijmeijerController):
        register(cls)
    register(FuBoundedController)
    register(FuAdaptiveController)
    register(FuTrailerController)


_register_shipped()

__all__ = ["DEFAULT_KIND", "REGISTRY", "Controller", "ControllerConfigError",
           "ControllerContext", "controller_class", "option", "register"]
