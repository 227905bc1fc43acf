"""Several flagella: layouts, one packed state, contact, tracers."""

import math

import numpy as np
import pytest

import flagsim
from flagsim.config.build import ConfigError, build_scene_from, to_config
from flagsim.dynamics.rhs import Model

from .conftest import COARSE

SHORT = {"flagellum": {"filament": {"length": 2.94}}, **COARSE}


def scene_of(**cfg):
    return build_scene_from(to_config({**SHORT, **cfg}))


def test_ring_puts_n_motors_on_the_circle():
    scene = scene_of(scene={"layout": "ring", "n": 3, "radius": 0.8644})
    motors = np.array([fl.motor.position for fl in scene.flagella])
    np.testing.assert_allclose(np.linalg.norm(motors, axis=1), 0.8644)
    np.testing.assert_allclose(
        np.linalg.norm(motors - np.roll(motors, 1, 0), axis=1), 0.8644 * math.sqrt(3)
    )
    for f in range(3):  # every flagellum is its own reference shape, moved to its motor
        np.testing.assert_allclose(
            scene.view(scene.X0, f) - motors[f], scene.view(scene.X0, 0) - motors[0], atol=1e-12
        )


@pytest.mark.parametrize("phi", [5.0, 20.0])
def test_angled_axes_make_twice_phi(phi):
    scene = scene_of(scene={"layout": "angled", "half_angle": phi, "separation": 1.0})
    a, b = (np.asarray(fl.motor.axis) for fl in scene.flagella)
    assert math.degrees(math.acos(a @ b)) == pytest.approx(2 * phi)
    # the tethered triads carry the tilt: D^3 of each motor node is its axis
    np.testing.assert_allclose(scene.D0[scene.motor_node[0], 2], a, atol=1e-14)


def test_central_layout_starts_the_tips_at_the_given_distance():
    scene = scene_of(scene={"layout": "central", "tilt": 15.0, "tip_distance": 2.45})
    tips = scene.X0[scene.offsets[1:] - 1]
    np.testing.assert_allclose(np.linalg.norm(tips[:3] - tips[3], axis=1), 2.45, rtol=0.05)
    assert np.mean(np.linalg.norm(tips[:3] - tips[3], axis=1)) == pytest.approx(2.45, rel=1e-6)
    tilt = [math.degrees(math.acos(fl.motor.axis[2])) for fl in scene.flagella]
    np.testing.assert_allclose(tilt, [15, 15, 15, 0], atol=1e-9)


def test_per_flagellum_settings_and_one_packed_state():
    scene = scene_of(
        scene={
            "layout": "list",
            "flagella": [
                {"position": [0, 0, 0], "axis": [0, 0, 1]},
                {
                    "position": [2, 0, 0],
                    "axis": [0, 1, 1],
                    "hook_length": 0.3,
                    "form": "curly1",
                    "filament_length": 1.94,
                },
            ],
        }
    )
    assert scene.n_flagella == 2
    assert scene.offsets.tolist() == [0, 31, 31 + 23]
    assert scene.seg.size == 30 + 22  # no segment joins the two rods
    second = scene.flagella[1]
    assert second.form.name == "curly1" and second.hook_length == 0.3
    np.testing.assert_allclose(second.motor.axis, [0, 1 / math.sqrt(2), 1 / math.sqrt(2)])
    assert np.all(scene.owner[:31] == 0) and np.all(scene.owner[31:] == 1)


@pytest.mark.parametrize(
    "cfg, message",
    [
        ({"scene": {"layout": "ring", "n": 0}}, "scene.n must be at least 1"),
        ({"scene": {"layout": "hexagon"}}, "unknown layout 'hexagon'"),
        ({"scene": {"layout": "list"}}, "needs scene.flagella"),
        ({"polymorph": {"start": 0.1, "sequence": ["curly9"]}}, r"polymorph.sequence\[0\]"),
        ({"polymorph": {"flagella": [3]}}, "index 3 is not one of the 1 flagella"),
        (
            {"scene": {"layout": "parallel", "flagella": [{"hook_length": 9.0}]}},
            r"scene.flagella\[0\]: hook",
        ),
    ],
)
def test_bad_scenes_are_refused_by_name(cfg, message):
    with pytest.raises(ConfigError, match=message):
        to_config({**SHORT, **cfg})


def min_distance_between(ds):
    X = ds.X.values
    return np.linalg.norm(X[:, 0, :, None] - X[:, 1, None, :], axis=-1).min(axis=(1, 2))


@pytest.mark.slow
def test_contact_keeps_flagella_apart_when_they_are_pushed_together():
    """Axes leaning 12 degrees toward each other: the turning helices run into each other."""
    cfg = {
        **SHORT,
        "t_end": 0.03,
        "output": {"every": 2e-4},
        "scene": {"layout": "angled", "half_angle": -12.0, "separation": 1.2},
    }
    d_m = 0.08
    with_contact = min_distance_between(flagsim.simulate(cfg))
    without = min_distance_between(flagsim.simulate({**cfg, "contact": {"stiffness": 1e-3}}))
    assert without.min() < d_m / 4  # they really are pushed together ...
    assert with_contact.min() >= d_m / 2  # ... and the repulsion holds them apart
    assert with_contact[-10:].min() > 0.9 * d_m


