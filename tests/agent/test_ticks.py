"""The agent's tick rule (mission.agent.ticks): every period gets a tick whatever the phase of a
20 Hz stream on a 50 Hz physics grid (samples 40 and 60 ms apart), faster telemetry still gives
one tick a period, and a real gap is counted as skipped ticks."""

from hypothesis import given
from hypothesis import strategies as st

from mission.agent.ticks import next_tick

RATE = 20.0


def _ran(times):
    """(tick, sample time) of every sample that ran a tick, in order."""
    prev, prev_t, ran = None, None, []
    for t in times:
        k = next_tick(prev, prev_t, t, RATE)
        if k is not None:
            ran.append((k, t))
            prev, prev_t = k, t
    return ran


def _run(times):
    return [k for k, _ in _ran(times)]


def test_the_stream_phase_that_used_to_halve_the_control_rate_runs_every_tick():
    # Seen in a swarm run: GLOBAL_POSITION_INT at x.039, x.079, x.139, x.179 ... (vehicle seconds)
    times = [20.0 + 0.1 * n + d for n in range(50) for d in (0.039, 0.079)]
    ran = _run(times)
    assert len(ran) == len(times) and ran == list(range(ran[0], ran[0] + len(ran)))


@given(st.integers(0, 19), st.sampled_from([(0.04, 0.06), (0.06, 0.04), (0.05, 0.05)]))
def test_any_phase_of_a_20_hz_stream_on_a_50_hz_grid_runs_one_tick_per_period(offset_ms, spacing):
    t, times = 10.0 + offset_ms / 1000.0, []
    for n in range(200):
        times.append(round(t, 6))
        t += spacing[n % 2]
    ran = _run(times)
    assert ran == list(range(ran[0], ran[0] + len(ran))) and len(ran) == len(times)


@given(st.integers(0, 9))
def test_faster_telemetry_gives_one_tick_a_period_never_more_than_half_a_period_early(offset_ms):
    times = [5.0 + offset_ms / 1000.0 + 0.01 * n for n in range(1000)]  # 100 Hz
    pairs = _ran(times)
    assert all(k / RATE - t <= 0.5 / RATE + 1e-9 for k, t in pairs)  # at most half a period before its grid time
    ran = [k for k, _ in pairs]
    assert ran == list(range(ran[0], ran[0] + len(ran)))
    assert abs(len(ran) - 10.0 * RATE) <= 1


def test_twice_the_control_rate_runs_the_grid_samples_as_before():
    times = [0.025 * n for n in range(40)]
    ran_at = [t for _, t in _ran(times)]
    assert ran_at == [0.05 * n for n in range(20)] or ran_at == times[::2]


def test_a_telemetry_gap_skips_the_ticks_in_it():
    assert next_tick(100, 100 / RATE, (103 + 0.1) / RATE, RATE) == 103  # ticks 101 and 102 had no sample
