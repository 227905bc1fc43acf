"""Every ``scene.layout`` in one registry: how many flagella it places, where, and the
checks of the keys it reads.  The placements themselves are the paper's layouts,
:mod:`flagsim.model.layouts`."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from flagsim.config.checks import positive
from flagsim.model import layouts
from flagsim.model.body import rear_mount, side_mounts
from flagsim.model.layouts import Placement

if TYPE_CHECKING:
    from flagsim.config.schema import BodyConfig, SceneConfig


@dataclass(frozen=True)
class Layout:
    """``count(scene)``: flagella placed; ``place(scene, tip, body)``: their (position um,
    unit axis), ``tip()`` giving the reference flagellum's free end in its motor frame (um),
    ``body()`` the cell body's :class:`~flagsim.config.schema.BodyConfig` (only the body
    layout reads it); ``problems(scene)``: what is wrong with the keys the layout reads."""

    count: Callable[[SceneConfig], int]
    place: Callable[[SceneConfig, Callable[[], np.ndarray], Callable[[], Any]], list[Placement]]
    problems: Callable[[SceneConfig], list[str]] = lambda sc: []


def on_body(sc: SceneConfig, body: BodyConfig) -> list[Placement]:
    """The motors on the cell body centred at ``body.center``: one at the rear pole
    (scene.n = 1), or scene.n over its side (:func:`flagsim.model.body.side_mounts`)."""
    shape = body.shape_model()
    if sc.n == 1:
        mounts = (rear_mount(shape),)
    else:
        mounts = side_mounts(shape, sc.n, body.tilt, body.span, body.phase)
    center = np.asarray(body.center, float)
    return [(tuple((center + m.position).tolist()), m.axis) for m in mounts]


def _count_problems(sc: SceneConfig) -> list[str]:
    return [] if sc.n >= 1 else [f"scene.n must be at least 1, got {sc.n}"]


def _ring_problems(sc: SceneConfig) -> list[str]:
    return _count_problems(sc) + positive("scene.radius", sc.radius)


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
    "single": Layout(lambda sc: 1, lambda sc, tip, body: layouts.single()),
    "ring": Layout(
        lambda sc: sc.n, lambda sc, tip, body: layouts.ring(sc.n, sc.radius), _ring_problems
    ),
    "parallel": Layout(
        lambda sc: 2,
        lambda sc, tip, body: layouts.angled(sc.separation, 0.0),
        lambda sc: positive("scene.separation", sc.separation),
    ),
    "angled": Layout(
        lambda sc: 2,
        lambda sc, tip, body: layouts.angled(sc.separation, sc.half_angle),
        _angled_problems,
    ),
    "central": Layout(
        lambda sc: 4,
        lambda sc, tip, body: layouts.central(tip(), sc.tilt, sc.tip_distance),
        lambda sc: positive("scene.tip_distance", sc.tip_distance),
    ),
    "body": Layout(lambda sc: sc.n, lambda sc, tip, body: on_body(sc, body()), _count_problems),
    "list": Layout(
        lambda sc: len(sc.flagella),
        lambda sc, tip, body: [((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))] * len(sc.flagella),
        _list_problems,
    ),
}
