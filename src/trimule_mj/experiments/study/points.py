"""A study's points: the plants its uncertainty samples, and every point that runs on them."""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from typing import Any

import numpy as np

from trimule_mj.errors import InputError
from trimule_mj.experiments.study.spec import StudySpec, digest


def uncertainty_samples(spec: StudySpec) -> list[dict[str, float]]:
    """The plants of the study, each as flattened values (``{"mass_scale.osc": 1.03, ...}``).

    Random mode: ``default_rng(seed).uniform(low, high, size=(samples, n_dims))``, row i the
    i-th plant, columns in dimension order (so raising ``samples`` keeps the earlier plants).
    Grid mode: every combination of ``levels`` evenly spaced values per dimension (the range
    midpoint when ``levels = 1``), the last dimension varying fastest.
    """
    dims = spec.dimensions
    if spec.mode == "none" or not dims:
        return [{} for _ in range(spec.samples)]
    if spec.mode == "random":
        rng = np.random.default_rng(spec.sample_seed)
        low = np.array([d.low for d in dims])
        high = np.array([d.high for d in dims])
        draws = rng.uniform(low, high, size=(spec.samples, len(dims)))
        return [{d.column: float(v) for d, v in zip(dims, row, strict=True)} for row in draws]
    assert spec.levels is not None
    axes = [d.axis(spec.levels) for d in dims]
    return [
        {d.column: float(v) for d, v in zip(dims, combo, strict=True)}
        for combo in itertools.product(*axes)
    ]


def point_id(point: Mapping[str, Any]) -> str:
    """12 hex digits of the SHA-256 of the point's canonical JSON (its ``id`` left out)."""
    return digest({k: v for k, v in point.items() if k != "id"}, 12)


def expand_points(spec: StudySpec) -> list[dict[str, Any]]:
    """Every point of the study: plain JSON-serialisable dicts with a stable ``id``.

    Keys: id, controller, disturbance, seed, sample (the uncertainty sample index: the same
    plant across controllers, disturbances and seeds), uncertainty (flattened values), gains
    (the controller's overrides, {} if none), variant, duration_s; plant and settle_s only
    when not the defaults (so that older studies keep their points' ids).
    """
    points = []
    for i, values in enumerate(uncertainty_samples(spec)):
        for drive, c, d, s in itertools.product(
            spec.drives, spec.controllers, spec.disturbances, spec.seeds
        ):
            point: dict[str, Any] = {
                "controller": c,
                "disturbance": d,
                "seed": s,
                "sample": i,
                "uncertainty": dict(values),
                "gains": dict(spec.gains.get(c, {})),
                "variant": spec.variant,
                "duration_s": spec.duration_s,
            }
            if c in spec.laws:
                point["law"] = spec.laws[c]
            if spec.plant != "nominal":
                point["plant"] = spec.plant
            if spec.settle_s:
                point["settle_s"] = spec.settle_s
            if drive != "ideal":
                point["drive"] = drive
            if spec.model:
                point["model"] = spec.model
            if spec.friction_ff:
                point["friction_ff"] = True
            if spec.gain_set != "drive":
                point["gain_set"] = spec.gain_set
            point["id"] = point_id(point)
            points.append(point)
    ids = [p["id"] for p in points]
    if len(set(ids)) != len(ids):  # pragma: no cover - would need a hash collision
        raise InputError(f"{spec.source}: two points share an id")
    return points
