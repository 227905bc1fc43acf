"""Every ``scene.layout`` in one registry: how many flagella it places, where, and the
checks of the keys it reads.  The placements themselves are the paper's layouts,
:mod:`flagsim.model.layouts`."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from flagsim.config.checks import positive
from flagsim.model import layouts
from flagsim.model.layouts import Placement

if TYPE_CHECKING:
    from flagsim.config.schema import SceneConfig


@dataclass(frozen=True)
class Layout:
    """``count(scene)``: flagella placed; ``place(scene, tip)``: their (position um, unit
    axis), ``tip()`` giving the reference flagellum's free end in its motor frame (um);
    ``problems(scene)``: what is wrong with the keys the layout reads."""

    count: Callable[[SceneConfig], int]
    place: Callable[[SceneConfig, Callable[[], np.ndarray]], list[Placement]]
    problems: Callable[[SceneConfig], list[str]] = lambda sc: []


def _ring_problems(sc: SceneConfig) -> list[str]:
    few = [] if sc.n >= 1 else [f"scene.n must be at least 1, got {sc.n}"]
    return few + positive("scene.radius", sc.radius)


def _angled_problems(sc: SceneConfig) -> list[str]:
    wide = abs(sc.half_angle) < 90
    return positive("scene.separation", sc.separation) + (
        [] if wide else [f"scene.half_angle must lie within (-90, 90) degrees, got {sc.half_angle}"]
    )


def _list_problems(sc: SceneConfig) -> list[str]:
    if sc.flagella:
        return []
    return ["scene.layout = list needs scene.flagella: one entry per flagellum"]


LAYOUTS: dict[str, Layout] = {
    "single": Layout(lambda sc: 1, lambda sc, tip: layouts.single()),
    "ring": Layout(lambda sc: sc.n, lambda sc, tip: layouts.ring(sc.n, sc.radius), _ring_problems),
    "parallel": Layout(
        lambda sc: 2,
        lambda sc, tip: layouts.angled(sc.separation, 0.0),
        lambda sc: positive("scene.separation", sc.separation),
    ),
    "angled": Layout(
        lambda sc: 2, lambda sc, tip: layouts.angled(sc.separation, sc.half_angle), _angled_problems
    ),
    "central": Layout(
        lambda sc: 4,
        lambda sc, tip: layouts.central(tip(), sc.tilt, sc.tip_distance),
        lambda sc: positive("scene.tip_distance", sc.tip_distance),
    ),
    "list": Layout(
        lambda sc: len(sc.flagella),
        lambda sc, tip: [((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))] * len(sc.flagella),
        _list_problems,
    ),
}
