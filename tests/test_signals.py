"""Signal timing rules (thesis Algorithm 8) and transition strings; pure Python, no SUMO."""

from __future__ import annotations

import pytest

from sb3_tsc.env.signals import SignalTiming, StageTimer, transition_states
from sb3_tsc.errors import ConfigError

# -- StageTimer ------------------------------------------------------------------------------------


def _step(timer: StageTimer, request: int, dt: float = 5.0) -> tuple[int, bool]:
    """One control step the way the environment runs it: decide, then commit."""
    target = timer.decide(request)
    switched = timer.commit(target, dt)
    return target, switched


def test_defaults_are_the_thesis_values():
    t = SignalTiming()
    assert (t.control_step_s, t.yellow_s, t.all_red_s, t.min_green_s, t.max_green_s) == (5.0, 3.0, 0.0, 10.0, 60.0)
    assert t.transition_s == 3.0


def test_fresh_timer_starts_at_initial_stage_with_zero_elapsed():
    timer = StageTimer(2, SignalTiming())
    assert timer.stage == 0
    assert timer.elapsed_s == 0.0
    assert StageTimer(3, SignalTiming(), initial_stage=2).stage == 2


def test_switch_request_ignored_before_min_green_and_honoured_at_min_green():
    timer = StageTimer(2, SignalTiming())
    # first step: the initial stage runs 5 s (Algorithm 8: "activate an initial stage for 5s")
    assert _step(timer, 0) == (0, False)
    assert timer.elapsed_s == 5.0
    # elapsed 5 < 10: a request for stage 1 is ignored
    assert timer.can_switch is False
    assert timer.decide(1) == 0
    assert timer.commit(0, 5.0) is False
    assert timer.stage == 0
    assert timer.elapsed_s == 10.0
    # elapsed 10 >= 10: honoured
    assert timer.can_switch is True
    assert timer.decide(1) == 1
    assert timer.commit(1, 5.0) is True
    assert timer.stage == 1
    # the timer restarts at the switch and counts the step just committed
    assert timer.elapsed_s == 5.0
    # and the new stage is again protected by the minimum green
    assert timer.decide(0) == 1


def test_keeping_a_stage_is_allowed_until_max_green_then_forced_switch():
    timer = StageTimer(2, SignalTiming())
    for k in range(1, 12):  # 11 steps: 55 s
        assert _step(timer, 0) == (0, False)
        assert timer.elapsed_s == 5.0 * k
    assert timer.elapsed_s == 55.0
    assert timer.must_switch is False
    assert timer.decide(0) == 0  # 55 < 60: keeping is still allowed
    assert _step(timer, 0) == (0, False)  # 12th step
    assert timer.elapsed_s == 60.0
    assert timer.must_switch is True
    # asking to keep stage 0 at 60 s is overridden: the light moves on to stage 1
    assert timer.decide(0) == 1
    assert timer.commit(1, 5.0) is True
    assert timer.stage == 1
    assert timer.elapsed_s == 5.0
    assert timer.must_switch is False


def test_request_for_other_stage_at_max_green_is_honoured_as_asked():
    timer = StageTimer(3, SignalTiming())
    for _ in range(12):
        _step(timer, 0)
    assert timer.elapsed_s == 60.0
    # a request for stage 2 is taken as is, not replaced by the "next" stage 1
    assert timer.decide(2) == 2


@pytest.mark.parametrize("start, expected_next", [(0, 1), (1, 2), (2, 0)])
def test_forced_switch_with_three_stages_goes_to_next_in_program_order(start, expected_next):
    timer = StageTimer(3, SignalTiming(), initial_stage=start)
    for _ in range(12):
        assert _step(timer, start) == (start, False)
    assert timer.decide(start) == expected_next


def test_single_stage_light_never_switches():
    timer = StageTimer(1, SignalTiming())
    for _ in range(20):  # 100 s, beyond max green
        assert _step(timer, 0) == (0, False)
    assert timer.elapsed_s == 100.0
    assert timer.can_switch is False
    assert timer.must_switch is False


