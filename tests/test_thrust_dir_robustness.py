"""The real-time and robustness study of the thrust-direction controller
(quadftc_pyomo/studies/thrust_dir_robustness.py, docs/thrust_direction.md): its scenarios,
its counts and the sections it writes. The flights themselves are not flown here."""

from __future__ import annotations

import pandas as pd
import pytest

from quadftc_pyomo.studies import thrust_dir_robustness as tdr


def test_each_perturbation_changes_only_what_it_names():
    base = {c: tdr.flight_scenario("r1a03", c, "none") for c in tdr.CONTROLLERS}
    assert base["thrust_dir"].controller.kind == "thrust_dir"
    assert base["paper"].controller.kind == "paper"
    assert all(sc.controller.solver == "sqp" for sc in base.values())
    assert base["thrust_dir"].controller.thrust_dir.alpha_offset == 0.0  # the default
    up = tdr.flight_scenario("r1a03", "thrust_dir", "alpha +0.02")
    assert up.controller.thrust_dir.alpha_offset == pytest.approx(0.02)
    down = tdr.flight_scenario("r1a03", "thrust_dir", "alpha -0.02")
    assert down.controller.thrust_dir.alpha_offset == pytest.approx(-0.02)
    assert tdr.flight_scenario("r1a03", "paper", "alpha +0.02") == base["paper"]
    lag = tdr.flight_scenario("r2a05", "paper", "lag 30 ms")
    assert lag.vehicle.tau_m == pytest.approx(0.03) and lag.controller.rotor_model == "lag"
    assert lag.controller.tau_m == pytest.approx(0.03) and lag.controller.healthy.horizon == 10
    diag = tdr.flight_scenario("r2a05", "thrust_dir", tdr.DIAGNOSTIC)
    assert diag.controller.thrust_dir.horizon == tdr.LONG_HORIZON != 10
    assert diag.vehicle.tau_m == pytest.approx(0.03)
    assert tdr.flight_scenario("r2a05", "paper", tdr.DIAGNOSTIC) == lag
    noisy = tdr.flight_scenario("r1a03", "thrust_dir", "sensor noise")
    assert noisy.noise.gyro_std == tdr.SENSOR_NOISE["gyro_std"]
    assert noisy.noise.attitude_std == tdr.SENSOR_NOISE["attitude_std"]
    assert noisy.noise.gyro_range == base["thrust_dir"].noise.gyro_range  # the range kept
    assert noisy.rates.fdi_hz == tdr.NOISE_FDI_HZ
    assert noisy.faults == base["thrust_dir"].faults


def test_events_after_isolation_counts_those_after_the_first_detection_of_the_fault():
    dets = [{"t": 0.5}, {"t": 1.12}, {"t": 1.3}, {"t": 2.0}]
    assert tdr.events_after_isolation(dets, 1.1) == 2  # the 0.5 s one is a false alarm
    assert tdr.events_after_isolation(dets[:2], 1.1) == 0
    assert tdr.events_after_isolation([], 1.1) == 0


def _timing(flight: str, p99: float) -> dict:
    return {"flight": flight, "n": 100, "median_ms": 0.5, "p95_ms": 1.0, "p99_ms": p99,
            "max_ms": 9.0, "period_ms": 2.0, "over_period": 0.03, "cpu_median_ms": 0.4,
            "cpu_p95_ms": 0.8, "cpu_p99_ms": 1.2, "cpu_max_ms": 3.0}  # fmt: skip


def test_the_real_time_verdict_says_by_how_much_p99_exceeds_the_period():
    assert "within the period" in tdr.verdict_text([_timing("a", 1.5), _timing("b", 2.0)])
    text = tdr.verdict_text([_timing("a", 1.5), _timing("b", 7.0)])
    assert "not within the period" in text and "1 of 2" in text and "3.5 times" in text
    assert "CPU-time p99 is within the period on every flight" in text
    cpu_over = dict(_timing("b", 7.0), cpu_p99_ms=2.5)
    assert "CPU-time p99 is over the period too on b" in tdr.verdict_text([cpu_over])


def test_cpu_stats_of_the_fault_steps():
    st = tdr.cpu_stats([float(k) for k in range(1, 101)])
    assert st["cpu_median_ms"] == 50.5 and st["cpu_max_ms"] == 100.0
    assert 99.0 < st["cpu_p99_ms"] < 100.0


def _row(flight, controller, pert, events, verdict="kept") -> dict:
    return {"flight": flight, "controller": controller, "perturbation": pert,
            "verdict": verdict, "t_lost_s": 1.5 if verdict == "lost" else None,
            "rms_after_fault_m": 0.012, "events_after_isolation": events,
            "fallbacks": 0}  # fmt: skip


def test_sections_go_between_their_markers_with_the_extra_events(tmp_path):
    rows = pd.DataFrame([_row("r1a03", "paper", "none", 3),
                         _row("r1a03", "thrust_dir", "none", 5, "lost")])  # fmt: skip
    rob = tdr.robustness_section(rows)
    assert "| r1a03 | none | kept | 1.2 | 3 | lost at 1.50 s | 1.2 | 5 | +2 | 0 |" in rob
    ref = {"label": "before", "load_1min": 4.0, "time_s": 5.0, "loop_s": 0.7,
           "median_ms": 0.25, "p95_ms": 0.5, "p99_ms": 4.0, "max_ms": 8.0}  # fmt: skip
    timing = tdr.timing_section([_timing("r1a03", 6.0)], [ref], "cpu, 2 cores")
    assert "| r1a03 | 100 | 2.00 | 0.50 | 1.00 | 6.00 | 9.00 | 3.0 | 2.0 | 1.5 | 3.0 % |" in timing
    assert "| r1a03 | 0.40 | 0.80 | 1.20 | 3.00 | 0.6 |" in timing
    doc = tmp_path / "page.md"
    doc.write_text("# page\n\n" + "\n".join(tdr.MARKS["timing"]) + "\n\n"
                   + "\n".join(tdr.MARKS["robustness"]) + "\n\n## Limits\n")
    tdr.write_sections(doc, timing, rob)
    text = doc.read_text()
    assert text.startswith("# page\n") and text.endswith("## Limits\n")
    assert "## Real time" in text and "## Robustness" in text
    tdr.write_sections(doc, timing, rob)  # again: the same page
    assert doc.read_text() == text


def test_the_page_carries_the_markers_of_both_sections():
    text = tdr.DOC.read_text()
    for begin, end in tdr.MARKS.values():
        assert text.index(begin) < text.index(end)


def test_the_robustness_summary_counts_kept_flights_and_names_extra_events():
    rows = pd.DataFrame([_row("r1a03", "paper", "none", 3),
                         _row("r1a03", "thrust_dir", "none", 9),
                         _row("r1a03", "paper", "sensor noise", 1, "lost"),
                         _row("r1a03", "thrust_dir", "sensor noise", 4),
                         _row("r1a03", "paper", "lag 30 ms", 5, "lost"),
                         _row("r1a03", "thrust_dir", "lag 30 ms", 0, "lost")])  # fmt: skip
    text = tdr.robustness_text(rows)
    assert "keeps 1 of 2 flights, the paper's scheme 0" in text  # "none" is not counted
    assert "r1a03 sensor noise (4 against 1)" in text and "lag" not in text


def test_a_page_without_the_markers_is_refused(tmp_path):
    doc = tmp_path / "page.md"
    doc.write_text("# page\n" + tdr.MARKS["timing"][0] + "\n")
    with pytest.raises(RuntimeError, match="timing"):
        tdr.write_sections(doc, "t", "r")
