import numpy as np

from roadss.core.files import write_columns


def test_columns_are_written_as_printf_would(tmp_path):
    # The fast writer must print what "%.9g" prints (read back as the same doubles), for values
    # over many decades, signs, zero and integers; the header is the names, unquoted.
    rng = np.random.default_rng(0)
    x = rng.standard_normal(20000) * 10.0 ** rng.integers(-12, 9, 20000)
    x[:8] = [0.0, 1.0, -2.5, 123456789.0, 0.1234567885, 1.0000000005, -3.14159265e-17, 1e25]
    t = np.arange(x.size) / 1000.0
    write_columns(tmp_path / "a.csv", {"time": t, "x": x})
    lines = (tmp_path / "a.csv").read_text().splitlines()
    assert lines[0] == "time,x" and len(lines) == x.size + 1
    back = np.loadtxt(tmp_path / "a.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(back[:, 1], [float(f"{v:.9g}") for v in x])
    np.testing.assert_array_equal(back[:, 0], [float(f"{v:.9g}") for v in t])
    write_columns(tmp_path / "b.csv", {"x": x}, digits=4)
    back = np.loadtxt(tmp_path / "b.csv", skiprows=1)
    np.testing.assert_array_equal(back, [float(f"{v:.4g}") for v in x])
