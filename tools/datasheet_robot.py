"""A realistic robot from data sheets: the parameters of scenarios/realistic_*.yaml.

Every parameter of the realistic scenarios is derived here, by code, from a named
gearmotor's, driver IC's and battery's nominal data-sheet figures, plus a few stated
assumptions where a data sheet gives no figure. The derivation is written into
docs/realistic-robot.md between the markers ``<!-- derived:start -->`` and
``<!-- derived:end -->``; ``--check`` fails while the committed doc differs from what this
script would write, ``--yaml`` prints the scenario values (rounded as the scenarios hold
them).

Sources (nominal figures, as the product pages / data sheets state them):

* Pololu item "50:1 Metal Gearmotor 37Dx70L mm 12V with 64 CPR Encoder (Helical
  Pinion)": rated 12 V; free-run 200 RPM and 0.2 A; stall 5.5 A and 21 kg·cm at the
  output shaft; 64 counts per revolution of the motor shaft (both edges of both channels
  of its quadrature encoder); gear ratio 50:1 (nominal).
* Texas Instruments DRV8874 H-bridge motor driver: R_DS(on) of the high-side plus the
  low-side switch 200 mΩ (typical); 6 A peak output current.
* A 3-cell (3S) lithium-polymer pack of 2200 mAh: 4.2 V per cell at full charge and 3.7 V
  nominal (the chemistry's figures).

Units: SI throughout (V, A, Ω, H, N·m, rad/s, kg·m²), except where a name says RPM or
kg·cm (the data sheet's units), converted once below. Heading convention of the
scenarios: θ = 0 faces +y, so q̇ = (−v sin θ, v cos θ, ω).

Run: python tools/datasheet_robot.py [--check] [--yaml] [--doc PATH]
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC_PATH = ROOT / "docs" / "realistic-robot.md"
START, END = "<!-- derived:start -->", "<!-- derived:end -->"

# ------------------------------------------------------------------ data-sheet figures
GEARMOTOR = "Pololu 50:1 Metal Gearmotor 37Dx70L mm 12V with 64 CPR Encoder (Helical Pinion)"
RATED_VOLTAGE = 12.0
"""V: the voltage at which the gearmotor's figures are given (GEARMOTOR)."""
GEAR_RATIO = 50.0
"""−: motor-shaft turns per output-shaft turn, the nominal 50:1 of GEARMOTOR."""
FREE_RUN_SPEED_RPM = 200.0
"""RPM at the output shaft, no load, at RATED_VOLTAGE (GEARMOTOR)."""
FREE_RUN_CURRENT = 0.2
"""A, no load, at RATED_VOLTAGE (GEARMOTOR)."""
STALL_CURRENT = 5.5
"""A, output shaft held, at RATED_VOLTAGE (GEARMOTOR)."""
STALL_TORQUE_KGCM = 21.0
"""kg·cm (kilogram-force centimetre) at the output shaft, at RATED_VOLTAGE (GEARMOTOR)."""
ENCODER_CPR = 64
"""counts per motor-shaft revolution, both edges of both channels (GEARMOTOR)."""

DRIVER = "Texas Instruments DRV8874"
DRIVER_RDS_ON_HS_LS = 0.200
"""Ω: typical on-resistance of the high-side plus the low-side switch (DRIVER)."""
DRIVER_PEAK_CURRENT = 6.0
"""A: the driver's peak output current (DRIVER)."""

BATTERY = "3S lithium-polymer pack, 2200 mAh"
CELLS = 3
"""cells in series (BATTERY)."""
CAPACITY_AH = 2.2
"""Ah (BATTERY)."""
CELL_FULL = 4.2
"""V per cell at full charge (lithium-polymer chemistry)."""
CELL_NOMINAL = 3.7
"""V per cell, nominal (lithium-polymer chemistry)."""

KGF_CM = 9.80665e-2
"""N·m per kg·cm: 1 kgf = 9.80665 N (exact, by definition), 1 cm = 0.01 m."""

