"""Polymorphic forms (Table I) and the reference shape of Eqs. (1)-(2)."""

import math

import numpy as np
import pytest

import flagsim
from flagsim.dynamics.rhs import Model
from flagsim.model.flagellum import Flagellum
from flagsim.model.geometry import reference_rod, segment_turns
from flagsim.model.polymorph import TABLE_I, Form, helix_from_strain
from flagsim.model.scene import build_scene

from .helix import fit_helix

# Table I of the paper, as printed: pitch, radius -> curvature, twist.
PRINTED = {"normal": (1.3097, -2.0845), "semicoiled": (2.1831, 0.9818), "curly1": (2.3757, 2.5268)}


@pytest.mark.parametrize("name", PRINTED)
def test_table_one_curvature_and_twist_from_pitch_and_radius(name):
    f = TABLE_I[name]
    kappa, tau = PRINTED[name]
    assert f.kappa0 == pytest.approx(kappa, abs=6e-5)
    assert f.tau0 == pytest.approx(tau, abs=6e-5)
    radius, pitch = helix_from_strain(f.kappa0, f.tau0)
    assert radius == pytest.approx(f.radius, rel=1e-12)
    assert pitch == pytest.approx(f.handedness * f.pitch, rel=1e-12)


@pytest.mark.parametrize("name", PRINTED)
def test_reference_shape_is_the_table_one_helix_on_the_motor_axis(name):
    f = TABLE_I[name]
    ref = reference_rod(f, 0.06, 9.0, 0.03)
    assert ref.X.shape == (303, 3) and ref.ds == pytest.approx(0.03)
    assert ref.n_hook == 2
    # hook: straight along the motor axis
    np.testing.assert_allclose(ref.X[:3, :2], 0.0, atol=1e-15)
    # segments of exactly ds, orthonormal right-handed triads
    np.testing.assert_allclose(np.linalg.norm(np.diff(ref.X, axis=0), axis=1), ref.ds, rtol=1e-13)
    DDt = np.einsum("kij,klj->kil", ref.D, ref.D)
    np.testing.assert_allclose(DDt, np.broadcast_to(np.eye(3), DDt.shape), atol=1e-13)
    np.testing.assert_allclose(np.linalg.det(ref.D), 1.0, atol=1e-13)
    # far from the ramp the centreline is the Table I helix about the z axis
    far = ref.X[:, 2] > 3.06  # the ramp exp(-2 u^2) is below 1e-7 of R there
    axis, point, radius, pitch = fit_helix(ref.X[far])
    assert abs(axis[2]) > 1 - 1e-6
    assert np.linalg.norm(point) < 1e-3
    assert radius == pytest.approx(f.radius, rel=2e-3)
    assert pitch == pytest.approx(f.handedness * f.pitch, rel=2e-3)
    # and the strain there is (0, kappa0, tau0) up to the discrete factor 2 sin(x/2)/x
    om = ref.omega0[far[:-1]]
    theta = math.hypot(f.kappa0, f.tau0) * float(ref.ds[-1])
    sinc = 2 * math.sin(theta / 2) / theta
    np.testing.assert_allclose(om[:, 0], 0.0, atol=1e-8)
    np.testing.assert_allclose(om[:, 1], sinc * f.kappa0, rtol=1e-3)
    np.testing.assert_allclose(om[:, 2], sinc * f.tau0, rtol=1e-3)


def test_reference_is_an_exact_discrete_equilibrium():
    scene = build_scene([Flagellum()], ds=0.03, eps=0.105)
    model = Model(scene)
    g, m = model.loads(scene.X0, scene.D0, 0.0)
    # compared with the loads of a 1 % bend of the same rod: round-off only
    assert np.abs(g).max() < 1e-12 * scene.flagella[0].stretch
    assert np.abs(m).max() < 1e-12 * scene.flagella[0].bend
    assert np.abs(model.energy(model.initial_state(), 0.0)).max() < 1e-25


def test_a_hook_of_its_own_spacing_keeps_the_helix_and_the_rest_state():
    """A filament at 0.06 um with the paper's hook in two segments of 0.03 um."""
    f = TABLE_I["normal"]
    ref = reference_rod(f, 0.06, 9.0, 0.06, hook_ds=0.03)
    np.testing.assert_allclose(ref.ds[:2], 0.03, rtol=1e-13)
    np.testing.assert_allclose(ref.ds[2:], 0.06, rtol=1e-13)
    assert ref.n_hook == 2 and ref.X.shape == (153, 3)
    np.testing.assert_allclose(np.linalg.norm(np.diff(ref.X, axis=0), axis=1), ref.ds, rtol=1e-13)
    np.testing.assert_allclose(ref.X[:3, :2], 0.0, atol=1e-15)  # the hook on the motor axis
    assert ref.X[2, 2] == pytest.approx(0.06, rel=1e-13)  # ... ending on a node
    _, _, radius, pitch = fit_helix(ref.X[ref.X[:, 2] > 3.06])
    assert radius == pytest.approx(f.radius, rel=2e-3)
    assert pitch == pytest.approx(f.handedness * f.pitch, rel=2e-3)
    scene = build_scene([Flagellum()], ds=0.06, eps=0.105, hook_ds=0.03)
    # a node stands for half of each of its segments
    np.testing.assert_allclose(scene.ds_node[:4], [0.03, 0.03, 0.045, 0.06], rtol=1e-13)
    g, m = Model(scene).loads(scene.X0, scene.D0, 0.0)
    assert np.abs(g).max() < 1e-12 * scene.flagella[0].stretch
    assert np.abs(m).max() < 1e-12 * scene.flagella[0].bend


