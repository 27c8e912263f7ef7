"""Every buffer of the hot path is one declared layout: its slots tile it, compiled code and
Python read the same offsets, the law declarations feed the registry, the gain files and the
dispatch, and the native callback's start-up check refuses a mismatch."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

import trimule_mj as tm
from trimule_mj import control, names
from trimule_mj.control import observation as ob
from trimule_mj.control.base import NO_STATE, BuiltinLaw
from trimule_mj.control.pid import WRIST_GAINS
from trimule_mj.control.registry import (
    REGISTRY,
    baseline_laws,
    law_class,
    law_classes,
    law_number,
    paper_laws,
)
from trimule_mj.errors import TriMuleError
from trimule_mj.experiments import case_study
from trimule_mj.layout import Layout, slot
from trimule_mj.sim import native, plant_side, ticks


def all_layouts() -> list[Layout]:
    laws = [layout for cls in law_classes() for layout in (cls.gains, cls.state_layout)]
    return [ob.OBS, ob.OUTPUT, *plant_side.LAYOUTS, native.ROW, WRIST_GAINS, *laws]


@pytest.mark.parametrize("layout", all_layouts(), ids=lambda lay: lay.name)
def test_every_layout_tiles_its_buffer(layout: Layout) -> None:
    """Slots in order, each starting where the last ended, the last ending at ``size``; the
    tail (if any) starts there; no two names share an offset range."""
    offsets = layout.at._asdict()
    end = 0
    covered = np.zeros(layout.size, dtype=int)
    for s in layout.slots:
        assert offsets[s.name] == end, (layout.name, s.name)
        covered[layout.span(s.name)] += 1
        end += int(np.prod(s.shape))
    assert end == layout.size and np.all(covered == 1)
    if layout.tail is not None:
        assert offsets[layout.tail.name] == layout.size
    assert len(offsets) == len(layout.slots) + (layout.tail is not None)


def test_pack_view_and_unpack_round_trip() -> None:
    lay = Layout("x", [slot("a"), slot("b", 3), slot("M", (2, 2))], tail=slot("rest"))
    buf = lay.pack({"a": 1.5, "b": [1, 2, 3], "M": [[4, 5], [6, 7]]}, tail=[8, 9])
    assert buf.tolist() == [1.5, 1, 2, 3, 4, 5, 6, 7, 8, 9]
    assert lay.view(buf, "M")[1, 0] == 6 and lay.view(buf, "rest").tolist() == [8, 9]
    lay.view(buf, "b")[:] = 0.0  # a view, not a copy
    assert buf[1:4].tolist() == [0, 0, 0]
    rows = lay.new(2, rows=4)
    assert lay.view(rows, "M").shape == (4, 2, 2) and lay.view(rows, "a").shape == (4,)
    with pytest.raises(ValueError, match="b takes 3 entries"):
        lay.pack({"b": [1, 2]})
    with pytest.raises(KeyError, match="no slot 'c'"):
        lay.view(buf, "c")
    with pytest.raises(ValueError, match="repeats"):
        Layout("y", [slot("a"), slot("a")])


def test_compiled_code_reads_the_offsets_python_writes() -> None:
    """A kernel indexing ``obs[O.M_J + 3 i + j]`` reads the M_J the Python side packed."""

    @njit
    def read(obs: np.ndarray, out: np.ndarray) -> None:
        for i in range(3):
            for j in range(3):
                out[3 * i + j] = obs[ob.O.M_J + 3 * i + j]
        out[9] = obs[ob.O.G_J + 2]
        out[10] = obs[ob.O.dt]

    M = np.arange(9.0).reshape(3, 3) + 1
    v = ob.observation_vector(
        np.zeros(3),
        np.zeros(3),
        np.zeros(3),
        np.zeros(3),
        (M, 2 * M, np.array([7.0, 8.0, 9.0])),
        dt=0.004,
    )
    out = np.zeros(11)
    read(v, out)
    assert out[:9].tolist() == M.ravel().tolist() and out[9] == 9.0 and out[10] == 0.004


def test_observation_fields_are_the_slots_in_order() -> None:
    """from_vector fills the fields positionally, in the order of OBS's slots."""
    from dataclasses import fields

    assert [f.name for f in fields(tm.Observation)] == list(ob.OBS.names)


