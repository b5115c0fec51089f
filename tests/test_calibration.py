"""The tone calibration of round dots (stipple/calibration.py): how its tables are measured and
inverted. The tone it gives is measured in tests/test_round_dots.py."""

from __future__ import annotations

import numpy as np
import pytest

from stipple import calibration


@pytest.mark.parametrize("power", [1.0, 1.8])
def test_the_inversion_follows_the_bend_of_the_ink_curve_between_measured_lambdas(power):
    """Between two measured lambdas (23 % apart) the ink curve bends; a chord between them reads
    the lambda of a tone off by up to 1.3 % on the curve of randomly placed discs, 1 - exp(-lambda),
    and 1.7 % on a steeper one, as thinning makes it (dense tones of 4 px dots were up to 0.015
    dark from it). The monotone cubic in log lambda follows them to 0.03 % and 0.15 %."""
    cover = np.linspace(0.0, 1.0, calibration.COVER_STEPS)
    ink = 1.0 - np.exp(-calibration.LAMBDAS ** power)
    table = calibration.invert(ink[None])[0]
    exact = (-np.log(1.0 - cover[1:-1])) ** (1.0 / power)
    wanted = (cover[1:-1] >= 0.05) & (cover[1:-1] <= 0.95)
    error = np.abs(table[1:-1] / exact - 1.0)[wanted]
    assert error.max() <= 0.003, error.max()
    assert table[0] == 0.0  # no ink wanted, no dots


def test_the_inversion_keeps_the_table_rising_where_a_measured_curve_dips():
    """A measurement is noisy: where the ink measured at a larger lambda comes out less, the
    table still asks for more dots for more ink, never fewer."""
    ink = 1.0 - np.exp(-calibration.LAMBDAS)
    ink[20] -= 0.03
    table = calibration.invert(ink[None])[0]
    assert np.all(np.diff(table) >= 0.0)
    # more ink than was ever measured asks for the most dots measured
    assert table[-1] == pytest.approx(calibration.LAMBDAS[-1])


@pytest.mark.parametrize("close", [False, True])
def test_each_phase_table_is_measured_at_its_own_phase(gl, close):
    """The zooms of a table are moved together so that their phases fall on 0, 1/n, 2/n, ...:
    the shader then reads at each phase what was measured there, not a mix of the zooms either
    side (a mix that missed by 0.013 at I = 0.3 where the close-up tone swings fastest)."""
    zooms = calibration.CLOSE_ZOOMS if close else calibration.ZOOMS
    _, phases = calibration.measure_ink("blue", 0, 4.0, size=96, lambdas=[0.5],
                                        tilts=np.array([1.0, 0.5]), zooms=zooms, close=close)
    count = len(zooms)
    for row in phases:
        steps = row * count
        assert np.allclose(steps, np.round(steps), atol=1e-6), row
        assert sorted(np.round(steps).astype(int) % count) == list(range(count)), row


def test_the_ink_of_an_evenly_shaded_surface_rises_smoothly_with_the_dots_asked_for(gl):
    """On a flat quad every tile asks for the same thinning distance, stored in steps of 1/127 of
    its range; rounded alike, every tile's distance moved at once, and the ink with it, in
    steps of up to 0.023 between lambdas 0.5 % apart, which the calibration's samples, 23 %
    apart, cannot follow. Each dot rounds by a threshold of its own (lib/dot_tiles.glsl
    pack_dot), and the ink rises smoothly: measured, steps of at most 0.009 and 0.005 off a
    smooth curve (0.023 and 0.013 rounded alike)."""
    lambdas = np.geomspace(0.70, 0.90, 41)  # 4 px dots at 25 to 35 % paper
    ink, _ = calibration.measure_ink("blue", 0, 4.0, lambdas=lambdas, tilts=np.array([1.0]),
                                     zooms=(2 ** 0.5,))
    curve = ink[0, 0]
    smooth = np.polyval(np.polyfit(np.log(lambdas), curve, 2), np.log(lambdas))
    assert np.diff(curve).max() <= 0.013, np.diff(curve).max()
    assert np.abs(curve - smooth).max() <= 0.008, np.abs(curve - smooth).max()
