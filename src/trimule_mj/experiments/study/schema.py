"""A study spec's schema: every key, its type, bounds and meaning (docs/studies.md says the same).

The checks of one key are derived from these tables (:meth:`trimule_mj.tomlfile.TomlReader.
fields`). What the parsing adds is what one key cannot say alone: keys that depend on the mode
and the plant each range makes (:mod:`.uncertainty`), the law files, drive files and gain files
(:mod:`.sweep`), and how the keys go together (:func:`.spec.parse_study`).
"""

from __future__ import annotations

from trimule_mj.names import DISTURBANCES, LAWS, PLANTS, VARIANTS
from trimule_mj.sim.spec import SETTLE_MAX
from trimule_mj.tomlfile import Key

MAX_POINTS = 100_000
"""Largest study accepted (a guard against a grid that explodes combinatorially)."""

_PARTS = Key(
    "any",
    'the parts perturbed: names of trimule_mj.parameters.PART_NAMES, or ["all"]',
    required=True,
)
PART_DIMENSION = {
    "parts": _PARTS,
    "range": Key("range", "[low, high] of the perturbation", required=True),
}
"""A per-part uncertainty dimension: ``{ parts = [...], range = [low, high] }``."""
SCALE_MAX = 10.0
"""Largest mass or inertia factor a study may ask for: a part ten times heavier than built is
another robot (the drives' torque limits and the model's use stop meaning anything)."""
PITCH_SPREAD = 0.1
"""Largest relative error of the ball-screw pitch (+-10 %): beyond it the screw is another
screw, not a tolerance of this one."""
SCALE_DIMENSION = {
    "parts": _PARTS,
    "range": Key(
        "range",
        "[low, high] of the factor",
        required=True,
        positive=True,
        maximum=SCALE_MAX,
        expected=f"a mass or inertia factor lies in (0, {SCALE_MAX:g}]",
    ),
}
"""A per-part scale dimension: its factors in (0, SCALE_MAX]."""
UNCERTAINTY = {
    "mode": Key(
        "choice",
        "how plants are made: drawn at random, or every grid combination",
        required=True,
        choices=("random", "grid"),
    ),
    "samples": Key("integer", "random mode: number of plants drawn", minimum=1),
    "seed": Key("integer", "random mode: seed of numpy's default_rng drawing the plants"),
    "levels": Key("integer", "grid mode: values per dimension", minimum=1),
    "mass_scale": Key("table", "factor on each part's mass", fields=SCALE_DIMENSION),
    "inertia_scale": Key(
        "table", "factor on each part's three principal inertias", fields=SCALE_DIMENSION
    ),
    "com_offset_m": Key(
        "table",
        "shift of each part's centre of mass along its link",
        unit="m",
        fields=PART_DIMENSION,
    ),
    "pitch_scale": Key(
        "table",
        "factor on the ball-screw pitch",
        fields={
            "range": Key(
                "range",
                "[low, high] of the factor",
                required=True,
                minimum=1.0 - PITCH_SPREAD,
                maximum=1.0 + PITCH_SPREAD,
                expected=f"a pitch factor lies within 1 +- {PITCH_SPREAD:.0%}",
            )
        },
    ),
    "motor_damping": Key(
        "table",
        "viscous damping added to each active motor",
        unit="N m s/rad",
        fields={
            "range": Key(
                "range",
                "[low, high] of the damping",
                required=True,
                unit="N m s/rad",
                minimum=0.0,
                expected="a damping cannot be negative",
            ),
            "spacing": Key(
                "choice",
                "grid mode: levels on np.linspace or np.geomspace",
                default="linear",
                choices=("linear", "log"),
            ),
            "with_zero": Key("bool", "grid mode: also the undamped plant, first", default=False),
        },
    ),
}
"""The ``[uncertainty]`` table; the dimension keys are :data:`.uncertainty.UNCERTAINTY_KINDS`."""
SEEDS_TABLE = {
    "count": Key("integer", "number of seeds", required=True, minimum=1),
    "start": Key("integer", "the first seed", default=0),
}
"""``seeds = { count = N, start = S }``: seeds S, S + 1, ..., S + N - 1."""
STUDY = {
    "name": Key(
        "string",
        "the study's name",
        required=True,
        pattern=r"[A-Za-z0-9_.-]+",
        expected="expected a non-empty string of letters, digits, '_', '.', '-'",
    ),
    "controllers": Key("names", "built-in laws", required=True, choices=LAWS),
    "law": Key("any", 'user laws: "FILE.py:NAME" or a list of them, FILE relative to the spec'),
    "disturbances": Key("names", "disturbances", required=True, choices=tuple(DISTURBANCES)),
    "seeds": Key("any", "run seeds: a list of integers, or a table (SEEDS_TABLE)", required=True),
    "duration_s": Key(
        "number",
        "simulated time of each run (default: the whole path)",
        unit="s",
        positive=True,
        expected="expected a positive number of seconds",
    ),
    "variant": Key(
        "choice", "the controllers' analytic model variant", default="exact", choices=VARIANTS
    ),
    "plant": Key("choice", "the simulated plant", default="nominal", choices=PLANTS),
    "drive": Key(
        "any",
        'the drives: "ideal" (default), "servo" or a drive file FILE.toml, relative to the '
        "spec; or a list of them, a dimension of the study (every point runs on each)",
        default="ideal",
    ),
    "gain_set": Key(
        "choice",
        'the bundled gains the built-in laws run with: "drive" (default: the set of each '
        'point\'s drive, docs/tuning.md), "ideal" or "servo" on every drive',
        default="drive",
        choices=("drive", "ideal", "servo"),
    ),
    "model": Key(
        "any",
        "the laws' analytic model: an identified model, trimule identify's identified.toml "
        "(relative to the spec; default: the nominal model)",
        default="",
    ),
    "friction_ff": Key(
        "any",
        "add the identified model's friction as feedforward from the reference rate "
        "(true/false; needs model)",
        default=False,
    ),
    "settle_s": Key(
        "number",
        "a settled start: the path's first pose held this long before the motion (default 0)",
        unit="s",
        default=0.0,
        minimum=0.0,
        maximum=SETTLE_MAX,
        expected=f"expected seconds in [0, {SETTLE_MAX:g}], a whole number of control ticks",
    ),
    "uncertainty": Key(
        "table", "the plants (without it: the nominal plant only)", fields=UNCERTAINTY
    ),
    "gains": Key(
        "table",
        "per built-in law, active-gain overrides",
        default={},
        fields={c: Key("table", f"active gains replacing {c}'s bundled ones") for c in LAWS},
    ),
}
"""The top level of a spec."""
