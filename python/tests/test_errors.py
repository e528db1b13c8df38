"""Bad inputs raise ValueError with the command line's message, which names the flag or key
(and says what is allowed); never a Rust panic."""

import pytest

import railmodal


@pytest.mark.parametrize("call, key", [
    (lambda: railmodal.simulate(speed_kmh=-5), "--speed-kmh"),
    (lambda: railmodal.simulate(vehicle="lorry"), "--vehicle"),
    (lambda: railmodal.simulate(speedkmh=50), "--speedkmh"),
    (lambda: railmodal.simulate(rail_modes=2.5), "--rail-modes"),
    (lambda: railmodal.simulate(contact="no-such-table.rmct"), "--contact"),
    (lambda: railmodal.simulate({"track": {"sleeperz": 3}}), "sleeperz"),
    (lambda: railmodal.simulate({"run": {"speed_kmh": "fast"}}), "run.speed_kmh"),
    (lambda: railmodal.simulate(duration_s=0.1, output_rate_hz=0), "--output-rate-hz"),
    (lambda: railmodal.solve_contact(angle_rad=0.0, load_n=-1.0), "--load-n"),
    (lambda: railmodal.solve_contact(angle_rad=float("nan"), load_n=1e4), "--angle-deg"),
    (lambda: railmodal.solve_contact({"wheel_radius": 0.5}, angle_rad=0, load_n=1e4),
     "wheel_radius"),
    (lambda: railmodal.solve_contact({"poisson": 0.7}, angle_rad=0, load_n=1e4), "--poisson"),
    (lambda: railmodal.solve_contact({"flat": "square"}, angle_rad=0, load_n=1e4), "flat"),
    (lambda: railmodal.solve_contact(angle_rad=0, load_n=1e4, solver="lp"), "--solver"),
    (lambda: railmodal.hertz(0.0), "load"),
    (lambda: railmodal.sweep(out="x.rmct", angles_deg="1:0:2"), "--angles-deg"),
    (lambda: railmodal.sweep(out="x.rmct", loads_n=[2e4]), "--loads-n"),
    (lambda: railmodal.sweep({"sweep": {"angle": "1"}}, out="x.rmct"), "angle"),
    (lambda: railmodal.frf(x_m=100.0, fmax_hz=10), "--x-m"),
    (lambda: railmodal.frf(method="bem", fmax_hz=10), "--method"),
    (lambda: railmodal.frf(fmin_hz=10, fmax_hz=5), "--fmax-hz"),
    (lambda: railmodal.frf(f_hz=[-1.0, 10.0]), "f_hz"),
    (lambda: railmodal.frf(fmax_hz=10, rail=2), "rail"),
    (lambda: railmodal.frf(fmax_hz=10, rail=-1), "rail"),
    (lambda: railmodal.frf(fmax_hz=10, method="fe", elements_per_bay=-4), "--elements-per-bay"),
    (lambda: railmodal.sweep(out="x.rmct", threads=-1), "--threads"),
    (lambda: railmodal.sweep(out="x.rmct", threads=1.5), "--threads"),
    (lambda: railmodal.solve_contact(angle_rad=0, load_n=1e4, cells_across=-3), "cells_across"),
])
def test_bad_inputs_raise_value_error_naming_the_key(call, key):
    with pytest.raises(ValueError) as info:
        call()
    assert key in str(info.value)


def test_a_bad_force_model_names_the_argument(small_table_path):
    with pytest.raises(ValueError, match="model"):
        railmodal.read_table(small_table_path).law("spline")


@pytest.mark.parametrize("detached", [True, False])
def test_a_panic_in_library_code_is_a_runtime_error_not_a_crash(detached):
    # Long calls run detached from the GIL, short ones with it held: a panic in either is a
    # RuntimeError (an Exception), not PyO3's PanicException (a BaseException).
    with pytest.raises(RuntimeError, match="internal error in railmodal.*boom"):
        railmodal._native._panic_in_library_code("boom", detached)
    # The package still works afterwards.
    assert railmodal.hertz(1e4)["max_pressure_pa"] > 0


def test_frf_rail_modes_go_through_the_cli_parser():
    with pytest.raises(ValueError, match="--rail-modes"):
        railmodal.frf(fmax_hz=10, rail_modes=2.5)
    with pytest.raises(ValueError, match="--rail-modes"):
        railmodal.frf(fmax_hz=10, rail_modes="many")
    a = railmodal.frf(x_m=16.5, f_hz=[50.0, 400.0], rail_modes=20)
    b = railmodal.frf(x_m=16.5, f_hz=[50.0, 400.0], rail_modes="20")
    assert (a.h_m_per_n == b.h_m_per_n).all()


def test_a_failed_contact_case_is_advised_in_keyword_arguments_not_flags():
    # A mesh too fine for the solver's max_cells: the advice names solve_contact's own
    # arguments (contact_precompute::hints, Front::Python), where the CLI names its flags.
    with pytest.raises(ValueError) as info:
        railmodal.solve_contact(angle_rad=0.05, load_n=1e5, cell_size_m=[1e-7, 1e-7])
    message = str(info.value)
    assert "max_cells" in message and "cell_size_m" in message, message
    assert "--" not in message, message