# ------------------------------------------------------------------ stated assumptions
TAU_ELECTRICAL = 1.0e-3
"""s: electrical time constant L/R. ASSUMPTION (the data sheet gives no inductance): the
order of a small brushed can motor's."""
TAU_MECHANICAL = 20.0e-3
"""s: mechanical time constant of the bare motor, J R / (Ka·Ka). ASSUMPTION (the data sheet
gives no rotor inertia): the order of a small brushed can motor's; fixes the rotor inertia."""
CELL_R_INTERNAL = 0.010
"""Ω per cell. ASSUMPTION: a new pack of this size; the data sheet of a generic pack gives none."""
SOC0 = 0.5
"""−: state of charge at the start of a run. ASSUMPTION: a half-charged pack."""
PWM_FREQUENCY = 20_000.0
"""Hz. DESIGN CHOICE: above the audible band; within the DRV8874's PWM range."""
DEAD_TIME = 0.5e-6
"""s per PWM period. ASSUMPTION: the order of a bridge's shoot-through protection."""
CURRENT_LIMIT_FRACTION = 0.5
"""−: the driver's current regulation (set by its IPROPI resistor) trips at this fraction of
the stall current. DESIGN CHOICE: keeps the gearbox below half its stall torque."""
CONTROL_RATE = 1000.0
"""Hz: the control rate of the scenarios (the project's default)."""
LATENCY_STEPS = 1
"""control periods from a measurement to its voltage. ASSUMPTION: one period of compute."""
ENCODER_WINDOW = 10
"""control periods the encoder speed is differenced over. DESIGN CHOICE: a 10 ms window."""
ADC_BITS = 12
"""bits of the current ADC. ASSUMPTION: a microcontroller's ADC reading the IPROPI pin."""
CURRENT_GAIN_ERROR = 0.03
"""−: relative gain error of the current sense. ASSUMPTION (IPROPI mirror + resistor)."""
CURRENT_OFFSET = 0.02
"""A: offset of the current sense. ASSUMPTION."""
CURRENT_NOISE = 0.01
"""A: standard deviation of the current-sense noise. ASSUMPTION."""
CURRENT_CUTOFF = 2000.0
"""Hz: corner of the RC filter before the ADC. DESIGN CHOICE."""
CURRENT_SEED = 1
"""seed of the current-sense noise (numpy's default_rng)."""

# ------------------------------------------------------------------ the robot and its task
MODEL = "diffdrive_small"
"""robot.model of the scenarios: models/diffdrive_small (its README gives its parameters).
Its wheel radius P and half axle E are read from the compiled model (:func:`chassis`)."""
SHIPPED = "diffdrive"
"""the project's default chassis, compared with MODEL in the doc."""
CIRCLE_RADIUS = 1.0
"""m: the scenarios' reference circle. DESIGN CHOICE."""
CIRCLE_RATE = 0.5
"""rad/s: its angular rate. DESIGN CHOICE: the outer wheel at about half the top speed."""
RPM = 2.0 * math.pi / 60.0
"""rad/s per RPM."""
SIG = 6
"""significant digits of the values written into the scenarios."""


@dataclass(frozen=True)
class Motor:
    """The derived motor, in the plugin's terms (L İ + R I + Ka ω = V, τ = KN I at the
    motor shaft, gear n), and what else the data sheet implies.

    Attributes (SI): R (Ω), Ka (V·s/rad), KN (N·m/A), L (H), gear (−), rotor (kg·m², at
    the motor shaft), omega_free (rad/s, motor shaft), friction_torque (N·m at the motor
    shaft at free run), wheel_damping (N·m·s/rad at the wheel), counts_per_wheel_rev (−).
    """

    R: float
    Ka: float
    KN: float
    L: float
    gear: float
    rotor: float
    omega_free: float
    friction_torque: float
    wheel_damping: float
    counts_per_wheel_rev: int

    @property
    def efficiency(self) -> float:
        """KN / Ka (−): the stall torque's share of what Ka (= the ideal torque constant in
        SI) would give; the gap 1 − KN/Ka is the gearbox's loss (and any other)."""
        return self.KN / self.Ka


