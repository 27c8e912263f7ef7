"""The report's claims and its comparisons with the paper, on small invented summaries: every
verdict and sentence follows the numbers it is given."""

from __future__ import annotations

from typing import Any

import pytest
from scipy import stats

from trimule_mj.experiments.case_study import (
    PAPER_MSMC_MAX_ABS_ERR_RAD,
    PAPER_MSMC_RMSE_RAD,
    PAPER_SMC_RMSE_RAD,
    RUNS,
    Case,
    report_cases,
    run_name,
)
from trimule_mj.experiments.report import common
from trimule_mj.experiments.report.claims import claim_verdicts, claims_section
from trimule_mj.experiments.report.common import from_paper, paper_move, toward
from trimule_mj.experiments.report.drive import drive_differences
from trimule_mj.experiments.report.reading import read_table
from trimule_mj.experiments.seeds import (
    ORDERINGS,
    ordering_tests,
    paired_greater,
    seed_statistics,
    sign_test_p,
)

LAW_RMSE = {"pid": 0.003, "smc": 0.0025, "msmc": 0.0014}
"""Ideal-drive dis1 RMSE of the invented summaries (rad): the paper's ordering."""
SERVO_RMSE = {"pid": 0.0318, "smc": 0.0776, "msmc": 0.0370}
"""Servo-drive dis1 RMSE (rad): PID below MSMC and SMC, as the servo drive had it."""


def _metrics(rmse: float, seed: int) -> dict[str, Any]:
    wobble = 1.0 + 0.01 * ((seed * 7) % 5 - 2)  # a seed's draw: a few per cent either way
    return {
        "rmse_rad_all": rmse * wobble,
        "max_abs_err_rad": [4 * rmse * wobble, 3 * rmse, 2 * rmse],
        "chattering": [1e5 * rmse * wobble] * 3,
    }


def _summary(seeds: int = 4, servo_seeds: int = 3) -> dict[str, Any]:
    """A summary of the nominal plant from rest and settled and the servo drive, every number
    invented: MSMC's dis0 and dis2 RMSE 0.5 and 1.2 times its dis1 RMSE."""
    cases = report_cases(["nominal"], ["ideal", "servo"])
    seed_metrics: dict[str, list[dict[str, Any]]] = {}
    for case in cases:
        base = SERVO_RMSE if case.drive == "servo" else LAW_RMSE
        n = servo_seeds if case.drive == "servo" else seeds
        for c, d in RUNS:
            scale = {"dis0": 0.5, "dis1": 1.0, "dis2": 1.2}[d]
            runs = [_metrics(base[c] * scale, s) for s in range(1 if d == "dis0" else n)]
            seed_metrics[case.run(c, d)] = runs
    statistics = seed_statistics(seed_metrics)
    return {
        "plants": ["nominal"],
        "drives": ["ideal", "servo"],
        "seeds": seeds,
        "servo_seeds": servo_seeds,
        "settle_s": 0.5,
        "seed_metrics": seed_metrics,
        "statistics": statistics,
        "ordering_tests": {k.key: ordering_tests(seed_metrics, k) for k in cases},
        "reading": {
            k.key: read_table(
                {
                    run_name(c, d): {m: v["mean"] for m, v in statistics[k.run(c, d)].items()}
                    for c, d in RUNS
                },
                quick=False,
            )[1]
            for k in cases
        },
    }


def test_the_sign_test_is_the_binomial_tail_and_n_of_n_is_two_to_the_minus_n() -> None:
    for n in (3, 8):
        assert sign_test_p(n, n) == pytest.approx(2.0**-n)
        for k in range(n + 1):
            assert sign_test_p(k, n) == pytest.approx(stats.binom.sf(k - 1, n, 0.5))
    test = paired_greater([3.0, 2.0, 5.0], [1.0, 4.0, 4.0])
    assert test["positive_seeds"] == 2 and test["p_sign"] == pytest.approx(0.5)
    assert test["all_seeds"] is False
    assert "2 of 3 seeds, p_s 0.5" in common.test_detail(test)


