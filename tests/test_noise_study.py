"""Gyro-noise study: how its table is read, and that it regenerates (slow)."""

from pathlib import Path

import pandas as pd
import pytest

from quadftc_pyomo.spec.scenario import load_scenario
from quadftc_pyomo.studies.noise_study import (
    COLUMNS,
    clean_limits,
    run_study,
    study_csv,
    study_markdown,
)

ROOT = Path(__file__).resolve().parent.parent


def _row(std, hz, **kw):
    base = dict(gyro_std_rad_s=std, fdi_hz=hz, outcome="completed", false_alarms=0, events=2,
                unisolated=0, first_delay_s=0.25, first_rotor=4, first_alpha=0.66,
                change_delay_s=0.001, change_alpha=0.68, rms_cm=1.5)
    base.update(kw)
    return base


def test_clean_limit_is_the_largest_noise_without_any_fault_of_the_fdi():
    df = pd.DataFrame([
        _row(0.0, 1000.0), _row(1e-3, 1000.0, events=13),           # chatter: not clean
        _row(0.0, 100.0), _row(1e-3, 100.0), _row(5e-3, 100.0, first_alpha=0.68),  # off
    ], columns=list(COLUMNS))
    assert clean_limits(df) == {100.0: 1e-3, 1000.0: 0.0}
    df2 = pd.DataFrame([_row(0.0, 1000.0, false_alarms=1)], columns=list(COLUMNS))
    assert clean_limits(df2) == {1000.0: None}
    md = study_markdown(df, "scenarios/x.yaml")
    assert "up to a gyro noise of 0.001 rad/s" in md and "| 13 |" in md


@pytest.mark.slow
def test_committed_noise_study_regenerates():
    # guards against change: a fresh study reproduces results/noise_study.csv
    df = run_study(load_scenario(ROOT / "scenarios" / "alpha_change.yaml"))
    assert study_csv(df) == (ROOT / "results" / "noise_study.csv").read_text()
