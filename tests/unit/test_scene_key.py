"""A scene's key (wba_rules.kb.facts.scene_key) names the same scan, settings and seed on any machine."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tests.helpers import synthetic_document
from wba_rules.kb.facts import scene_key


def _nudged(value, ulps: int):
    """``value`` with every float moved by ``ulps`` units in the last place, as another CPU's kernels move it."""
    if isinstance(value, float):
        return float(value + ulps * np.spacing(value)) if value else ulps * 1e-17
    if isinstance(value, dict):
        return {k: _nudged(v, ulps) for k, v in value.items()}
    if isinstance(value, list):
        return [_nudged(v, ulps) for v in value]
    return value


@pytest.mark.parametrize("ulps", [-3, 1, 4])
def test_last_bit_differences_leave_the_key(ulps):
    document = synthetic_document(3)
    parameters = {**document.parameters, "noise_sigma0_m": 0.00010006642481914275, "noise_ray_factor": 1.1524706560674}
    base = dataclasses.replace(document, parameters=parameters)
    world = np.array(_nudged(base.world_from_input.tolist(), ulps))
    nudged = dataclasses.replace(base, parameters=_nudged(parameters, ulps), world_from_input=world)
    assert not np.array_equal(nudged.world_from_input, base.world_from_input)
    assert scene_key(nudged) == scene_key(base)


def test_what_sets_a_scene_apart_changes_the_key():
    document = synthetic_document(3)
    key = scene_key(document)
    turned = document.world_from_input.copy()
    turned[:3, :3] = turned[:3, :3] @ np.array([[1.0, 0.0, 0.0], [0.0, np.cos(1e-3), -np.sin(1e-3)],
                                                [0.0, np.sin(1e-3), np.cos(1e-3)]])  # a milliradian
    others = [dataclasses.replace(document, seed=(document.seed or 0) + 1),
              dataclasses.replace(document, parameters={**document.parameters, "distance_threshold_m": 0.0101}),
              dataclasses.replace(document, world_from_input=turned),
              dataclasses.replace(document, source={**document.source, "path": "another.pcd"})]
    assert len({key, *(scene_key(d) for d in others)}) == 1 + len(others)