def derive_motor() -> Motor:
    """The motor of the data sheet (see the module docstring for the figures).

    * R = V / I_stall: at stall ω = 0, so the steady state of L İ + R I + Ka ω = V is R I = V.
    * Ka from the free-run point at the motor shaft, V = R I_free + Ka ω_free, with
      ω_free = n · (free-run output RPM) · 2π/60.
    * KN = τ_stall / (n I_stall): the stall torque at the output over the gear ratio and the
      stall current. This is the torque constant as seen through the gearbox: with Ka ≈ the
      motor's true torque constant (in SI the two are one constant), KN/Ka is the
      gearbox's efficiency at stall.
    * The free-run current drives the no-load friction: the model's torque n KN I_free at
      the wheel balances a viscous wheel damping b ω_wheel_free, b = n KN I_free /
      ω_wheel_free. With it the model reproduces the free-run point exactly (the friction
      torque at the motor shaft by the ideal constant, Ka I_free, is reported beside it).
    * L = τ_e R, rotor inertia J = τ_m Ka² / R (assumptions TAU_ELECTRICAL, TAU_MECHANICAL).
    * The encoder counts gear × CPR per wheel revolution.
    """
    R = RATED_VOLTAGE / STALL_CURRENT
    omega_free = GEAR_RATIO * FREE_RUN_SPEED_RPM * RPM
    Ka = (RATED_VOLTAGE - R * FREE_RUN_CURRENT) / omega_free
    KN = STALL_TORQUE_KGCM * KGF_CM / (GEAR_RATIO * STALL_CURRENT)
    wheel_damping = GEAR_RATIO * KN * FREE_RUN_CURRENT / (omega_free / GEAR_RATIO)
    return Motor(R=R, Ka=Ka, KN=KN, L=TAU_ELECTRICAL * R, gear=GEAR_RATIO,
                 rotor=TAU_MECHANICAL * Ka**2 / R, omega_free=omega_free,
                 friction_torque=Ka * FREE_RUN_CURRENT, wheel_damping=wheel_damping,
                 counts_per_wheel_rev=round(GEAR_RATIO * ENCODER_CPR))


@dataclass(frozen=True)
class Pack:
    """The battery and the driver: v_full, v_empty (V), r_internal (Ω), capacity (Ah),
    r_on (Ω, one switch), v_soc0 (V, open circuit at SOC0), current_limit (A)."""

    v_full: float
    v_empty: float
    r_internal: float
    capacity: float
    r_on: float
    v_soc0: float
    current_limit: float


def derive_pack(motor: Motor) -> Pack:
    """Battery and driver. v_empty is the 0 % point of the element's linear open-circuit
    voltage that puts the nominal cell voltage at 50 %: v_empty = CELLS (2 V_nom − V_full).
    The driver element's r_on is one switch's: half the data sheet's high + low side."""
    v_full = CELLS * CELL_FULL
    v_empty = CELLS * (2.0 * CELL_NOMINAL - CELL_FULL)
    return Pack(v_full=v_full, v_empty=v_empty, r_internal=CELLS * CELL_R_INTERNAL,
                capacity=CAPACITY_AH, r_on=DRIVER_RDS_ON_HS_LS / 2.0,
                v_soc0=v_empty + SOC0 * (v_full - v_empty),
                current_limit=CURRENT_LIMIT_FRACTION * STALL_CURRENT)


def steady_wheel(motor: Motor, omega_wheel: float, r_series: float = 0.0) -> tuple[float, float]:
    """(current A, voltage V) a motor needs to turn its wheel steadily at ``omega_wheel``
    (rad/s) against the derived wheel damping alone, with ``r_series`` (Ω) of driver and
    battery in series: n KN I = b ω, V = (R + r_series) I + Ka n ω."""
    current = motor.wheel_damping * omega_wheel / (motor.gear * motor.KN)
    return current, (motor.R + r_series) * current + motor.Ka * motor.gear * omega_wheel


@dataclass(frozen=True)
class Chassis:
    """A model folder with the derived motors: total mass (kg), rotor inertia at the motor
    shaft (kg·m², the model's armature), the controller's effective mass m (kg) and yaw
    inertia I0 (kg·m²), wheel radius P and half axle E (m), from the compiled model."""

    total_mass: float
    rotor: float
    m: float
    I0: float
    P: float
    E: float