def test_flagella_overlapping_at_the_start_are_refused_by_name():
    for scene in ({"layout": "ring", "radius": 0.01}, {"layout": "parallel", "separation": 0.05}):
        with pytest.raises(ConfigError, match=r"flagella 0 and [13] overlap .* contact\.distance"):
            scene_of(scene=scene)


def test_no_contact_search_with_one_flagellum_or_far_apart():
    one = Model(scene_of())
    one.loads(one.scene.X0, one.scene.D0, 0.0)
    assert not one._contact
    far = Model(scene_of(scene={"layout": "parallel", "separation": 5.0}))
    g, _ = far.loads(far.scene.X0, far.scene.D0, 0.0)
    assert far._contact and far.contact_pairs == 0
    near = Model(scene_of(scene={"layout": "parallel", "separation": 0.3}))
    X = near.scene.X0.copy()
    X[near.scene.owner == 1, 0] -= 0.25  # pushed within D_m of each other
    g, _ = near.loads(X, near.scene.D0, 0.0)
    assert near.contact_pairs > 0
    np.testing.assert_allclose(g.sum(0), 0.0, atol=1e-12)  # equal and opposite


RING = [[0.6 * math.cos(a), 0.6 * math.sin(a), z] for z in (0.0, 1.5, 2.5) for a in (0, 2, 4)]


@pytest.fixture(scope="module")
def with_tracers():
    cfg = {**SHORT, "t_end": 0.01, "output": {"every": 5e-4}}
    return flagsim.simulate({**cfg, "tracers": {"points": RING}}), flagsim.simulate(cfg)


def test_tracers_exert_no_force(with_tracers):
    a, b = with_tracers
    np.testing.assert_array_equal(a.X.values, b.X.values)
    assert a.tracers.shape == (a.sizes["time"], 9, 3) and "tracers" not in b


def test_tracers_swirl_with_the_filament_and_against_the_motor(with_tracers):
    """Fluid beside a flagellum turned CCW turns CCW; at the motor it turns the other way,
    the counter-rotation of the motor's reaction (motor.tether_reaction_on_fluid)."""
    P = with_tracers[0].tracers.values
    turn = np.unwrap(np.arctan2(P[:, :, 1], P[:, :, 0]), axis=0)
    turned = (turn[-1] - turn[0]).reshape(3, 3)
    assert np.all(turned[0] < 0)  # z = 0: at the motor
    assert np.all(turned[1:] > 0)  # z = 1.5, 2.5 um: beside the filament


def test_seeded_tracers_start_in_their_cylinder():
    scene = scene_of(tracers={"count": 50, "radius": 1.0, "height": 2.0})
    P = scene.tracers0
    assert P.shape == (50, 3)
    assert np.all(np.hypot(P[:, 0], P[:, 1]) <= 1.0) and np.all((P[:, 2] >= 0) & (P[:, 2] <= 2))


@pytest.mark.slow
def test_flagella_interact_through_the_fluid_and_the_interaction_decays_as_a_dipoles():
    """Two parallel flagella move unlike a lone one, the more the closer.  Each rod with its
    point motor, which returns the tether's reaction to the fluid, puts no net force on it,
    so a neighbour's flow falls off as a force dipole's, 1/r^2: from 10 to 100 um apart the
    difference falls ~100x (a Stokeslet's 1/r: 10x).  Coarse, 5 ms."""
    cfg = {**COARSE, "t_end": 5e-3, "output": {"every": 1e-3}}

    def own_motion(scene: dict) -> np.ndarray:  # flagellum 0 about its motor, (time, point, xyz)
        X = flagsim.simulate({**cfg, "scene": scene}).X.values[:, 0]
        return X - X[0, 0]

    alone = own_motion({"layout": "single"})
    apart = {
        sep: np.abs(own_motion({"layout": "parallel", "separation": sep}) - alone).max()
        for sep in (1.2, 10.0, 100.0)
    }
    assert apart[1.2] > 0.03  # um: a neighbour 1.2 um away (Fig. 10's) matters
    assert apart[1.2] > 20 * apart[10.0]
    assert apart[10.0] > 50 * apart[100.0]


def test_the_cell_list_finds_exactly_the_close_pairs_of_different_flagella():
    """Against all N^2 distances, on Fig. 8's tight bundle (hundreds of pairs within D_m)
    and at twice the cell size (6500 pairs)."""
    from pathlib import Path

    from flagsim.kernels.contact import close_pairs

    X = np.load(Path(__file__).parent / "data" / "fig8_tight_bundle.npz")["X"]
    owner = np.repeat(np.arange(4), X.shape[0] // 4)
    for dm in (0.1, 0.2):
        d = np.linalg.norm(X[:, None] - X[None], axis=-1)
        i = np.arange(X.shape[0])
        brute = np.argwhere((d < dm) & (owner[:, None] != owner) & (i[:, None] < i))
        found = close_pairs(X, owner, dm)
        assert len(brute) > 20
        assert sorted(map(tuple, found)) == sorted(map(tuple, brute))
