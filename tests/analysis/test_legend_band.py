"""The figures' "converged" legend names the band the summary judged by, not always 1%."""

from types import SimpleNamespace

from mission.analysis.style import encoding_handles, judged_band


def _labels(band):
    return [h.get_label() for h in encoding_handles([], band=band)]


def test_still_air_is_judged_at_one_percent():
    assert judged_band(SimpleNamespace(wind=None)) == 0.01
    assert "converged (1% band)" in _labels(0.01)


def test_turbulence_widens_the_band_in_the_legend():
    moderate = SimpleNamespace(wind=SimpleNamespace(turbulence="moderate"))
    assert judged_band(moderate) == 0.10
    assert "converged (10% band)" in _labels(judged_band(moderate))