@pytest.mark.parametrize("preset, ds", [("paper", 0.03), ("medium", 0.045)])
def test_the_paper_and_medium_presets_share_the_papers_blob_and_hook(preset, ds):
    """`resolution=medium` keeps the paper's blob and its 60 nm hook of two segments; only
    the filament's spacing differs (what that costs in accuracy: docs/accuracy.md)."""
    from omegaconf import OmegaConf

    from flagsim.config import compose
    from flagsim.config.build import build_scene_from, to_config

    cfg = compose([f"resolution={preset}"])
    scene = build_scene_from(to_config(OmegaConf.to_container(cfg, resolve=True)))
    assert scene.eps == pytest.approx(0.105, rel=1e-12)
    np.testing.assert_allclose(scene.ds[:2], 0.03, rtol=1e-12)
    np.testing.assert_allclose(scene.ds[2:], ds, rtol=1e-12)
    assert scene.ds.sum() == pytest.approx(9.06, rel=1e-12)


def test_custom_form_builds_its_own_helix():
    f = Form("wide", pitch=3.0, radius=0.5, handedness=+1)
    ref = reference_rod(f, 0.06, 12.0, 0.05)
    _, _, radius, pitch = fit_helix(ref.X[ref.X[:, 2] > 3.06])
    assert radius == pytest.approx(0.5, rel=3e-3)
    assert pitch == pytest.approx(3.0, rel=3e-3)


@pytest.mark.parametrize("pitch", [2.1611, 50.0, 1000.0], ids=["P2.16", "P50", "P1000"])
@pytest.mark.parametrize("radius", [0.0, 1e-4, 1e-2, 0.2161, 1.0])
def test_a_helix_of_any_radius_has_continuous_triads_its_frenet_frame_past_the_ramp(radius, pitch):
    """Any pitch and radius >= 0: orthonormal right-handed triads no more than 90 deg apart
    along a segment (a nearly straight helix once had one turning 176 deg inside its
    ramp), the rod at rest, and past the ramp the triads of the analytic helix
    X = (R cos au, R sin au, z), a = 2 pi H / P: tangent D^3 = X'/|X'|, normal
    D^1 = -(cos au, sin au, 0) (the radius 0: the motor's frame turned by the twist
    2 pi H / P per um), binormal D^2 = D^3 x D^1, the normal's sign one throughout."""
    form = Form("f", pitch=pitch, radius=radius, handedness=-1)
    a = form.wavenumber
    length = 6 * math.hypot(1.0, radius * a) + 2 * radius  # past z = 6 um, the ramp too
    ref = reference_rod(form, 0.06, length, 0.03)
    DDt = np.einsum("kij,klj->kil", ref.D, ref.D)
    np.testing.assert_allclose(DDt, np.broadcast_to(np.eye(3), DDt.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(ref.D), 1.0, atol=1e-12)
    assert segment_turns(ref.D, np.arange(ref.X.shape[0] - 1)).max() < 90.0
    scene = build_scene([Flagellum(form=form, filament_length=length)], ds=0.03, eps=0.105)
    g, m = Model(scene).loads(scene.X0, scene.D0, 0.0)
    assert np.abs(g).max() < 1e-10 * scene.flagella[0].stretch
    assert np.abs(m).max() < 1e-10 * scene.flagella[0].bend
    far = ref.X[:, 2] - 0.06 > 4.2  # exp(-2 u^2) < 1e-15 of R: the helix itself
    assert far.sum() > 40
    D1, D2, D3 = ref.D[far, 0], ref.D[far, 1], ref.D[far, 2]
    if radius == 0:
        turn = form.tau0 * (ref.s[far] - 0.06)
        np.testing.assert_allclose(D3, np.broadcast_to([0.0, 0.0, 1.0], D3.shape), atol=1e-15)
        normal = np.stack([np.cos(turn), np.sin(turn), 0 * turn], axis=1)
        np.testing.assert_allclose(D1, normal, atol=1e-9)
        return
    au = np.arctan2(-D3[:, 0], D3[:, 1])  # D^3 = (-R a sin au, R a cos au, 1) / |X'|
    np.testing.assert_allclose(D3[:, 2], 1 / math.hypot(1.0, radius * a), rtol=1e-12)
    np.testing.assert_allclose(np.unwrap(au), a * (ref.X[far, 2] - ref.X[far, 2][0]) + au[0],
                               atol=1e-3)  # fmt: skip
    normal = -np.stack([np.cos(au), np.sin(au), 0 * au], axis=1)
    sign = np.sign(np.einsum("ki,ki->k", D1, normal))
    assert (sign == sign[0]).all()
    np.testing.assert_allclose(D1, sign[:, None] * normal, atol=1e-9)
    np.testing.assert_allclose(D2, np.cross(D3, D1), atol=1e-12)


@pytest.mark.slow
def test_a_nearly_straight_helix_runs():
    """`+polymorph.forms.s={pitch:1000,radius:0.0001,handedness:-1}
    flagellum.filament.form=s` once stopped at step 0, the triads of one segment 176 deg
    apart; at the coarse spacing too, the implicit stepper at 1e-5 s."""
    form = {"s": {"pitch": 1000.0, "radius": 1e-4, "handedness": -1}}
    ds = flagsim.simulate(
        {
            "polymorph": {"forms": form},
            "flagellum": {"filament": {"form": "s", "length": 2.94}},
            "discretization": {"ds": 0.1},
            "solver": {"dt": 1e-5},
            "t_end": 2e-3,
        }
    )
    assert ds.attrs["complete"] == 1
    radial = np.hypot(ds.X.values[-1, 0, :, 0], ds.X.values[-1, 0, :, 1])
    assert radial.max() < 0.01  # nearly straight, still