def chassis(name: str, motor: Motor) -> Chassis:
    """Compile models/<name> with the derived motors (L, R, Ka, KN, gear overridden as a
    scenario's ``motors:`` would) and read what the controller's model derives from it."""
    from nh_mj.sim import robot_model
    from nh_mj.sim.build import MotorOverrides, RobotBuild, build_model

    build = RobotBuild(model_path=ROOT / "models" / name / "scene.xml",
                       motors=MotorOverrides(L=motor.L, R=motor.R, Ka=motor.Ka, KN=motor.KN,
                                             gear=motor.gear))
    model, _ = build_model(build)
    robot = robot_model.robot_params(model)
    body = model.body(robot_model.CHASSIS).id
    actuator = model.actuator(robot_model.MOTORS[0]).id
    return Chassis(total_mass=float(model.body_subtreemass[body]),
                   rotor=float(model.actuator_armature[actuator]), m=robot.m, I0=robot.I0,
                   P=robot.wheel_radius, E=robot.half_axle)


def peak_acceleration(motor: Motor, pack: Pack, c: Chassis) -> float:
    """m/s²: the forward acceleration both motors give at the current limit,
    2 n KN I_limit / (P m)."""
    return 2.0 * motor.gear * motor.KN * pack.current_limit / (c.P * c.m)


def em_time_constant(motor: Motor, c: Chassis) -> float:
    """s: the forward mode's electromechanical time constant with L left out: both motors'
    electrical damping n² Ka KN / R per wheel against the effective mass m, m P² R /
    (2 n² Ka KN)."""
    return c.m * c.P**2 * motor.R / (2.0 * motor.gear**2 * motor.Ka * motor.KN)


@dataclass(frozen=True)
class Task:
    """What the reference asks: top speed (m/s, at RATED_VOLTAGE), the circle's speed
    (m/s), the outer wheel's speed (rad/s) and its steady current (A) and voltage (V),
    ideal and through driver and battery; the encoder's speed step at the motor (rad/s)
    and as forward speed (m/s)."""

    top_speed: float
    speed: float
    outer_wheel: float
    outer_current: float
    outer_voltage: float
    outer_voltage_real: float
    encoder_speed_step: float
    encoder_forward_step: float


def derive_task(motor: Motor, pack: Pack, c: Chassis) -> Task:
    """The reference against the robot ``c``: the circle's forward speed r·Ω, its outer
    wheel (v + E Ω)/P, and the encoder's speed resolution 2π/(CPR·window·T) at the motor
    shaft (docs/realism.md), and as forward speed P/n times that."""
    speed = CIRCLE_RADIUS * CIRCLE_RATE
    outer = (speed + c.E * CIRCLE_RATE) / c.P
    current, voltage = steady_wheel(motor, outer)
    _, real = steady_wheel(motor, outer, 2.0 * pack.r_on + pack.r_internal)
    step = 2.0 * math.pi / (ENCODER_CPR * ENCODER_WINDOW / CONTROL_RATE)
    return Task(top_speed=motor.omega_free / motor.gear * c.P, speed=speed,
                outer_wheel=outer, outer_current=current, outer_voltage=voltage,
                outer_voltage_real=real, encoder_speed_step=step,
                encoder_forward_step=step * c.P / motor.gear)


def _r(x: float) -> float:
    """x rounded to SIG significant digits: the value a scenario holds."""
    return float(f"{x:.{SIG}g}")