def test_every_ordering_is_a_claim_row_tested_on_every_column() -> None:
    summary = _summary()
    rows = dict(claim_verdicts(summary))
    for o in ORDERINGS:
        verdicts = rows[f"{o.claim} (dis1)"]
        assert set(verdicts) == {k.key for k in report_cases(["nominal"], ["ideal", "servo"])}
        for key, (holds, detail) in verdicts.items():
            test = summary["ordering_tests"][key][o.key]
            assert holds == (test["mean_diff"] > 0 and test["p_t"] < 0.05)
            assert detail == common.test_detail(test)
    pid_msmc = rows["PID worse than MSMC in RMSE (dis1)"]
    assert pid_msmc["nominal"][0] and pid_msmc["nominal-settled"][0]
    assert not pid_msmc["nominal-servo"][0]  # the servo drive's PID beats its MSMC
    table = "\n".join(claims_section(summary))
    assert "| PID worse than MSMC in RMSE (dis1) | holds (" in table


def test_the_tests_words_state_each_seed_counts_floor_and_no_tick_count_argument() -> None:
    for seeds, servo in ((8, 3), (8, 8), (5, 2)):
        words = common.test_words(_summary(seeds, servo))
        assert "16 000" not in words and "close to normal" not in words
        for n in {seeds, servo}:
            assert f"with {n} seeds 1/{2**n} = {1 / 2**n:.2g}" in words
        short = [n for n in dict.fromkeys((seeds, servo)) if 2.0**-n >= 0.05]
        assert ("neither can reach" in words) == bool(short)
        if short:
            assert "with " + " or ".join(map(str, short)) + " seeds neither" in words
    one = common.test_words(_summary(8, 1))
    assert "with 1 seed 1/2 = 0.5" in one and "with 1 seed neither can reach" in one


def test_a_move_past_the_papers_value_is_an_overshoot_never_progress() -> None:
    paper = PAPER_MSMC_MAX_ABS_ERR_RAD
    # The servo drive's MSMC max |e|: 2.4 times below the paper's bound to 7.5 times above.
    assert paper_move(paper / 2.43, 7.52 * paper, paper).startswith("overshot")
    assert "ends farther" in paper_move(paper / 2.43, 7.52 * paper, paper)
    assert "ends closer" in paper_move(paper / 4.0, 2.0 * paper, paper)
    assert paper_move(paper / 4.0, paper / 2.0, paper) == "closer"
    assert paper_move(paper * 2.0, paper * 4.0, paper) == "farther"
    assert paper_move(paper / 2.0, paper / 3.0, paper) == "farther"
    assert paper_move(paper / 2.0, paper / 2.0, paper) == "no closer"
    assert from_paper(paper / 2.43, paper) == "2.43 times below"
    assert from_paper(7.52 * paper, paper) == "7.52 times above"


def test_toward_the_paper_says_overshot_where_the_servo_drive_crosses_the_papers_value() -> None:
    summary = _summary()
    text = toward(summary, (Case(), "ideal"), (Case(drive="servo"), "servo"))
    assert "% of the" not in text and "gap closed" not in text
    assert "|log(ours / paper)|" in text  # the measure is defined where it is used
    stats_ = summary["statistics"]
    for what, law, paper in (
        ("SMC RMSE", "smc", PAPER_SMC_RMSE_RAD),
        ("MSMC RMSE", "msmc", PAPER_MSMC_RMSE_RAD),
    ):
        x = stats_[Case().run(law, "dis1")]["rmse_rad_all"]["mean"]
        y = stats_[Case(drive="servo").run(law, "dis1")]["rmse_rad_all"]["mean"]
        assert x < paper < y  # invented so: the servo drive crosses the paper's value
        part = text.split(f"{what}: ")[1].split(";")[0]
        assert f"ideal {x:.3g} ({from_paper(x, paper)} the paper's" in part
        assert f"servo {y:.3g} ({from_paper(y, paper)}): overshot" in part


