"""The regressor tau = Y pi against the analytic model, and its base parameters."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

from trimule_mj.model import regressor as rg
from trimule_mj.model.compiled.fast_model import forward_kinematics
from trimule_mj.model.compiled.layout import pack_parameters
from trimule_mj.model.dynamics import joint_space_terms_at
from trimule_mj.names import VARIANTS
from trimule_mj.parameters import TRIMULE, Part

DOCS = Path(__file__).resolve().parents[1] / "docs" / "identification.md"

OTHER_ROBOT = dataclasses.replace(
    TRIMULE,
    osc=Part(3.9, (0.11, 0.15, 0.004)),
    rod=Part(2.1, (0.021, 0.017, 0.0009)),
    passive=Part(9.0, (0.61, 0.47, 0.03)),
    platform=Part(6.5, (0.029, 0.041, 0.05)),
    c_axis=Part(8.2, (0.33, 0.41, 0.07)),
    a_axis=Part(6.1, (0.05, 0.012, 0.047)),
    d_osc=0.19,
    d_rod=0.16,
    d4=0.31,
    a_axis_com=0.11,
    c_axis_com=0.03,
    rotor_inertia=2.2e-4,
)
"""A robot with other masses, centres of mass and inertias (Ixx != Iyy): the same Y must give
its torque with its own pi, which is what linearity in pi means."""


def _reference_torques(
    states: tuple[np.ndarray, np.ndarray, np.ndarray], variant: str, params=TRIMULE
) -> np.ndarray:
    """The numpy reference's tau (N, 3) at the states, on the FK the regressor solves."""
    theta, theta_dot, theta_ddot = states
    s = TRIMULE.screw_ratio
    r_A = forward_kinematics(theta[:, :3] / s, TRIMULE.workspace_centre, pack_parameters())
    return np.array(
        [
            joint_space_terms_at(r, td[:3], th[3], th[4], variant, params).torque(td[:3], tdd[:3])
            for r, th, td, tdd in zip(r_A, theta, theta_dot, theta_ddot, strict=True)
        ]
    )


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("params", [TRIMULE, OTHER_ROBOT], ids=["nominal", "other"])
def test_Y_pi_is_the_models_torque_to_round_off(variant: str, params) -> None:
    states = rg.random_states(40, seed=3)
    Y = rg.regressor(*states, variant=variant)
    tau = _reference_torques(states, variant, params)
    tau_Y = Y @ rg.standard_parameters(params)
    assert np.max(np.abs(tau_Y - tau)) < 1e-13 * np.max(np.abs(tau))


def test_each_column_is_the_numpy_references_column() -> None:
    """The compiled model builds Y; the same recipe on the numpy reference gives the same
    columns (absolute, per unit parameter, against the column's torque scale)."""
    states = rg.random_states(3, seed=5)
    theta, theta_dot, theta_ddot = states
    r_A = forward_kinematics(
        theta[:, :3] / TRIMULE.screw_ratio, TRIMULE.workspace_centre, pack_parameters()
    )
    for variant in VARIANTS:
        Y = rg.regressor(*states, variant=variant)
        scale = np.max(np.abs(Y[:, :, : rg.N_RIGID]))
        for j in range(rg.N_RIGID):
            for k in range(len(theta)):
                column = np.zeros(3)
                for w, p in rg.column_recipe(j, variant):
                    terms = joint_space_terms_at(
                        r_A[k], theta_dot[k, :3], theta[k, 3], theta[k, 4], variant, p
                    )
                    column += w * terms.torque(theta_dot[k, :3], theta_ddot[k, :3])
                assert np.allclose(column, Y[k, :, j], rtol=0, atol=1e-13 * scale), (
                    variant,
                    rg.PARAMETER_NAMES[j],
                )