def scenario_values() -> dict[str, dict[str, float]]:
    """The values the scenarios hold, rounded to SIG digits: ``motors`` (L, R, Ka, KN,
    gear, supply, current_limit; the supply is the rated voltage, a scenario with a battery
    sets it to the battery's v_full instead), ``robot`` (wheel_damping), and one dict per
    realism element (battery, driver, latency, encoders, current_sensor)."""
    m = derive_motor()
    p = derive_pack(m)
    return {
        "motors": {"L": _r(m.L), "R": _r(m.R), "Ka": _r(m.Ka), "KN": _r(m.KN),
                   "gear": _r(m.gear), "supply": _r(RATED_VOLTAGE),
                   "current_limit": _r(p.current_limit)},
        "robot": {"wheel_damping": _r(m.wheel_damping)},
        "battery": {"v_full": _r(p.v_full), "v_empty": _r(p.v_empty),
                    "r_internal": _r(p.r_internal), "capacity": _r(p.capacity),
                    "soc0": _r(SOC0)},
        "driver": {"r_on": _r(p.r_on), "pwm_frequency": _r(PWM_FREQUENCY),
                   "dead_time": _r(DEAD_TIME)},
        "latency": {"steps": LATENCY_STEPS},
        "encoders": {"cpr": ENCODER_CPR, "window": ENCODER_WINDOW},
        "current_sensor": {"gain_error": _r(CURRENT_GAIN_ERROR), "offset": _r(CURRENT_OFFSET),
                           "noise": _r(CURRENT_NOISE), "bits": ADC_BITS,
                           "full_scale": _r(DRIVER_PEAK_CURRENT),
                           "cutoff": _r(CURRENT_CUTOFF), "seed": CURRENT_SEED},
    }


def _g(x: float, sig: int = 4) -> str:
    """x with ``sig`` significant digits, as the doc shows it."""
    return f"{x:.{sig}g}"


