"""nh-mj: actuator-level motion tracking control of nonholonomic mobile robots in MuJoCo.

Layers (each imports only those below it): ``core`` (pure math, no MuJoCo), ``sim``
(MuJoCo, the DC-motor plugin, dm_control), ``io`` (files), ``runner`` and ``cli``.
"""

__version__ = "0.1.0"
