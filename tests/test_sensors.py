"""The measurement model: per-channel white noise and bias, each channel its own seeded stream."""

from types import SimpleNamespace

import numpy as np
import pytest

from quadftc_pyomo.physics import state as S
from quadftc_pyomo.physics.sensors import CHANNELS, Sensor
from quadftc_pyomo.spec.config import NoiseSettings

X = S.make_state(pos=np.array([1.0, -2.0, 3.0]), vel=np.array([0.1, 0.2, -0.3]),
                 eta=np.array([0.05, -0.02, 0.7]), omega=np.array([0.1, -0.2, 0.3]))


def _noise(**kw):
    base = {f"{c}_{k}": 0.0 for c in CHANNELS for k in ("std", "bias_std")}
    return SimpleNamespace(seed=kw.pop("seed", 11), **{**base, **kw})


def test_exact_sensor_returns_the_state():
    m = Sensor(NoiseSettings()).measure(0.0, X, fdi=True)
    np.testing.assert_array_equal(m.state(), X)
    assert m.omega_fdi is None


def test_gyro_draws_are_todays_and_do_not_move_when_channels_are_added():
    # today's gyro stream is default_rng(seed); other channels draw from streams of their own
    alone = Sensor(_noise(gyro_std=0.01))
    crowded = Sensor(_noise(gyro_std=0.01, attitude_std=0.01, position_std=0.05,
                            velocity_std=0.02, gyro_bias_std=0.0, position_bias_std=0.1))
    rng = np.random.default_rng(11)
    for _ in range(5):
        a = alone.measure(0.0, X, fdi=True, attitude=True, position=True)
        b = crowded.measure(0.0, X, fdi=True, attitude=True, position=True)
        np.testing.assert_array_equal(a.omega_fdi, S.omega(X) + rng.normal(0, 0.01, 3))
        np.testing.assert_array_equal(a.omega, S.omega(X) + rng.normal(0, 0.01, 3))
        np.testing.assert_array_equal(a.omega, b.omega)
        np.testing.assert_array_equal(a.omega_fdi, b.omega_fdi)
        assert not np.array_equal(b.pos, S.pos(X))


@pytest.mark.parametrize("channel", list(CHANNELS))
def test_each_channel_has_its_std_and_a_constant_bias(channel):
    sl = CHANNELS[channel][0]
    sensor = Sensor(_noise(**{f"{channel}_std": 0.02, f"{channel}_bias_std": 0.5}))
    reads = []
    for _ in range(4000):
        m = sensor.measure(0.0, X, attitude=True, position=True)
        reads.append(m.state()[sl] - X[sl])
    err = np.array(reads)
    # the bias alone: the same offset at every read, drawn once per run from its own stream
    only_bias = Sensor(_noise(**{f"{channel}_bias_std": 0.5}))
    offsets = np.array([only_bias.measure(0.0, X).state()[sl] - X[sl] for _ in range(5)])
    b = offsets[0]
    assert np.all(offsets == b) and np.all(np.abs(b) > 1e-3) and np.all(np.abs(b) < 4 * 0.5)
    # with white noise on top, the same bias (own stream) plus zero-mean noise of std 0.02
    se = 0.02 / np.sqrt(len(reads))
    np.testing.assert_allclose(err.mean(axis=0), b, atol=4 * se)
    np.testing.assert_allclose(err.std(axis=0), 0.02, rtol=0.06)  # 4000 samples: ~1 % s.e.
    # the other channels stay exact
    others = np.delete(np.arange(12), np.arange(12)[sl])
    np.testing.assert_array_equal(m.state()[others], X[others])


def test_a_channel_is_drawn_only_when_its_block_reads():
    sensor = Sensor(_noise(position_std=0.1, attitude_std=0.1))
    quiet = sensor.measure(0.0, X, attitude=False, position=False)
    np.testing.assert_array_equal(quiet.state(), X)
    # the skipped reads did not consume draws: the next read is the stream's first
    ref = Sensor(_noise(position_std=0.1, attitude_std=0.1))
    np.testing.assert_array_equal(sensor.measure(0.0, X).pos, ref.measure(0.0, X).pos)


def test_same_seed_same_draws_other_seed_other_draws():
    a = Sensor(_noise(attitude_std=0.1, seed=3)).measure(0.0, X).eta
    b = Sensor(_noise(attitude_std=0.1, seed=3)).measure(0.0, X).eta
    c = Sensor(_noise(attitude_std=0.1, seed=4)).measure(0.0, X).eta
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