def render_block() -> str:
    """The derived part of docs/realistic-robot.md (between the markers, exclusive)."""
    m = derive_motor()
    p = derive_pack(m)
    small, shipped = chassis(MODEL, m), chassis(SHIPPED, m)
    t = derive_task(m, p, small)
    ideal_kn = m.Ka  # the SI torque constant equal to the back-EMF constant
    rows = [
        "_Written by `python tools/datasheet_robot.py`; do not edit by hand._",
        "",
        "**Cited figures** (nominal, as the product page or data sheet states them):",
        "",
        "| Figure | Value | Unit | Source |",
        "|---|---|---|---|",
        f"| rated voltage | {_g(RATED_VOLTAGE)} | V | {GEARMOTOR} |",
        f"| gear ratio n | {_g(GEAR_RATIO)} | − | same (nominal 50:1) |",
        f"| free-run speed (output) | {_g(FREE_RUN_SPEED_RPM)} | RPM | same, at 12 V |",
        f"| free-run current | {_g(FREE_RUN_CURRENT)} | A | same, at 12 V |",
        f"| stall current | {_g(STALL_CURRENT)} | A | same, at 12 V |",
        f"| stall torque (output) | {_g(STALL_TORQUE_KGCM)} | kg·cm | same, at 12 V |",
        f"| encoder | {ENCODER_CPR} | counts per motor revolution | same (both edges, "
        "both channels) |",
        f"| R_DS(on), high + low side | {_g(DRIVER_RDS_ON_HS_LS)} | Ω | {DRIVER} (typical) |",
        f"| peak output current | {_g(DRIVER_PEAK_CURRENT)} | A | {DRIVER} |",
        f"| cells, capacity | {CELLS}, {_g(CAPACITY_AH)} | −, Ah | {BATTERY} |",
        f"| cell voltage full, nominal | {_g(CELL_FULL)}, {_g(CELL_NOMINAL)} | V | "
        "lithium-polymer chemistry |",
        "",
        "**Assumptions and design choices** (not data-sheet figures):",
        "",
        "| Quantity | Value | Unit | Kind |",
        "|---|---|---|---|",
        f"| electrical time constant L/R | {_g(TAU_ELECTRICAL)} | s | assumption (no "
        "inductance in the data sheet) |",
        f"| mechanical time constant J R/Ka² | {_g(TAU_MECHANICAL)} | s | assumption (no "
        "rotor inertia in the data sheet) |",
        f"| cell internal resistance | {_g(CELL_R_INTERNAL)} | Ω | assumption |",
        f"| state of charge at start | {_g(SOC0)} | − | assumption |",
        f"| PWM frequency | {_g(PWM_FREQUENCY)} | Hz | design choice |",
        f"| dead time | {_g(DEAD_TIME)} | s | assumption |",
        f"| current limit / stall current | {_g(CURRENT_LIMIT_FRACTION)} | − | design "
        "choice (the driver's current regulation) |",
        f"| control rate | {_g(CONTROL_RATE)} | Hz | project default |",
        f"| latency | {LATENCY_STEPS} | control periods | assumption |",
        f"| encoder speed window | {ENCODER_WINDOW} | control periods | design choice |",
        f"| current ADC | {ADC_BITS} bits, ±{_g(DRIVER_PEAK_CURRENT)} | −, A | assumption "
        "(full scale: the driver's peak) |",
        f"| current sense gain error, offset, noise σ | {_g(CURRENT_GAIN_ERROR)}, "
        f"{_g(CURRENT_OFFSET)}, {_g(CURRENT_NOISE)} | −, A, A | assumption |",
        f"| current sense filter corner | {_g(CURRENT_CUTOFF)} | Hz | design choice |",
        f"| reference circle radius, rate | {_g(CIRCLE_RADIUS)}, {_g(CIRCLE_RATE)} | m, "
        "rad/s | design choice |",
        "",
        "**Derived** (SI; the motor-side values are at the motor shaft):",
        "",
        "| Quantity | Formula | Value | Unit |",
        "|---|---|---|---|",
        f"| armature resistance R | V / I_stall | {_g(m.R)} | Ω |",
        f"| free-run motor speed ω_free | n · RPM · 2π/60 | {_g(m.omega_free)} | rad/s |",
        f"| back-EMF constant Ka | (V − R I_free) / ω_free | {_g(m.Ka)} | V·s/rad |",
        f"| torque constant KN (through the gearbox) | τ_stall / (n I_stall) | {_g(m.KN)} "
        "| N·m/A |",
        f"| KN / Ka | | {_g(m.efficiency)} | − |",
        f"| gap 1 − KN/Ka (gearbox efficiency and other losses at stall) | | "
        f"{_g(1.0 - m.efficiency)} | − |",
        f"| stall torque by Ka (no gearbox loss) | n Ka I_stall | "
        f"{_g(GEAR_RATIO * ideal_kn * STALL_CURRENT)} | N·m |",
        f"| stall torque (data sheet, in SI) | 21 kg·cm × 0.0980665 | "
        f"{_g(STALL_TORQUE_KGCM * KGF_CM)} | N·m |",
        f"| no-load friction torque at the motor | Ka I_free | {_g(m.friction_torque)} | N·m |",
        f"| as a viscous wheel damping b (model) | n KN I_free / (ω_free/n) | "
        f"{_g(m.wheel_damping)} | N·m·s/rad |",
        f"| motors' electrical damping at the wheel | n² Ka KN / R | "
        f"{_g(m.gear**2 * m.Ka * m.KN / m.R)} | N·m·s/rad |",
        f"| armature inductance L | τ_e R | {_g(m.L)} | H |",
        f"| rotor inertia J | τ_m Ka² / R | {_g(m.rotor)} | kg·m² |",
        f"| rotor inertia at the wheel | n² J | {_g(m.gear**2 * m.rotor)} | kg·m² |",
        f"| encoder counts per wheel revolution | n · CPR | {m.counts_per_wheel_rev} | − |",
        f"| encoder speed step at the motor | 2π / (CPR · window · T) | "
        f"{_g(t.encoder_speed_step)} | rad/s |",
        f"| as forward speed | × P / n | {_g(t.encoder_forward_step)} | m/s |",
        f"| battery v_full | cells × 4.2 | {_g(p.v_full)} | V |",
        f"| battery v_empty (linear model, nominal at 50 %) | cells × (2 × 3.7 − 4.2) | "
        f"{_g(p.v_empty)} | V |",
        f"| open-circuit voltage at the start | v_empty + SoC (v_full − v_empty) | "
        f"{_g(p.v_soc0)} | V |",
        f"| battery internal resistance | cells × r_cell | {_g(p.r_internal)} | Ω |",
        f"| driver r_on per switch (two conduct) | R_DS(on),HS+LS / 2 | {_g(p.r_on)} | Ω |",
        f"| current limit | fraction × I_stall | {_g(p.current_limit)} | A |",
        f"| top speed at 12 V (wheel radius P = {_g(small.P)} m) | ω_free / n · P | "
        f"{_g(t.top_speed)} | m/s |",
        f"| reference forward speed | r Ω | {_g(t.speed)} | m/s |",
        f"| outer wheel speed (E = {_g(small.E)} m) | (v + E Ω) / P | "
        f"{_g(t.outer_wheel)} | rad/s |",
        f"| its steady current (damping b only) | b ω / (n KN) | {_g(t.outer_current)} | A |",
        f"| its steady voltage, ideal supply | R I + Ka n ω | {_g(t.outer_voltage)} | V |",
        f"| the same through driver and battery | (R + 2 r_on + R_int) I + Ka n ω | "
        f"{_g(t.outer_voltage_real)} | V |",
        "",
        f"**The chassis** (compiled with the derived motors; models/{SHIPPED} is the "
        f"project's default, models/{MODEL} the realistic robot's):",
        "",
        f"| Quantity | models/{SHIPPED} | models/{MODEL} | Unit |",
        "|---|---|---|---|",
        f"| total mass | {_g(shipped.total_mass)} | {_g(small.total_mass)} | kg |",
        f"| rotor inertia in the model (armature) | {_g(shipped.rotor)} | {_g(small.rotor)} "
        "| kg·m² |",
        f"| its ratio to the derived rotor inertia J | {_g(shipped.rotor / m.rotor)} | "
        f"{_g(small.rotor / m.rotor)} | − |",
        f"| wheel radius P, half axle E | {_g(shipped.P)}, {_g(shipped.E)} | {_g(small.P)}, "
        f"{_g(small.E)} | m |",
        f"| effective mass m (rotors reflected by n²) | {_g(shipped.m)} | {_g(small.m)} | kg |",
        f"| share of m that is the rotors, 2 n² J_model / (P² m) | "
        f"{_g(2 * m.gear**2 * shipped.rotor / (shipped.P**2 * shipped.m))} | "
        f"{_g(2 * m.gear**2 * small.rotor / (small.P**2 * small.m))} | − |",
        f"| effective yaw inertia I0 | {_g(shipped.I0)} | {_g(small.I0)} | kg·m² |",
        f"| electromechanical time constant (forward), m P² R / (2 n² Ka KN) | "
        f"{_g(em_time_constant(m, shipped))} | {_g(em_time_constant(m, small))} | s |",
        f"| acceleration at the current limit, 2 n KN I_lim / (P m) | "
        f"{_g(peak_acceleration(m, p, shipped))} | {_g(peak_acceleration(m, p, small))} "
        "| m/s² |",
    ]
    return "\n".join(rows) + "\n"


