"""The split-half check (freqscoot.diagnosis.acceptance.holdout_gain).

A candidate without ``refit`` is fitted on half A by its cause afresh (detector included);
one with ``refit`` has its detected structure refitted on A without the detector, and the
check is the misfit drop that fit buys on half B. Stub halves make the arithmetic exact.
"""

from types import SimpleNamespace

import numpy as np

from freqscoot.diagnosis import acceptance
from freqscoot.diagnosis.causes.base import Candidate


class _Half:
    """A half whose misfit is the state's ``chi`` and whose level fit changes nothing."""

    def __init__(self, name):
        self.name = name

    def fit_level(self, state):
        return state

    def chi2(self, state):
        return state.chi


def _cand(chi, refit=None):
    return Candidate("stub_cause", "stub", SimpleNamespace(chi=chi), {}, (), None, 1, {}, refit)


def test_without_refit_the_cause_runs_afresh_on_half_a(monkeypatch):
    seen = []
    monkeypatch.setitem(acceptance.CAUSES, "stub_cause", lambda ctx, st: seen.append(ctx.name) or None)
    A, B = _Half("A"), _Half("B")
    assert acceptance.holdout_gain(_cand(1.0), (A, B), SimpleNamespace(chi=10.0)) == -np.inf
    assert seen == ["A"]


def test_refit_is_used_on_half_a_and_judged_on_half_b(monkeypatch):
    monkeypatch.setitem(acceptance.CAUSES, "stub_cause", lambda ctx, st: (_ for _ in ()).throw(AssertionError))
    calls = []

    def refit(ctx, st):
        calls.append(ctx.name)
        return _cand(st.chi - 3.5)

    A, B = _Half("A"), _Half("B")
    assert acceptance.holdout_gain(_cand(1.0, refit), (A, B), SimpleNamespace(chi=10.0)) == 3.5
    assert calls == ["A"]
    # A refit that cannot be made on the half fails the check.
    assert acceptance.holdout_gain(_cand(1.0, lambda c, s: None), (A, B), SimpleNamespace(chi=10.0)) == -np.inf


def test_no_halves_no_check():
    assert acceptance.holdout_gain(_cand(1.0), None, SimpleNamespace(chi=10.0)) is None


def test_a_change_within_rounding_is_no_gain_and_is_not_accepted(monkeypatch):
    # A refit on half A that leaves the model as it was differs from it on half B by float64
    # rounding only (a real parked session: +4.5e-13, four ulps of a misfit of ~1e3, was taken for a gain);
    # that is 0.0, which best_candidate's "must lower the misfit" refuses. A real gain stays.
    chi_b = 1.0e3
    tiny = 4.5e-13
    A, B = _Half("A"), _Half("B")
    same = _cand(1.0, lambda c, s: _cand(s.chi - tiny))
    assert acceptance.holdout_gain(same, (A, B), SimpleNamespace(chi=chi_b)) == 0.0
    one_bin = _cand(1.0, lambda c, s: _cand(s.chi - 1.0))
    assert acceptance.holdout_gain(one_bin, (A, B), SimpleNamespace(chi=chi_b)) == 1.0


def test_a_piece_too_short_for_a_window_does_not_move_the_split():
    # The pooled Welch skips a gap-free piece shorter than one window, so the halves must split the
    # data it uses: a record with such a piece in front has the same halves as the record without it
    # (the CLI's read drops those pieces, the Python API's default read keeps them).
    from freqscoot.diagnosis.acceptance import Record, halves

    fs, n, short = 200.0, 24000, 300            # a window at 0.5 Hz is 400 samples
    x = np.random.default_rng(5).standard_normal(n)
    with_piece = Record({"deck": x}, fs, segments=((0, short), (short, n)))
    without = Record({"deck": x[short:]}, fs, segments=((0, n - short),))
    a = halves(with_piece, (1.0, 80.0), 0.5, {})
    b = halves(without, (1.0, 80.0), 0.5, {})
    for ha, hb in zip(a, b):
        np.testing.assert_array_equal(ha.spectra.psd, hb.spectra.psd)


