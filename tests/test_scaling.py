"""Scaling helpers against independent values (docs/physics.md §1, eqs. 5.1-5.2, 6.6-6.7)."""
import math

import numpy as np
import pytest
from scipy.integrate import quad

from wetbridge.scaling import Scales, film_to_liquid, liquid_loading, liquid_to_film


@pytest.mark.parametrize("h", [0.0, 0.0037, 0.04, 0.1, 0.3])
def test_film_volume_is_the_shell_integral(h):
    shell, _ = quad(lambda r: 4 * math.pi * r**2, 1.0, 1.0 + h, epsabs=1e-15, epsrel=1e-11)
    assert film_to_liquid(h) == pytest.approx(shell, rel=1e-10, abs=1e-15)


def test_film_liquid_round_trip_and_radius_scaling():
    h = np.linspace(0, 0.2, 41)
    assert np.allclose(liquid_to_film(film_to_liquid(h)), h, rtol=0, atol=1e-14)
    # dimensional film on R = 2e-3 m: L = R^3 L+
    assert film_to_liquid(0.05, radius=2e-3) == pytest.approx(8e-9 * film_to_liquid(0.05), rel=1e-14)


def test_negative_inputs_are_refused():
    with pytest.raises(ValueError, match="h\\+"):
        film_to_liquid(-0.01)
    with pytest.raises(ValueError, match="L\\+"):
        liquid_to_film(-1.0)


def test_polydisperse_scales_eq_5_1():
    s = Scales(R1=0.5, R2=1.0, sigma=0.07, mu_l=1e-3, rho_l=1000.0)
    assert s.R_eff == pytest.approx(2 * 0.5 / 1.5)
    assert s.t_ref == pytest.approx(s.R_eff * 1e-3 / 0.07)
    assert s.p_ref == pytest.approx(0.07 / s.R_eff)
    assert s.Oh == pytest.approx(1 / math.sqrt(s.Re))
    mono = Scales(R1=1e-3, R2=1e-3, sigma=0.072, mu_l=1e-3, rho_l=1000.0)
    assert mono.R_eff == pytest.approx(1e-3) and mono.Re == pytest.approx(0.072 * 1e-3 * 1000 / 1e-6)


def test_scales_refuse_bad_radii():
    with pytest.raises(ValueError, match="R1 <= R2"):
        Scales(R1=2.0, R2=1.0)
    with pytest.raises(ValueError, match="sigma"):
        Scales(R1=1.0, R2=1.0, sigma=0.0)


def test_liquid_loading():
    assert liquid_loading(0.2, 1.0) == (0.2, 0.1)