def test_exact_model_has_no_mz2_column_the_paper_model_has_one() -> None:
    """The paper variant's recipe for MZ2 on the exact model gives zero (the parallel-axis
    theorem holds for the rigid body). The paper model keeps the gyroscopic term of the
    shift, omega x (M z^2 (E - u u^T)) omega, which vanishes where its spin-free omega is
    perpendicular to the body's axis u (the links, the platform and C body on w4): only the
    A-axis body, whose u is the tool axis, has a column."""
    states = rg.random_states(20, seed=7)
    theta, theta_dot, theta_ddot = states
    s = TRIMULE.screw_ratio
    r_A = forward_kinematics(theta[:, :3] / s, TRIMULE.workspace_centre, pack_parameters())
    from trimule_mj.model.compiled.dynamics import torques_batch

    args = (
        r_A,
        np.ascontiguousarray(theta_dot[:, :3]),
        np.ascontiguousarray(theta_ddot[:, :3]),
        np.ascontiguousarray(theta[:, 3]),
        np.ascontiguousarray(theta[:, 4]),
    )
    Y_paper = rg.regressor(*states, variant="paper")
    for body in (b for b in rg.BODIES if b.com_field is not None):
        j = rg.PARAMETER_NAMES.index(f"{body.name}.MZ2")
        exact = sum(
            w * torques_batch(*args, True, pack_parameters(p))
            for w, p in rg.column_recipe(j, "paper")
        )
        xx = rg.PARAMETER_NAMES.index(f"{body.name}.XX")
        scale = np.max(np.abs(rg.regressor(*states, variant="exact")[:, :, xx]))
        assert np.max(np.abs(exact)) < 1e-12 * scale, body.name
        paper = np.max(np.abs(Y_paper[:, :, j]))
        assert (paper > 1e-6 * scale) == (body.name == "a_axis"), (body.name, paper)


@pytest.mark.parametrize("variant", VARIANTS)
def test_base_regressor_has_full_rank_and_reproduces_Y_pi(variant: str) -> None:
    base = rg.nominal_base(variant)
    # Fresh states and a random pi (friction too): the combinations hold everywhere, not only
    # on the states that found them.
    states = rg.random_states(100, seed=11)
    Y = rg.regressor(*states, variant=variant).reshape(-1, rg.N_PARAMETERS)
    Y_b = base.base_regressor(Y)
    sv = np.linalg.svd(Y_b / np.linalg.norm(Y_b, axis=0), compute_uv=False)
    assert sv[-1] / sv[0] > 1e3 * base.tolerance  # full column rank, well clear of the tolerance
    rng = np.random.default_rng(2)
    pi = rg.standard_parameters(OTHER_ROBOT, friction=rng.uniform(-1, 1, (3, 3)))
    assert np.allclose(Y_b @ base.beta(pi), Y @ pi, rtol=0, atol=1e-12 * np.max(np.abs(Y @ pi)))
    # The dropped columns are combinations of the base ones, column by column (a zero one,
    # K = 0, to round-off of the columns of its unit).
    Y_d = Y[:, base.dropped]
    residual = np.max(np.abs(Y_d - Y_b @ base.K), axis=0)
    units = np.array(rg.PARAMETER_UNITS)
    of_unit = [np.max(np.abs(Y[:, units == units[d]])) for d in base.dropped]
    scale = np.max(np.abs(Y_b), axis=0) @ np.abs(base.K) + np.array(of_unit)
    assert np.all(residual <= 1e-12 * scale)


@pytest.mark.parametrize("variant", VARIANTS)
def test_what_cannot_be_identified_is_structural(variant: str) -> None:
    """The oscillating links turn about the fixed points B_i: their mass enters only through
    MZ and XX, so it is unidentifiable; every friction parameter and the rotor are base ones;
    the rank is the same from another set of states."""
    base = rg.nominal_base(variant)
    assert "osc.M" in base.unidentifiable()
    friction = set(rg.PARAMETER_NAMES[rg.N_RIGID :]) | {"rotor.Ia"}
    assert friction <= set(base.names)
    assert rg.nominal_base(variant, seed=9).rank == base.rank


def test_docs_state_the_base_parameters_found() -> None:
    """docs/identification.md lists each variant's beta combinations as computed."""
    text = DOCS.read_text(encoding="utf-8")
    for variant in VARIANTS:
        block = re.search(rf"<!-- base {variant} -->\n```text\n(.*?)```", text, re.S)
        assert block, variant
        assert block.group(1).splitlines() == rg.nominal_base(variant).combinations(4), variant
        rank = re.search(rf"{variant} variant: rank (\d+)", text)
        assert rank and int(rank.group(1)) == rg.nominal_base(variant).rank
    block = re.search(r"<!-- base wrist motion -->\n```text\n(.*?)```", text, re.S)
    wrist = rg.nominal_base("exact", wrist_motion=True)
    assert block and block.group(1).splitlines() == wrist.combinations(4)
    assert f"its rank is {wrist.rank}" in " ".join(text.split())


def test_a_first_moment_without_a_mass_is_refused() -> None:
    pi = np.zeros(rg.N_PARAMETERS)
    pi[rg.PARAMETER_NAMES.index("rod.MZ")] = 0.1
    with pytest.raises(ValueError, match="rod: first moment"):
        rg.model_parameters(pi)
