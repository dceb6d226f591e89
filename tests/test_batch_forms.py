"""Which laws run vectorised in a sweep: every shipped law declares its own form, the form
is not inherited (a subclass may change the law), and a form refuses controllers of any
other class by name (nh_mj.core.controllers.base.batch_controllers)."""

from __future__ import annotations

import pytest

from nh_mj.core.controllers import REGISTRY
from nh_mj.core.controllers.base import batch_controllers

LAWS = sorted(REGISTRY.items())


def test_every_shipped_law_declares_a_vectorised_form():
    shipped = {k: cls for k, cls in LAWS if cls.__module__.startswith("nh_mj.")}
    assert set(shipped) == {"fu2018", "fu2018_adaptive", "fu2018_bounded", "fu2018_torque",
                            "fu2018_trailer", "jiang_nijmeijer", "kanayama"}
    assert all(cls.vectorised_form() is not None for cls in shipped.values())


@pytest.mark.parametrize("kind", [k for k, cls in LAWS if cls.vectorised_form()])
def test_a_form_is_its_own_laws_only(kind):
    law = REGISTRY[kind]
    form = law.vectorised_form()
    variant = type("Variant", (law,), {})
    assert variant.vectorised_form() is None
    with pytest.raises(ValueError, match=f"Variant does not declare {form.__name__}"):
        form([object.__new__(variant)])
    for _, other in LAWS:
        if other.vectorised_form() is not form:
            with pytest.raises(ValueError, match=f"{other.__name__} does not declare "
                                                 f"{form.__name__}"):
                form([object.__new__(other)])
    with pytest.raises(ValueError, match="at least one"):
        batch_controllers(form, [])
