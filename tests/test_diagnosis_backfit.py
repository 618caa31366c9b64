"""The single-run diagnosis's backfitting pass over the road shape (``diagnose._backfit``)."""

import importlib

import numpy as np
import pytest

from freqscoot.diagnosis import diagnose
from freqscoot.diagnosis.generator import one_scooter_rides

PATH = "tires.damping_front_Ns_m"
D = importlib.import_module("freqscoot.diagnosis.diagnose")


@pytest.fixture(scope="module")
def ride():
    """A 15 km/h own-model ride whose road runs beyond the band, diagnosed with the front-tire
    damping twice the truth (and the model's λ_min = 0.1 m): (run, config, truth [N·s/m])."""
    r = one_scooter_rides(41, (15.0,), ("A",))[0]
    return r.run, r.config.replace(**{PATH: 2 * r.config[PATH]}), float(r.config[PATH])


def _result(run, cfg):
    d = diagnose(run, cfg, intervals=False)
    cal = next(e for e in d.extensions if e["cause"] == "damping_mismatch")["parameters"][PATH]
    return d, cal


def test_backfitted_road_end_lowers_the_misfit_and_frees_the_damping(ride, monkeypatch):
    run, cfg, truth = ride
    d, cal = _result(run, cfg)
    with monkeypatch.context() as m:
        m.setattr(D, "BACKFIT_CAUSES", ())
        greedy, cal_greedy = _result(run, cfg)
    cut = next(f for f in d.findings if f["cause"] == "road_cutoff")
    assert cut["evidence"]["backfitted"] is True
    assert all(f["evidence"]["backfitted"] is False for f in greedy.findings)
    # The pass keeps a refit only where it lowers the misfit; the damping fitted after it is nearer the truth.
    assert d.context.chi2(d.state_after) < greedy.context.chi2(greedy.state_after)
    assert abs(np.log(cal / truth)) < abs(np.log(cal_greedy / truth)), (cal, cal_greedy, truth)
    # The finding's parameters are the final model's road end.
    lam = next(e for e in d.extensions if e["cause"] == "road_cutoff")["parameters"]["lambda_min_m"]
    assert lam == d.state_after.lambda_min_m