def test_the_drives_disagreement_says_when_pid_beats_msmc_and_what_it_contradicts() -> None:
    summary = _summary()
    text = " ".join(drive_differences(summary, "servo"))
    stats_ = summary["statistics"]
    pid, msmc = (
        stats_[Case(drive="servo").run(c, "dis1")]["rmse_rad_all"]["mean"] for c in ("pid", "msmc")
    )
    assert f"PID beats MSMC in motor RMSE under dis1: {pid:.3g} rad against {msmc:.3g} rad" in text
    assert "fourth conclusion: 'Compared to the traditional PID control" in text
    test = summary["ordering_tests"]["nominal-servo"]["rmse_pid_gt_msmc"]
    assert f"paired t-test p {1.0 - test['p_t']:.3g}" in text
    assert "PID beats SMC" in text and "Section 5: 'the control performance" in text
    assert "MSMC beats SMC" not in text  # the servo drive keeps SMC > MSMC
    # No reversal on the servo drive, no such sentence: the sentence follows the numbers.
    for o in ORDERINGS:
        summary["ordering_tests"]["nominal-servo"][o.key]["mean_diff"] = 1.0
    assert "beats" not in " ".join(drive_differences(summary, "servo"))


def test_the_rmse_bars_caption_says_per_column_where_ours_sit_against_the_paper() -> None:
    from trimule_mj.experiments.report.tracking import bars_caption

    text = bars_caption(_summary())
    assert "order of magnitude" not in text
    stats_ = _summary()["statistics"]
    for law, paper in (("smc", PAPER_SMC_RMSE_RAD), ("msmc", PAPER_MSMC_RMSE_RAD)):
        part = text.split(f"{law.upper()}'s {paper:g} rad (ours: ")[1].split(")")[0]
        for case, words in ((Case(), "nominal plant"), (Case(drive="servo"), "servo drive")):
            ours = stats_[case.run(law, "dis1")]["rmse_rad_all"]["mean"]
            side = "below" if ours < paper else "above"
            ratio = max(ours / paper, paper / ours)
            assert f"{ratio:.3g} times {side} it on the {words}" in part
    assert "below it on the nominal plant" in text and "above it on the servo drive" in text


def test_msmc_is_set_against_pid_under_the_same_disturbance_only() -> None:
    from trimule_mj.experiments.report.tracking import msmc_against_pid
    from trimule_mj.names import DISTURBANCES, LAWS

    rmse = {"dis0": (0.001, 0.0001), "dis1": (0.003, 0.001), "dis2": (0.003, 0.006)}
    rmse["cut"] = (0.003, 0.002)
    runs = {
        run_name(c, d, drive=drive): {"rmse_rad_all": rmse[d][c == "msmc"]}
        for c in LAWS
        for d in DISTURBANCES
        for drive in ("ideal", "servo")
    }
    text = msmc_against_pid(runs, "servo")
    assert "servo drive" in text
    assert "below PID's under dis0 (0.0001 against 0.001 rad), dis1 (0.001 against" in text
    assert "not below it under dis2 (0.006 against 0.003 rad)" in text
    for d in DISTURBANCES:
        runs[run_name("msmc", d)]["rmse_rad_all"] = 1.0
    assert "MSMC's motor RMSE is not below PID's under dis0" in msmc_against_pid(runs, "ideal")


def test_the_fig6_text_describes_the_path_from_its_segments() -> None:
    from trimule_mj.experiments.report.torque import path_words
    from trimule_mj.experiments.runner import process_s_path
    from trimule_mj.path.geometry import Arc, Line

    s_path = process_s_path()
    text = path_words(s_path.name, s_path.path.segments, s_path.key_times.tolist())
    radii = [1e3 * seg.radius for seg in s_path.path.segments]
    assert text.startswith(f"the S path's four arcs (radii {radii[0]:.3g}, {radii[1]:.3g}")
    assert "line" not in text
    assert f"at t = {s_path.key_times[2]:.3g} s" in text  # the turn reverses at P3
    # A line, an arc and a line: another path, another sentence.
    segments = [
        Line((0.0, 0.0), (0.1, 0.0)),
        Arc((0.1, 0.05), 0.05, -1.5707963267948966, 1.5707963267948966),
        Line((0.15, 0.05), (0.15, 0.2)),
    ]
    text = path_words("L path", segments, [0.0, 1.0, 2.0, 3.0])
    assert text.startswith("the L path's two lines and one arc (radius 50 mm, in order;")
    assert "0 -> 20 1/m at t = 1 s, 20 -> 0 1/m at t = 2 s" in text