def test_split_robustness_repeats_the_check_at_the_other_splits(monkeypatch):
    # Robust: the extension refitted on the first part lowers the rest's misfit at every other split.
    monkeypatch.setitem(acceptance.CAUSES, "stub_cause", lambda ctx, st: (_ for _ in ()).throw(AssertionError))
    drops = {"A1": 2.0, "A2": -0.5}

    def refit(ctx, st):
        return _cand(st.chi - drops[ctx.name])

    state = SimpleNamespace(chi=10.0)
    both = {0.4: (_Half("A1"), _Half("B1")), 0.6: (_Half("A1"), _Half("B2"))}
    r = acceptance.split_robustness(_cand(1.0, refit), both, state)
    assert r == {"holdout_delta_chi2_other_splits": {"0.4": 2.0, "0.6": 2.0}, "split_robust": True}
    one_fails = {0.4: (_Half("A1"), _Half("B1")), 0.6: (_Half("A2"), _Half("B2"))}
    r = acceptance.split_robustness(_cand(1.0, refit), one_fails, state)
    assert r["split_robust"] is False and r["holdout_delta_chi2_other_splits"]["0.6"] == -0.5
    # Where the cause finds nothing on the first part the check fails there; no split at all: None.
    nothing = _cand(1.0, lambda c, s: None)
    assert acceptance.split_robustness(nothing, both, state)["split_robust"] is False
    assert acceptance.split_robustness(nothing, {0.4: None, 0.6: None}, state)["split_robust"] is None
    assert acceptance.OTHER_SPLITS == (0.4, 0.6)


def test_halves_at_a_fraction_split_the_used_data_there():
    from freqscoot.diagnosis.acceptance import Record, _middle

    assert _middle(((0, 1000),), 1000, 100) == 500
    assert _middle(((0, 1000),), 1000, 100, 0.4) == 400
    # A piece too short for a window is not counted: 40 % of the 1000 used samples after it.
    assert _middle(((0, 50), (50, 1050)), 1050, 100, 0.4) == 450
    fs, n = 200.0, 24000
    x = np.random.default_rng(6).standard_normal(n)
    a, b = acceptance.halves(Record({"deck": x}, fs), (1.0, 80.0), 0.5, {}, fraction=0.4)
    assert (a.record.channels["deck"].size, b.record.channels["deck"].size) == (9600, 14400)


def test_summary_says_a_finding_is_marginal_only_when_it_is():
    from freqscoot.diagnosis.report import finding_summary

    ex = {"parameters": {"waviness": 2.3}}

    def fd(robust):
        return {"cause": "road_waviness", "description": "d", "evidence": {
            "split_robust": robust, "holdout_delta_chi2_other_splits": {"0.4": 3.0, "0.6": -1.0}}}

    assert "marginal: not confirmed when the record is split at 40% or 60%" in finding_summary(fd(False), ex)
    assert "marginal" not in finding_summary(fd(True), ex) and "marginal" not in finding_summary(fd(None), ex)


def test_an_added_mode_passes_the_split_half_check_only_as_the_mode_found(monkeypatch):
    """The split-half check of ``unmodelled_mode`` runs the detector on half A afresh, and what it
    finds counts only if it is the record's mode (within the ±10 % a fit may move): before, half A
    could offer another peak whose mode then "generalised" in the finding's place (own-model seed 2,
    30 s: a 64.9 Hz finding passed on a 75.0 Hz mode of half A). Own-model seed 2 (60 s), with the
    detector on half A stubbed to find a mode 20 % or 5 % away."""
    import dataclasses

    from freqscoot.diagnosis.causes import modes
    from freqscoot.diagnosis.generator import hidden_effect_run
    from freqscoot.diagnosis.road_level import Context, operating_config
    from freqscoot.diagnosis.spectra import BAND_HZ, RESOLUTION_HZ, measured_spectra

    sr = hidden_effect_run(2, "unmodelled_mode")
    cache = {}
    ctx = Context(measured_spectra(sr.run.channels, sr.run.sample_rate_hz, band=BAND_HZ, resolution_hz=RESOLUTION_HZ),
                  cache, sr.run, acceptance.speed_ratios(sr.run))
    state = ctx.fit_level(ctx.initial_state(operating_config(sr.config, sr.run)))
    cand = modes.fit_unmodelled_mode(ctx, state)
    assert cand is not None and abs(cand.frequency_hz / sr.truth[0]["frequency_hz"] - 1) < 0.05
    halves = acceptance.halves(sr.run, BAND_HZ, RESOLUTION_HZ, cache)
    a = halves[0]
    for ratio, same in ((1.20, False), (1 / 1.20, False), (1.05, True)):
        other = dataclasses.replace(cand, frequency_hz=cand.frequency_hz * ratio)
        monkeypatch.setattr(modes, "fit_unmodelled_mode", lambda c, st, other=other: other)
        got = cand.refit(a, a.fit_level(state))
        assert (got is other) if same else (got is None), ratio
        if not same:
            assert acceptance.holdout_gain(cand, halves, state) == -np.inf