def test_timer_with_custom_timing():
    # control step 4 s, min green 12 s, max green 20 s
    timing = SignalTiming(control_step_s=4.0, yellow_s=2.0, min_green_s=12.0, max_green_s=20.0)
    timer = StageTimer(2, timing)
    _step(timer, 0, 4.0)  # 4
    _step(timer, 0, 4.0)  # 8
    assert timer.decide(1) == 0  # 8 < 12
    _step(timer, 0, 4.0)  # 12
    assert timer.decide(1) == 1
    _step(timer, 0, 4.0)  # 16
    _step(timer, 0, 4.0)  # 20
    assert timer.elapsed_s == 20.0
    assert timer.decide(0) == 1


def test_stage_timer_needs_a_stage():
    with pytest.raises(ConfigError):
        StageTimer(0, SignalTiming())


# -- transition_states ---------------------------------------------------------------------------


def test_transition_full_swap():
    assert transition_states("GGGrrr", "rrrGGG") == ("yyyrrr", "rrrrrr")


def test_transition_keeps_links_green_in_both_stages():
    # link 0: G -> G stays G in yellow and red; link 1: G -> r loses green: y then r;
    # link 2: r -> g is not green yet: r and r
    assert transition_states("GGr", "Grg") == ("Gyr", "Grr")


def test_transition_permissive_green_rules():
    # g -> G: green in both, keeps its own letter g; g -> r: yellow; r -> r: red
    assert transition_states("gGgr", "GgrG") == ("gGyr", "gGrr")


def test_transition_length_mismatch_raises():
    with pytest.raises(ValueError):
        transition_states("GGr", "GG")


# -- SignalTiming validation -----------------------------------------------------------------------


def _one_line(exc_info) -> str:
    msg = str(exc_info.value)
    assert msg.strip(), "error message is empty"
    assert "\n" not in msg, f"error message is not one line: {msg!r}"
    return msg


def test_min_green_above_max_green_raises():
    with pytest.raises(ConfigError) as exc:
        SignalTiming(min_green_s=70.0, max_green_s=60.0)
    msg = _one_line(exc)
    assert "min_green_s" in msg and "max_green_s" in msg


def test_min_green_equal_max_green_is_allowed():
    t = SignalTiming(min_green_s=30.0, max_green_s=30.0)
    assert t.min_green_s == t.max_green_s == 30.0


@pytest.mark.parametrize(
    "kwargs",
    [
        {"control_step_s": 3.0},  # == yellow 3
        {"control_step_s": 2.0},  # < yellow 3
        {"control_step_s": 5.0, "yellow_s": 3.0, "all_red_s": 2.0},  # == 3 + 2
    ],
)
def test_control_step_not_longer_than_transition_raises(kwargs):
    with pytest.raises(ConfigError) as exc:
        SignalTiming(**kwargs)
    assert "control_step_s" in _one_line(exc)


def test_control_step_just_longer_than_transition_is_allowed():
    t = SignalTiming(control_step_s=5.0, yellow_s=3.0, all_red_s=1.5)
    assert t.transition_s == 4.5


@pytest.mark.parametrize(
    "kwargs",
    [
        {"control_step_s": 0.0},
        {"control_step_s": -5.0},
        {"min_green_s": 0.0},
        {"min_green_s": -1.0},
        {"max_green_s": 0.0},
        {"max_green_s": -60.0},
        {"yellow_s": -1.0},
        {"all_red_s": -0.5},
    ],
)
def test_non_positive_durations_raise(kwargs):
    with pytest.raises(ConfigError) as exc:
        SignalTiming(**kwargs)
    _one_line(exc)


def test_stage_program_chains_each_switch_through_its_yellow_and_all_red():
    from sb3_tsc.env.stage_program import stage_program

    program = stage_program(["GGrr", "rrGG"], yellow_s=3.0, all_red_s=1.0)
    hold = program.phases[0][0]
    assert hold >= 1e8  # the env ends a stage, never the program
    assert program.phases == (
        (hold, "GGrr", 0),
        (hold, "rrGG", 1),
        (3.0, "yyrr", 3), (1.0, "rrrr", 1),  # 0 -> 1
        (3.0, "rryy", 5), (1.0, "rrrr", 0),  # 1 -> 0
    )  # fmt: skip
    assert program.switch_phase == {(0, 1): 2, (1, 0): 4}
    yellow_only = stage_program(["GGrr", "rrGG"], yellow_s=3.0, all_red_s=0.0)
    assert yellow_only.phases[2:] == ((3.0, "yyrr", 1), (3.0, "rryy", 0))
    assert stage_program(["GGrr", "rrGG"], 0.0, 0.0).switch_phase == {(0, 1): 1, (1, 0): 0}
