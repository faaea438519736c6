"""The §3b page's row bookkeeping (scripts/_attitude_page.py), on synthetic rows.

A row started from the Kalman filter must count as one (a review found the reverting Kalman row
counted among the rows without the filter); the references and the filter's probes are never a
target's best; an in-sample reference sits in the table of the pair that scores its flight.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

from aerostat_uav.attitude_skill import (ALL, IN_SAMPLE, KALMAN_PROBES, MOCAP_START, REFERENCES, REVERTING_KALMAN, VARIANTS,
                                         WINDOW_MEAN)

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


@pytest.fixture(scope="module")
def page():
    sys.path.insert(0, str(SCRIPTS))
    try:
        spec = importlib.util.spec_from_file_location("_attitude_page", SCRIPTS / "_attitude_page.py")
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        return mod
    finally:
        sys.path.remove(str(SCRIPTS))


def _row(model, skill, fitted_on="A", pair=None, channel="roll_deg", horizon=0.5):
    return {"model": model, "fitted_on": fitted_on, "pair": pair or fitted_on, "scored_on": "B",
            "horizon_s": horizon, "channel": channel, "skill": skill, "rmse": 1.0, "rmse_hold": 1.0, "windows": 10}


def test_every_row_started_from_the_filter_counts_as_a_kalman_row(page):
    started = {m for m in VARIANTS if "Kalman" in m} - set(KALMAN_PROBES)
    assert started == set(page.KALMAN_STARTED)
    assert REVERTING_KALMAN in page.KALMAN_STARTED


def test_references_and_probes_are_never_a_targets_best(page):
    rows = [_row(ALL, 0.1), _row(WINDOW_MEAN, 0.9), _row(IN_SAMPLE, 0.8, fitted_on="B", pair="A"),
            _row(MOCAP_START, 0.85), _row(KALMAN_PROBES[0], 0.7)]
    assert page.best_cells({"rows": rows}, ["A"])[("A", "roll_deg", 0.5)] == (0.1, ALL)
    assert set(REFERENCES) == {MOCAP_START, IN_SAMPLE, WINDOW_MEAN}


def test_an_in_sample_reference_sits_with_the_pair_that_scores_its_flight(page):
    cell = page.skill_cells([_row(IN_SAMPLE, 0.3, fitted_on="B", pair="A")])
    assert cell == {("A", IN_SAMPLE, "roll_deg", 0.5): 0.3}