def render_doc(current: str) -> str:
    """``current`` (the doc's text) with the block between the markers replaced.

    Raises ValueError when the markers are missing or out of order."""
    start, end = current.find(START), current.find(END)
    if start < 0 or end < start:
        raise ValueError(f"the doc needs the markers {START} and {END}, in that order")
    return current[:start + len(START)] + "\n" + render_block() + current[end:]


def _yaml_text() -> str:
    lines = []
    for section, values in scenario_values().items():
        body = ", ".join(f"{k}: {v}" for k, v in values.items())
        lines.append(f"{section}: {{{body}}}")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--doc", type=Path, default=DOC_PATH,
                        help="the doc to write (default: %(default)s)")
    parser.add_argument("--check", action="store_true",
                        help="write nothing; exit 1 if the doc differs from what it would be")
    parser.add_argument("--yaml", action="store_true",
                        help="print the scenario values (rounded as the scenarios hold them)")
    args = parser.parse_args(argv)
    if args.yaml:
        sys.stdout.write(_yaml_text())
        return 0
    current = args.doc.read_text()
    text = render_doc(current)
    if args.check:
        if text != current:
            print(f"{args.doc} is out of date: run python tools/datasheet_robot.py",
                  file=sys.stderr)
            return 1
        print(f"{args.doc} is up to date")
        return 0
    args.doc.write_text(text)
    print(f"wrote {args.doc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
