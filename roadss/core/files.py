"""Files: atomic output and the TOML input of study and vehicle files.

Output is written to a temporary file in the target folder, then renamed.
"""

from __future__ import annotations

import contextlib
import csv
import io
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

if sys.version_info >= (3, 11):
    import tomllib  # standard library from Python 3.11
else:  # Python 3.10
    import tomli as tomllib  # Python 3.10: the backport

__all__ = ["atomic_path", "write_columns", "write_text", "write_table", "save_figure", "read_toml"]


def read_toml(path, what: str) -> dict:
    """Read a TOML file, with errors that say which file and what is wrong.

    Parameters
    ----------
    path : str or Path
        The file.
    what : str
        What the file is, for the messages (``"study file"``, ``"vehicle file"``).

    Returns
    -------
    dict
        The parsed document.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{what} {str(path)!r} does not exist")
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"{what} {str(path)!r} is not valid TOML: {exc}") from None


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; rename it to ``path`` only if the block succeeds.

    Parameters
    ----------
    path : str or Path
        Final file name. Its folder is created if missing.

    Yields
    ------
    Path
        The temporary file to write; it is removed if the block raises.
    """
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{str(path)!r} is a folder; expected a file name")
    for folder in (path.parent, *path.parent.parents):
        if folder.exists():
            if not folder.is_dir():
                raise ValueError(f"{str(folder)!r} is a file; expected a folder for {path.name!r}")
            break
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{path.name}.", suffix=path.suffix or ".tmp", dir=path.parent
    )
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the usual permissions
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def write_columns(
    path, columns: dict, digits: int = 9, delimiter: str = ",", preamble: str = None
) -> None:
    """Write equal-length numeric columns as CSV: a header, then ``digits`` significant digits.

    Each value is rounded to ``digits`` significant digits and written in its shortest exact form
    (pyarrow's CSV writer), which is what ``"%.{digits}g"`` prints, far faster than pandas'
    ``float_format`` (:doc:`/performance`). Not atomic by itself: give it a path from
    :func:`atomic_path`.

    Parameters
    ----------
    path : str or Path
        Output file.
    columns : dict
        ``{name: array_like, shape (n,)}``, in column order.
    digits : int
        Significant digits.
    delimiter : str
        One character between fields.
    preamble : str, optional
        Text written first instead of the header of names (e.g. an ERD header).
    """
    import pyarrow as pa  # heavy: pyarrow loads only for Parquet and fast CSV files
    import pyarrow.csv as pcsv  # heavy: pyarrow loads only for Parquet and fast CSV files

    def rounded(x):
        x = np.asarray(x, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            exponent = np.floor(np.log10(np.abs(x)))
        k = digits - 1 - np.where(np.isfinite(exponent), exponent, 0.0).astype(int)
        scaled = x * 10.0**k
        mantissa = np.round(scaled)
        # m / 10^k and m * 10^-k are correctly rounded while the power of ten is exact
        out = np.where(k >= 0, mantissa / 10.0 ** np.clip(k, 0, 22), mantissa * 10.0**-k)
        # printf decides where the scaling may have: near a half, or a power of ten past 1e22
        slow = (np.abs(np.abs(scaled - np.floor(scaled)) - 0.5) < 1e-6) | (np.abs(k) > 22)
        slow &= np.isfinite(x)
        out[slow] = [float(f"{v:.{digits}g}") for v in x[slow]]
        return out

    table = pa.table({name: rounded(values) for name, values in columns.items()})
    head = delimiter.join(columns) + "\n" if preamble is None else preamble
    with open(path, "wb") as handle:
        handle.write(head.encode("utf-8"))
        options = pcsv.WriteOptions(include_header=False, delimiter=delimiter)
        pcsv.write_csv(table, handle, options)


def write_text(path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (UTF-8).

    Parameters
    ----------
    path : str or Path
        Output file.
    text : str
        Content.

    Returns
    -------
    Path
        ``path``.
    """
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def _fmt(value, digits: int) -> str:
    if isinstance(value, float):
        text = f"{value:.{digits}g}"
        # a MAC of 0.9997 is not 1: add digits until a non-integral value shows as one
        for more in range(1, 4):
            if "." in text or "e" in text or value == float(text):
                break
            text = f"{value:.{digits + more}g}"
        return text
    return "" if value is None else str(value)


def write_table(rows: list, path, digits: int = 4, markdown: bool = True) -> tuple:
    """Write a list of dicts as ``path`` (CSV, full precision) and its Markdown twin (``.md``).

    Parameters
    ----------
    rows : list of dict
        Table rows; the first row's keys are the columns.
    path : str or Path
        CSV file name; the Markdown file gets the same stem with suffix ``.md``.
    digits : int
        Significant digits in the Markdown table.
    markdown : bool
        Also write the Markdown twin (off for long per-run tables).

    Returns
    -------
    tuple of Path
        The CSV file, and the Markdown file with ``markdown``.
    """
    if not rows:
        raise ValueError("rows must hold at least one row")
    columns = list(rows[0])
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    csv_path = write_text(path, buf.getvalue())
    if not markdown:
        return (csv_path,)
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(_fmt(r.get(c), digits) for c in columns) + " |" for r in rows]
    md_path = write_text(Path(path).with_suffix(".md"), "\n".join(lines) + "\n")
    return csv_path, md_path


def save_figure(fig, path, dpi: int = 120) -> Path:
    """Save a matplotlib Figure to ``path`` atomically (format from the suffix).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or Path
        Output file, e.g. ``fig08_bode.png``.
    dpi : int
        Resolution.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format=path.suffix.lstrip(".") or "png")
    return path
