"""The sensing chain's math (nh_mj.core.sense_chain) against what it must be: encoder
speeds within one count per window of the true mean speed (the quantisation bound), and
the sensed current's statistics (gain, offset, noise, ADC step, filter) as declared."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nh_mj.core.sense_chain import CurrentSensor, CurrentSensorBank, EncoderBank, Encoders

T = 1e-3
GEAR = np.array([[5.0], [6.0]])


@pytest.mark.parametrize("enc", [Encoders(cpr=64), Encoders(cpr=500, window=4),
                                 Encoders(cpr=2048, shaft="wheel", window=2)],
                         ids=["motor-64", "motor-500-w4", "wheel-2048-w2"])
def test_encoder_speed_is_within_one_count_per_window(enc):
    """Wheels at constant speeds (1.3 and −0.7 rad/s, an irrational phase): after the
    first window, |ω̂ − ω| <= one count per window, c = 2π/(cpr·w·T) × (gear on the
    wheel), and the error reaches at least a third of it (the quantisation is there).
    No bias: the differences telescope, so the errors sum to at most w counts' worth,
    w·c, and their mean is within w·c/len. Motor-shaft speed = gear × wheel speed."""
    bank = EncoderBank([enc], GEAR.repeat(1, axis=1), np.array([T]))
    wheel = np.array([[1.3], [-0.7]])
    errors = []
    for k in range(3000):
        angle = wheel * k * T + np.array([[0.1234], [2.71]])
        speed = bank.measure(angle, np.zeros((2, 1)))
        if k >= enc.window:
            errors.append(speed[:, 0] - (GEAR * wheel)[:, 0])
    errors = np.array(errors)
    count = 2 * math.pi / (enc.cpr * enc.window * T) * (GEAR[:, 0] if enc.shaft == "wheel"
                                                         else np.ones(2))
    assert np.all(np.abs(errors) <= count * (1 + 1e-9))
    assert np.all(np.abs(errors).max(axis=0) >= count / 3)
    assert np.all(np.abs(errors.mean(axis=0)) <= enc.window * count / len(errors) * (1 + 1e-9))


def test_robots_without_encoders_see_the_true_speed_and_counts_are_floors():
    bank = EncoderBank([None, Encoders(cpr=100)], GEAR.repeat(2, axis=1), np.full(2, T))
    omega = np.array([[3.0, 9.9], [4.0, 9.9]])
    angle = np.array([[0.5, 0.5], [1.0, -1.0]])
    speed = bank.measure(angle, omega)
    np.testing.assert_array_equal(speed[:, 0], omega[:, 0])
    assert speed[0, 1] == 0.0  # the first sample: no difference yet
    np.testing.assert_array_equal(bank.counts[:, 1],
                                  np.floor(angle[:, 1] * GEAR[:, 0] * 100 / (2 * math.pi)))


def test_current_sensor_statistics_are_the_declared_ones():
    """A constant 3 A and −1 A through sensors with gain error 2 %, offset 0.1 A and
    noise 0.05 A: over 20,000 samples the mean is (1 + g) I + offset within 4 standard
    errors (σ/√n) and the standard deviation σ within 4 of its standard errors
    (σ/√(2n)). With a 10-bit ADC over ±20 A (step 39 mA) every reading is a multiple of
    the step, within half a step plus the noise of the exact value."""
    n = 20000
    current = np.array([[3.0], [-1.0]])
    plain = CurrentSensorBank([CurrentSensor(gain_error=0.02, offset=0.1, noise=0.05,
                                             seed=4)], np.array([T]))
    samples = np.array([plain.measure(current)[:, 0] for _ in range(n)])
    expected = 1.02 * current[:, 0] + 0.1
    assert np.all(np.abs(samples.mean(axis=0) - expected) <= 4 * 0.05 / math.sqrt(n))
    assert np.all(np.abs(samples.std(axis=0) - 0.05) <= 4 * 0.05 / math.sqrt(2 * n))
    adc = CurrentSensorBank([CurrentSensor(bits=10, full_scale=20.0)], np.array([T]))
    step = 40.0 / 2**10
    got = adc.measure(np.array([[3.01], [-19.99]]))[:, 0]
    np.testing.assert_allclose(got / step, np.round(got / step), atol=1e-9)
    np.testing.assert_array_equal(got, np.round(np.array([3.01, -19.99]) / step) * step)


def test_current_sensor_filter_is_a_first_order_lag():
    """A step from 0 to 1 A through a 50 Hz first-order filter sampled at 1 kHz: the
    reading after k samples is 1 − (1 − α)^k with α = 1 − e^(−2π·50·T), the exact
    discretisation of a lag whose time constant is 1/(2π·50) s."""
    sensor = CurrentSensorBank([CurrentSensor(cutoff=50.0)], np.array([T]))
    sensor.measure(np.zeros((2, 1)))
    alpha = 1.0 - math.exp(-2 * math.pi * 50.0 * T)
    for k in range(1, 60):
        got = sensor.measure(np.ones((2, 1)))[:, 0]
        np.testing.assert_allclose(got, 1.0 - (1.0 - alpha) ** k, rtol=1e-12)
