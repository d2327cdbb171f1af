import numpy as np
import pytest

from fap import AU, FAPU, Conformation, Expression, FapSequence, FapValueError, Frame, Viseme

from .conftest import POINTS


def test_fapu_from_points_follows_the_definitions():
    fapu = FAPU.from_points(POINTS)
    assert fapu.as_dict() == {"IRISD0": 12, "ES0": 64, "ENS0": 40, "MNS0": 18, "MW0": 52}


def test_open_jaw_1024_moves_one_mns0():
    fapu = FAPU.from_points(POINTS)
    assert fapu.to_model("open_jaw", 1024) == pytest.approx(18.0)
    assert fapu.to_model(3, 512) == pytest.approx(0.5 * fapu.MNS0)
    assert fapu.from_model("stretch_l_cornerlip", 52.0) == pytest.approx(1024)
    assert fapu.to_model("head_yaw", 100000) == pytest.approx(1.0)  # AU = 1e-5 rad
    assert AU == 1e-5
    scales = fapu.scales()
    assert scales.shape == (68,) and scales[0] == 0 and scales[2] == pytest.approx(18 / 1024)


def test_fapu_errors_name_what_is_missing_or_wrong():
    with pytest.raises(
        FapValueError, match="MW0 is measured between feature points 8.3 and 8.4; missing 8.4"
    ):
        FAPU.from_points({k: v for k, v in POINTS.items() if k != "8.4"})
    with pytest.raises(FapValueError, match="FAPU MNS0 must be a positive distance, got 0"):
        FAPU(1, 1, 1, 0, 1)
    with pytest.raises(FapValueError, match="high-level FAP and has no FAPU"):
        FAPU.from_points(POINTS).scale(1)


def test_conformation_holds_points_and_fapu():
    conf = Conformation.from_points(POINTS, name="me")
    assert conf.fapu.MW0 == 52 and np.array_equal(conf.points["2.2"], [0, -24, 8])
    with pytest.raises(FapValueError, match="group.index"):
        Conformation.from_points({"12.1": (0, 0, 0)}, fapu=conf.fapu)


def test_frame_mask_values_and_lookup():
    f = Frame.from_faps({"open_jaw": 120, 49: -5, 19: 0}, viseme=Viseme(3, 7, 20), index=4, time=0.16)
    assert f.faps == {3: 120.0, 19: 0.0, 49: -5.0}
    assert f["open_jaw"] == 120 and f.get(4) is None and f.get(19) == 0
    assert f.mask[0] and not f.mask[1]
    with pytest.raises(KeyError, match="FAP 4 .lower_t_midlip. is not set"):
        f[4]


def test_values_outside_the_mask_are_zeroed():
    f = Frame(np.arange(68, dtype=float), np.zeros(68, bool))
    assert not f.values.any()


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: Viseme(15), "FAP 1 (viseme) viseme_select1 must be an integer in 0..14, got 15"),
        (lambda: Viseme(1, 2, 64), "FAP 1 (viseme) viseme_blend must be an integer in 0..63, got 64"),
        (lambda: Expression(7), "FAP 2 (expression) expression_select1 must be an integer in 0..6, got 7"),
        (lambda: Expression(1, 2, 3, 4, 2), "FAP 2 (expression) init_face must be an integer in 0..1, got 2"),
        (lambda: Frame.from_faps({3: float("nan")}), "FAP 3 (open_jaw) must be a finite number, got nan"),
        (lambda: Frame.from_faps({"head_roll": "x"}), "FAP 50 (head_roll) must be a finite number, got 'x'"),
        (
            lambda: Frame.from_faps({1: 3}),
            "FAP 1 (viseme) is set through viseme=/expression=, not as a number",
        ),
    ],
)
def test_validation_says_what_was_expected_and_found(make, message):
    with pytest.raises(FapValueError) as err:
        make()
    assert str(err.value) == message


def test_default_range_check_phrasing():
    from fap import fap
    from fap.checks import check_default_range

    check_default_range(fap(3), 4320)
    with pytest.raises(
        FapValueError,
        match=r"FAP 3 \(open_jaw\) must be an integer in -1080..1080 levels of 4 "
        r"\(\|value\| <= 4320\), got 4324",
    ):
        check_default_range(fap(3), 4324)


def test_sequence_iterates_in_time_order():
    frames = [Frame.from_faps({3: i}, index=i) for i in (2, 0, 1)]
    seq = FapSequence(frames, fps=10)
    assert [f.index for f in seq] == [0, 1, 2]
    assert seq.duration == pytest.approx(0.3)
    assert seq.used_faps() == [3]
    values, mask = seq.matrix()
    assert values.shape == (3, 68) and list(values[:, 2]) == [0, 1, 2]
    with pytest.raises(FapValueError, match="frame rate must be a positive number"):
        FapSequence([], fps=0)
