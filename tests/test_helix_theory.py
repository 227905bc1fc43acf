"""Resistive-force and slender-body helix theory against known limits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flagsim.analysis import helix_theory as ht

MU = 1.0e-6  # water, g/(um s)
NORMAL = (0.2161, 2.1611, 9.0)  # Table I's normal helix (R, pitch um) and a 9 um filament


def test_normal_over_tangential_drag_tends_to_two():
    for coeffs in (ht.gray_hancock, lambda r, p, mu: ht.lighthill(r, p, 0.2, mu)):
        xt, xn = coeffs(1e-3, 2.0, MU)
        thin = coeffs(1e-60, 2.0, MU)
        assert 1.0 < xn / xt < 2.0
        assert thin[1] / thin[0] == pytest.approx(2.0, rel=0.02)


@pytest.mark.parametrize("coeffs", ["gray_hancock", "lighthill", "sbt"])
def test_propulsion_matrix_symmetric_positive_definite(coeffs):
    r = 0.02
    if coeffs == "sbt":
        m = ht.slender_body_matrix(r, *NORMAL, MU)
    else:
        xi = (
            ht.gray_hancock(r, 2.1611, MU)
            if coeffs == "gray_hancock"
            else ht.lighthill(r, 2.1611, 0.2161, MU)
        )
        m = ht.propulsion_matrix(*xi, *NORMAL)
    assert m[0, 1] == m[1, 0]
    assert np.all(np.linalg.eigvalsh(m) > 0)


def test_chirality_sets_the_sign_of_thrust():
    # a left-handed helix turned right-handedly about its axis pushes fluid along the axis
    xi = ht.gray_hancock(0.02, 2.1611, MU)
    left = ht.propulsion_matrix(*xi, *NORMAL, chirality=-1)
    right = ht.propulsion_matrix(*xi, *NORMAL, chirality=+1)
    assert left[0, 1] > 0
    assert right[0, 1] == pytest.approx(-left[0, 1])
    assert ht.slender_body_matrix(0.02, *NORMAL, MU, chirality=-1)[0, 1] > 0


def test_straight_rod_gives_no_thrust_and_its_axial_drag():
    r, length = 0.01, 9.0
    m = ht.slender_body_matrix(r, 1e-7, 2.0, length, MU)
    assert abs(m[0, 1]) < 1e-9 * m[0, 0]
    # a slender cylinder's axial drag, aspect p = L / 2r (Tirado & Garcia de la Torre 1979)
    p = length / (2 * r)
    cylinder = 2 * math.pi * MU * length / (math.log(p) - 0.207 + 0.980 / p - 0.133 / p**2)
    assert m[0, 0] == pytest.approx(cylinder, rel=0.02)
    xi = ht.gray_hancock(r, 2.0, MU)
    rft = ht.propulsion_matrix(*xi, 1e-7, 2.0, length)
    assert abs(rft[0, 1]) < 1e-9 * rft[0, 0]
    assert rft[0, 0] == pytest.approx(length * xi[0])


def test_blob_equivalent_radius_matches_a_regularized_stokeslet_line():
    # the regularized Stokeslet of Eq. (15) along a long straight line, summed finely, moves
    # the line as Lighthill's slender body of radius eps / sqrt(e) does
    eps, half = 0.1, 200.0
    sig = np.linspace(-half, half, 400_001)
    h = sig[1] - sig[0]
    r2 = sig**2 + eps**2
    tangential = np.sum((2 * sig**2 + 2 * eps**2) / r2**1.5) * h
    normal = np.sum((sig**2 + 2 * eps**2) / r2**1.5) * h
    delta = ht.equivalent_radius(eps) * math.sqrt(math.e) / 2
    assert tangential == pytest.approx(4 * math.log(half / delta), rel=1e-3)
    assert normal == pytest.approx(2 * math.log(half / delta) + 2, rel=1e-3)
    # the rotlet's spin about the tangent: its 1/2 curl on the line, integrated
    spin = (
        np.sum((2.5 * eps**4 + 3.5 * eps**2 * sig**2 + sig**4) / r2**3.5) * h / (8 * math.pi * MU)
    )
    assert 1.0 / spin == pytest.approx(ht.spin_drag(eps, MU), rel=1e-3)


def _cell(rate=2 * math.pi * 100.0, a=1.0):
    m = ht.slender_body_matrix(0.05, *NORMAL, MU)
    return m, ht.swimmer(m, a, MU, rate)


def test_swimmer_is_linear_in_motor_rate():
    _, one = _cell(100.0)
    _, two = _cell(250.0)
    for f in ("speed", "body_rate", "filament_rate", "motor_torque"):
        assert getattr(two, f) == pytest.approx(2.5 * getattr(one, f), rel=1e-12)


def test_swimmer_balances_force_and_torque():
    a, rate = 1.0, 2 * math.pi * 100.0
    m, s = _cell(rate, a)
    assert s.filament_rate - s.body_rate == pytest.approx(rate)
    # the motor's torque on the fluid through the filament is the body's rotational drag
    assert s.motor_torque == pytest.approx(-8 * math.pi * MU * a**3 * s.body_rate, rel=1e-12)
    # the helix's thrust is the body's drag
    thrust = m[0, 0] * s.speed + m[0, 1] * s.filament_rate
    assert thrust == pytest.approx(-6 * math.pi * MU * a * s.speed, rel=1e-12)
    # a normal filament turned CCW (right-handed about the axis into the filament) pushes
    # the cell against that axis, and the body rolls against the filament
    assert s.speed < 0 and s.body_rate < 0 < s.filament_rate


def test_huge_body_holds_still_and_takes_the_tethered_torque():
    rate = 2 * math.pi * 100.0
    _, free = _cell(rate)
    m, s = _cell(rate, a=1e3)
    assert abs(s.speed) < 1e-2 * abs(free.speed) and abs(s.body_rate) < 1e-6 * rate
    assert s.motor_torque == pytest.approx(m[1, 1] * rate, rel=1e-4)


def test_body_flow_fades_with_distance_and_slows_a_near_cell():
    r, a, rate = 0.05, 1.0, 2 * math.pi * 100.0
    alone = ht.swimmer(ht.slender_body_matrix(r, *NORMAL, MU), a, MU, rate)
    far = ht.coupled_swimmer(r, *NORMAL, MU, a, 1e4, rate)
    near = ht.coupled_swimmer(r, *NORMAL, MU, a, 0.06, rate)
    for f in ("speed", "body_rate", "filament_rate", "motor_torque"):
        assert getattr(far, f) == pytest.approx(getattr(alone, f), rel=1e-3)
    assert near.filament_rate - near.body_rate == pytest.approx(rate)
    # the helix draws fluid backwards past the body it drives: close-coupled, it swims slower
    assert alone.speed < near.speed < 0
