"""Contact tables from Python: the arrays are the .npy export's, the law is the Rust
interpolation's, bit for bit; damaged files raise TableError."""

import json
import math

import numpy as np
import pytest

import railmodal
from conftest import bits_equal


def test_a_table_read_in_python_equals_the_npy_export_exactly(small_table_path, run_tool,
                                                              tmp_path):
    run_tool("contact-precompute", "export", small_table_path, "--npy", tmp_path)
    table = railmodal.read_table(small_table_path)
    files = {p.stem: p for p in tmp_path.glob("*.npy")}
    assert set(files) == set(table.ARRAYS)
    for name, path in files.items():
        exported = np.load(path)
        assert bits_equal(getattr(table, name), exported), name
    assert table.arrays().keys() == files.keys()
    header = json.loads((tmp_path / "header.json").read_text())
    assert table.header == header
    assert table.header["geometry"]["wheel_transverse_radius_m"] is None  # inf, as in JSON
    assert table.shape == (11, 3)
    assert table.elastic_approach_m.shape == (11, 3)
    assert table.patch_x_m.shape == (11, 3, 2)
    assert table.cells.dtype == np.int64


def _law_points(table):
    """(alpha, delta, force) covering table angles, between them, outside the angle range,
    and approaches and forces below, inside and above the tabulated range; plus loss of
    contact and NaN."""
    a = table.angles_rad
    alphas = np.concatenate([a, 0.5 * (a[1:] + a[:-1]), [a[0] - 0.01, a[-1] + 0.2, math.pi,
                                                        -3.0, 7.0]])
    d = table.elastic_approach_m
    deltas = np.array([0.0, -1e-6, 0.3 * d.min(), d.min(), np.median(d), d.max(),
                       2.0 * d.max(), 1.234567e-5])
    forces = np.array([0.0, 5e3, 20e3, 40e3, 60e3, 99.9e3, 120e3, 400e3])
    alpha, delta = np.meshgrid(alphas, deltas, indexing="ij")
    force = np.broadcast_to(forces, alpha.shape)
    pts = np.stack([alpha.ravel(), delta.ravel(), force.ravel()], axis=1)
    return np.vstack([pts, [[np.nan, 1e-5, 1e4], [0.01, np.nan, np.nan]]])


@pytest.mark.parametrize("model", ["fit", "raw"])
def test_law_force_agrees_with_the_rust_interpolation_bit_for_bit(small_table_path, exe,
                                                                  model):
    import subprocess

    table = railmodal.read_table(small_table_path)
    pts = _law_points(table)
    text = "".join(f"{float(a)!r},{float(d)!r},{float(f)!r}\n" for a, d, f in pts)
    done = subprocess.run([exe("law_eval"), str(small_table_path), model], input=text,
                          capture_output=True, text=True, check=True)
    lines = done.stdout.splitlines()
    expected = np.array([[float(v) for v in line.split(",")] for line in lines[:-1]])
    counts = [int(v) for v in lines[-1].split(",")[1:]]

    law = table.law(model)
    alpha, delta, force = pts.T
    f, k = law.force_and_stiffness(alpha, delta)
    e = law.pressure_centre_offset(alpha, force)
    eta = law.rigid_drop(alpha)
    assert bits_equal(f, expected[:, 0])
    assert bits_equal(k, expected[:, 1])
    assert bits_equal(e, expected[:, 2])
    assert bits_equal(eta, expected[:, 3])
    got = law.out_of_range()
    assert [got["below_load_range"], got["above_load_range"],
            got["outside_angle_range"]] == counts
    assert min(counts) > 0, "the points reach every out-of-range case"
    assert bits_equal(law.force(alpha, delta), f)
    law.reset_counters()
    assert law.out_of_range() == dict.fromkeys(got, 0)


def test_law_broadcasts_like_numpy_and_gives_floats_for_scalars(small_table_path):
    table = railmodal.read_table(small_table_path)
    law = table.law()
    alpha = np.linspace(-0.05, 0.05, 7)[:, None]
    delta = np.array([1e-5, 3e-5, 6e-5])
    f = law.force(alpha, delta)
    assert f.shape == (7, 3)
    assert f[2, 1] == law.force(float(alpha[2, 0]), 3e-5)
    assert isinstance(law.force(0.0, 2e-5), float)
    assert isinstance(law.rigid_drop(0.0), float)
    # Loss of contact, and the round-wheel law far from the flat.
    assert law.force(0.01, -1e-6) == 0.0
    assert law.force(math.pi, 1e-5) == pytest.approx(law.hertz_constant * 1e-5 ** 1.5)
    # At a table angle the law is the angle's fit exactly.
    i = 6
    assert law.force(table.angles_rad[i], 2e-5) == pytest.approx(
        table.k[i] * 2e-5 ** table.gamma[i], rel=1e-14)
    with pytest.raises(ValueError, match="shape"):
        law.force(np.zeros(3), np.zeros(4))


def test_a_damaged_table_raises_table_error(small_table_path, tmp_path):
    data = bytearray(small_table_path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    damaged = tmp_path / "damaged.rmct"
    damaged.write_bytes(bytes(data))
    with pytest.raises(railmodal.TableError, match="CRC|checksum"):
        railmodal.read_table(damaged)
    truncated = tmp_path / "truncated.rmct"
    truncated.write_bytes(bytes(data[:100]))
    with pytest.raises(railmodal.TableError):
        railmodal.read_table(truncated)
    not_a_table = tmp_path / "text.rmct"
    not_a_table.write_text("hello, I am not a table\n" * 3)
    with pytest.raises(railmodal.TableError, match="magic|RMCTABLE|not a"):
        railmodal.read_table(not_a_table)
    assert issubclass(railmodal.TableError, ValueError)
    with pytest.raises(FileNotFoundError):
        railmodal.read_table(tmp_path / "missing.rmct")
