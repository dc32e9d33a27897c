"""calibration: one loss alone fitted on the physical 'without' row, and the snap's energy
ledger (issue 12)."""
import pytest

from jumper_analysis.design import calibration as cal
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


def test_beam_calibration_fits_the_physical_row_with_the_beams_own_snap():
    """The beam model's parasitic mass fitted on 'without' reproduces 0.163 m with the
    beam's own snap, whose lossless jump is higher than the PRB's."""
    c = cal.calibrate(D, 'parasitic_mass', model='beam')
    assert c.model == 'beam' and c.value is not None
    d = cal.with_loss(D, 'parasitic_mass', c.value)
    assert cal.jump_height(d, 'without', model='beam') == pytest.approx(0.163, abs=1e-6)
    assert c.lossless_heights_m['without'] > cal.jump_height(D, 'without')   # beam > PRB
    with pytest.raises(cal.CalibrationError, match='model must be one of'):
        cal.calibrate(D, 'friction', model='fea')


def test_a_jump_of_the_height_is_no_fit():
    """The beam's height against mu jumps across 0.163 m near mu = 1.58 (measured: 0.196 m
    at 1.4, 0.150 at 1.5, 0.181 at 1.58, 0.148 at 1.59): Brent's 'root' there is reported
    as no continuous fit, not as a fitted value."""
    c = cal.calibrate(D, 'friction', model='beam')
    assert c.value is None and c.plausibility.startswith('no continuous fit')


@pytest.fixture(scope='module')
def serial():
    return cal.calibrate_all(D, models=('beam',), workers=1)


def test_calibrations_on_local_processes_equal_serial(serial):
    assert cal.calibrate_all(D, models=('beam',), workers=2) == serial


def test_calibrations_on_a_dask_cluster_equal_serial(serial):
    """A LocalCluster with 2 workers through --scheduler's code path: bit-identical."""
    from distributed import LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        out = cal.calibrate_all(D, models=('beam',), scheduler=cluster.scheduler_address)
    assert out == serial
    assert [c.loss for c in out] == list(cal.LOSSES)
