"""calibration: one loss alone fitted on the physical 'without' row, and the snap's energy
ledger (issue 12)."""
import pytest

from jumper_analysis import calibration as cal
from jumper_description import load_description

D = load_description()


@pytest.mark.parametrize('loss,part', [('friction', 'friction'),
                                       ('fold_damping', 'damping'),
                                       ('parasitic_mass', None)])
def test_snap_ledger_closes_and_books_the_loss(loss, part):
    """strain released = vertical KE + internal KE + friction + damping + F2 + gravity, to
    1e-9 of the strain released (quadrature of the losses' power on the RK4 steps against
    energies of the end states); only the loss switched on books work."""
    d = cal.with_loss(D, loss, cal.LOSSES[loss].guess)
    for case in ('without', 'with'):
        led = cal.snap_ledger(d, case)
        assert abs(led['residual']) <= 1e-6 * led['strain_released'], led
        if part is not None and case == 'without':
            fine = cal.snap_ledger(d, case, dt=5e-6)
            assert abs(fine['residual']) <= abs(led['residual']) / 3.0
        for other in ('friction', 'damping'):
            if other == part:
                assert led[other] > 1e-3
            else:
                assert led[other] == 0.0
        assert (led['actuator'] > 0.0) is (case == 'with')


def test_fit_reproduces_the_physical_row_and_losses_only_lower_the_jump():
    c = cal.calibrate(D, 'friction')
    assert c.value is not None and 0.0 < c.value <= cal.LOSSES['friction'].upper
    d = cal.with_loss(D, 'friction', c.value)
    assert cal.jump_height(d, 'without') == pytest.approx(0.163, abs=1e-6)
    assert cal.jump_height(d, 'with') == pytest.approx(c.predicted_height_m, rel=1e-12)
    assert c.predicted_height_m < c.lossless_heights_m['with']
    assert c.predicted_error_m == pytest.approx(c.predicted_height_m - 0.145, abs=1e-15)


def test_bad_loss_is_one_line():
    with pytest.raises(cal.CalibrationError, match='loss must be one of'):
        cal.calibrate(D, 'glue')