def test_observation_round_trips_and_hides_the_model_unless_asked() -> None:
    rng = np.random.default_rng(3)
    v = rng.normal(size=ob.N_OBS)
    with_model = tm.Observation.from_vector(v, True)
    assert np.array_equal(with_model.to_vector(), v)
    assert with_model.M_J is not None and with_model.M_J[2, 1] == v[ob.O.M_J + 7]
    bare = tm.Observation.from_vector(v, False)
    with pytest.raises(AttributeError, match="declares uses_model = True"):
        bare.M_J  # noqa: B018 - the read is the test
    assert getattr(bare, "G_J", None) is None
    again = bare.to_vector()
    assert np.isnan(again[ob.O.M_J :]).all() and np.array_equal(again[: ob.O.M_J], v[: ob.O.M_J])
    with pytest.raises(ValueError, match="read-only"):
        with_model.e[0] = 1.0


def test_the_registry_is_the_one_list_of_built_in_laws() -> None:
    assert names.LAWS == tuple(REGISTRY)
    assert paper_laws() == ("pid", "smc", "msmc")  # the paper's, in the paper's order
    assert baseline_laws() == ("ctc", "bl_smc", "st_smc", "cascade")
    assert (case_study.CONTROLLERS, case_study.BASELINES) == (paper_laws(), baseline_laws())
    for number, cls in enumerate(law_classes()):
        assert issubclass(cls, BuiltinLaw) and cls.name == names.LAWS[number]
        assert law_number(cls.name) == number
        # Both faces export it under its class name, and list it in __all__.
        assert getattr(tm, cls.__name__) is cls and getattr(control, cls.__name__) is cls
        assert cls.__name__ in tm.__all__ and cls.__name__ in control.__all__
        assert ticks.BUILTIN_LAWS[number] is cls.kernel  # the dispatch's order is the registry's
        assert cls.__doc__ and cls.summary and cls.gains.slots
        law = cls(**cls.design(_design_inputs()))
        assert law.gain_vector().size == cls.gains.size
        assert law.state.size == cls.state_layout.size
    assert law_class("pid").state_layout.names == ("integral",)
    assert law_class("msmc").state_layout is NO_STATE


def _design_inputs():  # type: ignore[no-untyped-def]
    from trimule_mj.control.design import design_inputs

    return design_inputs(tm.load_robot())


def test_gain_file_validation_reads_the_declaration(tmp_path) -> None:
    """A gain the declaration calls non-negative may be 0; one it calls positive may not."""
    from trimule_mj.control import bundled_gains_path, load_gains

    text = bundled_gains_path("pid").read_text()
    good = tmp_path / "good.toml"
    table = load_gains(bundled_gains_path("pid")).active
    good.write_text(text.replace(f"kp = {_row(table['kp'])}", "kp = [1.0, 1.0, 0.0]"))
    with pytest.raises(tm.InputError, match=r"active.kp = \[1.0, 1.0, 0.0\]: expected 3 positive"):
        load_gains(good)
    zero_ki = tmp_path / "zero_ki.toml"
    zero_ki.write_text(text.replace(f"ki = {_row(table['ki'])}", "ki = [0.0, 0.0, 0.0]"))
    assert load_gains(zero_ki).active["ki"].tolist() == [0.0, 0.0, 0.0]


def _row(x: np.ndarray) -> str:
    return "[" + ", ".join(repr(float(v)) for v in x) + "]"


def test_native_self_check_refuses_other_versions(monkeypatch) -> None:
    from trimule_mj import jit

    monkeypatch.setattr(native, "_SELF_CHECKED", [])
    monkeypatch.setitem(jit.TESTED, "numba", (0, 1))
    pattern = r"numba internals .* numba 0\.\d+\.\d+.*tested: numba 0\.1\.x"
    with pytest.raises(TriMuleError, match=pattern):
        native.self_check(__import__("mujoco").MjData(tm.load_robot().model))


def test_native_self_check_catches_a_row_layout_mismatch(monkeypatch) -> None:
    """The Python side writing a row in another order than the compiled reader reads it (as a
    stale or hand-edited layout would) is refused before any run. (The compiled reader's
    offsets are baked into cached machine code: the test changes only what Python writes.)"""
    data = __import__("mujoco").MjData(tm.load_robot().model)
    monkeypatch.setattr(native, "_SELF_CHECKED", [])
    swapped = native.R._replace(qpos=native.R.qvel, qvel=native.R.qpos)
    with pytest.raises(TriMuleError, match="row layout disagrees"):
        native.self_check(data, offsets=swapped)
    native.self_check(data)  # the real layout passes
    assert native._SELF_CHECKED == [True]
