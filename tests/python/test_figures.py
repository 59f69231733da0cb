"""The characteristic-curve figures: written, loadable, and drawing what their labels say. Each
figure's plotted data are read back from the figure and checked against facts that do not come
from the drawing code: Virtual Muscle's relations (Brown, Cheng & Loeb 1996; Cheng, Brown & Loeb
2000: FL = 1 at L0, FV = 1 at rest and 0 at Vmax, activation 0 without firing and rising with
it), the energy rate as the sum of its three terms, the sign of mechanical power, the lumped
model's documented accuracy, and the energetics set named in the title."""
import matplotlib.image as mpimg
import numpy as np
import pytest

from vo2sim import _core
from vo2sim.reports.figures import muscle_curves
from vo2sim.muscle import load_energetics


def test_curves_write_loadable_pngs(cli, tmp_path):
    cli("muscle", "curves", "--quick", "--out", str(tmp_path), check=True)
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["activation_frequency.png", "energy_velocity.png", "fl_fv.png", "lumped_vs_discrete.png"]
    for p in tmp_path.iterdir():
        img = mpimg.imread(p)
        assert img.shape[0] > 200 and img.shape[1] > 400


@pytest.fixture
def drawn(monkeypatch, tmp_path):
    """draw(function, **kw) -> the matplotlib Figure the function would have saved."""
    figures = {}

    def keep(fig, out_dir, name):
        figures[name] = fig
        return name

    monkeypatch.setattr(muscle_curves, "save_figure", keep)

    def draw(function, **kw):
        return figures[function(str(tmp_path), **kw)]
    return draw


def _line(ax, label):
    (line,) = [l for l in ax.get_lines() if l.get_label() == label]
    return np.asarray(line.get_xdata(), dtype=float), np.asarray(line.get_ydata(), dtype=float)


def test_force_length_and_force_velocity_have_virtual_muscles_fixed_points(drawn):
    fig = drawn(muscle_curves.draw_fl_fv, n=261)  # L in steps of 0.005
    fl, fv = fig.axes
    db = _core.FiberTypeDatabase.human_vm401()
    for t in ("slow", "fast"):
        L, F = _line(fl, t)
        assert abs(L[np.argmax(F)] - 1.0) <= 0.005 and F.max() == pytest.approx(1.0, abs=1e-3)
        V, F = _line(fv, f"{t}, L = 1")
        assert V[0] == pytest.approx(getattr(db, t).Vmax_L0_per_s) and F[0] == pytest.approx(0.0, abs=1e-9)
        assert np.interp(0.0, V, F) == pytest.approx(1.0, abs=1e-2)
        assert np.all(np.diff(F[V < 0]) > 0)  # force rises as shortening slows


def test_activation_rises_with_firing_from_zero(drawn):
    fig = drawn(muscle_curves.draw_activation_frequency, n=81)
    for ax in fig.axes:
        for label in ("L = 0.8", "L = 1.0", "L = 1.2"):
            f, A = _line(ax, label)
            assert f[0] == 0 and A[0] == pytest.approx(0.0, abs=1e-12)
            assert np.all(np.diff(A) >= -1e-12) and A.max() <= 1.0 + 1e-12 and A[-1] > 0.5


def test_energy_rate_is_its_terms_and_power_has_the_sign_of_shortening(drawn):
    fig = drawn(muscle_curves.draw_energy_velocity, n=41)
    assert load_energetics(None).name in fig._suptitle.get_text()
    for ax in fig.axes:
        V, total = _line(ax, "total")
        terms = sum(_line(ax, name)[1] for name in ("activation", "cross-bridge", "recovery"))
        np.testing.assert_allclose(total, terms, rtol=1e-9)
        _, power = _line(ax, "mechanical power")
        assert np.all(power[(V < -0.05) & (V > V[0] + 0.05)] > 0) and np.all(power[V > 0.05] < 0)
        assert power[0] == pytest.approx(0.0, abs=1e-6 * np.abs(power).max())  # no force at Vmax


def test_lumped_against_discrete_draws_both_forces_and_their_difference(drawn):
    fig = drawn(muscle_curves.draw_lumped_vs_discrete, units=50, n=21)
    forces, difference = fig.axes
    U, Fd = _line(forces, "natural discrete (50 units per type)")
    _, Fl = _line(forces, "lumped (Tsianos 2012)")
    # Unexcited, only the passive tissue pulls at L0 (6e-5 F0); then force rises with excitation.
    assert 0 <= Fd[0] < 1e-3 and Fl[0] == pytest.approx(Fd[0], rel=1e-6)
    assert np.all(np.diff(Fd) >= 0) and np.all(np.diff(Fl) >= 0)
    (line,) = [l for l in difference.get_lines() if l.get_color() == "#e7298a"]
    sel = U >= 0.05
    np.testing.assert_allclose(line.get_ydata(), 100 * (Fl[sel] - Fd[sel]) / Fd[sel], rtol=1e-12)
    assert np.all(np.abs(line.get_ydata()[U[sel] >= 0.2]) <= 8.0)  # the lumped model's documented bound
