"""Files: atomic output and the TOML input of study and vehicle files.

Output is written to a temporary file in the target folder, then renamed.
"""

from __future__ import annotations

import contextlib
import csv
import io
import math
import os
import sys
import tempfile
from functools import cache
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

    Each value is rounded to ``digits`` significant digits, as ``"%.{digits}g"`` rounds it, and
    written in its shortest exact form: ``0.00123``, ``-7.99154393e-7``, ``1e+25``, ``0``,
    ``-0``, ``nan``, ``inf`` (the text of pyarrow's CSV writer, which this writer wrote through
    before; ``_write_columns_arrow``). The rows are formatted by a compiled loop in blocks
    (numba, without the GIL), several times faster than pyarrow's writer and far faster than
    pandas' ``float_format`` (:doc:`/performance`). Not atomic by itself: give it a path from
    :func:`atomic_path`.

    Parameters
    ----------
    path : str or Path
        Output file.
    columns : dict
        ``{name: array_like, shape (n,)}``, in column order.
    digits : int
        Significant digits (1-17; above 13 the values go through pyarrow's writer).
    delimiter : str
        One character between fields.
    preamble : str, optional
        Text written first instead of the header of names (e.g. an ERD header).
    """
    head = delimiter.join(columns) + "\n" if preamble is None else preamble
    digits = int(digits)
    if not 1 <= digits <= 17:
        raise ValueError(f"digits must be 1-17 significant digits, got {digits}")
    if digits > _FAST_DIGITS or len(delimiter.encode("utf-8")) != 1:
        _write_columns_arrow(path, columns, digits, delimiter, head)
        return
    values = [np.asarray(v, dtype=float).ravel() for v in columns.values()]
    n_rows = values[0].size if values else 0
    if any(v.size != n_rows for v in values):
        raise ValueError(
            "columns must be of equal length, got "
            + ", ".join(f"{k}: {v.size}" for k, v in zip(columns, values))
        )
    with open(path, "wb") as handle:
        handle.write(head.encode("utf-8"))
        if values and n_rows:
            _write_rows(handle, np.stack(values), digits, delimiter.encode("utf-8")[0])


def _write_rows(handle, table, digits: int, sep: int) -> None:
    """The rows of ``table`` (n_columns, n_rows) as text, by the compiled loop.

    The loop fills a buffer of about 32 MB per call (without the GIL) and the buffer is written
    (without it too), so that another thread (the report's drawing) holds the GIL in between
    and waits for it only a few times a file. The loop returns early at a block of rows with a
    value it leaves to Python (:func:`_exact_decimals`), and takes that block's decimals as
    fixed in the next call.
    """
    text = _format_kernel()
    tol = max(1e-6, 10.0**digits * 2.0**-52)
    n_cols, n_rows = table.shape
    size = n_cols * _BLOCK_ROWS
    mant, slow = np.empty(size, dtype=np.int64), np.empty(size, dtype=np.int64)
    ndig, point, kind = np.empty(size, np.int8), np.empty(size, np.int16), np.empty(size, np.int8)
    width = n_cols * (_FIELD_BYTES + 1)  # bytes of a row at most
    out = np.empty(max(_BUFFER_BYTES, width * _BLOCK_ROWS), dtype=np.uint8)
    powers, pairs = _tables()
    row, fixed = 0, False
    while row < n_rows:
        row, length, n_slow = text(
            table, row, digits, tol, powers, pairs, sep, mant, ndig, point, kind, slow, out, fixed
        )
        handle.write(memoryview(out)[:length])
        fixed = n_slow > 0
        if fixed:  # the block from ``row``: its decimals, with Python's for the undecided
            block = table[:, row : row + _BLOCK_ROWS]
            where = slow[:n_slow]
            values = block[where // block.shape[1], where % block.shape[1]]
            _exact_decimals(values, digits, where, mant, ndig, point, kind)


@cache
def _tables():
    """The powers of ten from 1e-325 (:data:`_POWERS_FROM`) to 1e310 (inf), and the digit
    pairs "00" ... "99" as bytes."""
    powers = np.array([float(f"1e{j}") for j in range(_POWERS_FROM, 311)])
    pairs = np.frombuffer("".join(f"{d:02d}" for d in range(100)).encode(), dtype=np.uint8)
    return powers, pairs


#: Rows per block of the compiled loop: a block's decimals (12 bytes a value) stay in cache
#: between the two passes.
_BLOCK_ROWS = 16384
#: Text per call of the compiled loop (at least a block's).
_BUFFER_BYTES = 32 * 2**20
#: Longest field: sign, "0.", 5 zeros and 17 digits, or 17 digits and "e-308".
_FIELD_BYTES = 26
#: Most digits the compiled writer takes: with more, the double's own rounding of
#: ``x * 10**k`` leaves too many values undecided, and pyarrow's path serves.
_FAST_DIGITS = 13
#: Powers of ten 1e-325 ... 1e310, each the double nearest it (float of its decimal text):
#: the compiled writer's test of a value's decimal exponent.
_POWERS_FROM = -325
# kinds of value in the compiled writer
_FINITE, _ZERO, _NAN, _INF, _SLOW = 0, 1, 2, 3, 4


def _exact_decimals(x, digits, where, mant, ndig, point, kind):
    """The decimals of the values the compiled loop leaves undecided, from Python's own
    formatting: ``float("%.{digits}g" % v)`` and its shortest ``repr``, as pyarrow prints it.

    ``x`` holds the values, ``where`` their flat indices into the loop's arrays, which are
    updated in place. Undecided are the values whose scaling to ``digits`` integer digits is
    not by an exact power of ten (10**k with abs(k) > 22: below 1e-14 or from 1e31 on at 9
    digits, subnormals included), and those near a half scaled by a division (from 1e9 on at 9
    digits).
    """
    for v, i in zip(x.tolist(), where.tolist()):
        r = float(f"{v:.{digits}g}")
        sign = -1 if math.copysign(1.0, r) < 0 else 1
        if math.isinf(r):  # rounded past the largest double, as 1.8e308 to one digit
            mant[i], kind[i] = sign, _INF
            continue
        text = repr(abs(r))  # shortest exact form: 1e-07, 5e-324, 123.0, 1.5e+21
        body, _, exponent = text.partition("e")
        whole, _, frac = body.partition(".")
        figures = (whole + frac).lstrip("0")
        place = len(whole) + int(exponent or 0) - (len(whole + frac) - len(figures))
        figures = figures.rstrip("0")
        if not figures:  # rounded to zero
            mant[i], ndig[i], point[i], kind[i] = sign, 1, 1, _ZERO
        else:
            mant[i], ndig[i], point[i], kind[i] = sign * int(figures), len(figures), place, _FINITE


@cache
def _format_kernel():
    """The compiled loop of :func:`write_columns` (numba; compiled on first use, cached).

    ``text(table, row, digits, tol, powers, pairs, sep, mant, ndig, point, kind, slow, out,
    fixed)`` formats the rows of ``table`` (n_columns, n_rows) from ``row`` on, a block of
    ``mant.size // n_columns`` rows at a time, into ``out`` until it is full; it returns the next
    row, the text's length and 0, or stops at a block with values it leaves undecided and
    returns that block's first row, the text so far and their number (their flat indices in
    ``slow``). With ``fixed``, the first block's decimals are taken as given.

    A block's pass of decimals puts, for each value at flat index ``c * n_block + r``, its
    ``digits`` significant digits as an integer (signed as the value; the text drops trailing
    zeros), their count, the decimal point's place (value = 0.d1d2... x 10**point) and its kind
    (:data:`_FINITE` ...). The digits are those of ``"%.{digits}g"``: the value scaled by an
    exact power of ten and rounded to an integer, and where the scaled value lies within
    ``tol`` of a half, the exact product (Dekker's, the rounding error of a product as a double)
    decides, a tie going to the even integer, as Python's formatting does.
    """
    from roadss.core.compiled import jit  # heavy: numba loads only when a file is written

    def text(
        table, row, digits, tol, powers, pairs, sep, mant, ndig, point, kind, slow, out, fixed
    ):
        n_cols, n_rows = table.shape
        block = mant.size // n_cols
        exact = np.empty(23)
        exact[0] = 1.0
        for j in range(1, 23):
            exact[j] = exact[j - 1] * 10.0  # exact up to 1e22
        top = np.int64(1)
        for _ in range(digits):
            top *= 10
        bottom = top // 10
        figures = np.empty(24, dtype=np.uint8)
        p = 0
        while row < n_rows and p + block * n_cols * 27 <= out.size:
            nb = min(block, n_rows - row)
            n_slow = 0
            for c in range(n_cols if not fixed else 0):
                for r in range(nb):
                    i = c * nb + r
                    v = table[c, row + r]
                    ndig[i], point[i], kind[i] = digits, 1, 0  # _FINITE
                    if v != v:
                        mant[i], kind[i] = 0, 2  # _NAN
                        continue
                    a = abs(v)
                    if a == np.inf:
                        mant[i], kind[i] = (-1 if v < 0 else 1), 3  # _INF
                        continue
                    if a == 0.0:
                        mant[i], kind[i] = (-1 if math.copysign(1.0, v) < 0 else 1), 1  # _ZERO
                        continue
                    # the decimal exponent: 2**(b-1) <= a < 2**b puts it at floor((b-1) log10
                    # 2) or one more; the table of powers decides (index 0 is 1e-325)
                    e = int(math.floor((math.frexp(a)[1] - 1) * 0.30102999566398120))
                    if a >= powers[e + 326]:
                        e += 1
                    k = digits - 1 - e
                    if k > 22 or k < -22:  # the power of ten is not exact: Python's
                        mant[i], kind[i], slow[n_slow] = 0, 4, i  # _SLOW
                        n_slow += 1
                        continue
                    scaled = a * exact[k] if k >= 0 else a / exact[-k]
                    low = math.floor(scaled)
                    frac = scaled - low
                    if abs(frac - 0.5) < tol:  # near a half: decided below
                        mant[i], kind[i], slow[n_slow] = 0, 4, i
                        n_slow += 1
                        continue
                    m = np.int64(low) + (1 if frac > 0.5 else 0)
                    if m == top:  # rounded up to the next power of ten
                        m = bottom
                        e += 1
                    if m < bottom or m >= top:  # the power was misjudged: Python's
                        mant[i], kind[i], slow[n_slow] = 0, 4, i
                        n_slow += 1
                        continue
                    mant[i] = -m if v < 0 else m
                    point[i] = e + 1
            # Near a half, the exact product a * 10**k = scaled + err (Dekker's), and the sign
            # of (frac - 0.5) + err, exact (frac - 0.5 is exact, and a rounded sum keeps its
            # sign), decide; a tie goes to the even integer. Kept out of the loop above, whose
            # every value it slowed down by half. Left to Python: the rest of the list.
            left = 0
            for s in range(n_slow):
                i = slow[s]
                v = table[i // nb, row + i % nb]
                a = abs(v)
                e = int(math.floor((math.frexp(a)[1] - 1) * 0.30102999566398120))
                if a >= powers[e + 326]:
                    e += 1
                k = digits - 1 - e
                if k < 0 or k > 22:  # a quotient's rounding, or an inexact power: Python's
                    slow[left] = i
                    left += 1
                    continue
                b = exact[k]
                scaled = a * b
                low = math.floor(scaled)
                frac = scaled - low
                ca, cb = 134217729.0 * a, 134217729.0 * b  # 2**27 + 1: split in halves
                ah, bh = ca - (ca - a), cb - (cb - b)
                al, bl = a - ah, b - bh
                err = al * bl - (((scaled - ah * bh) - al * bh) - ah * bl)
                side = (frac - 0.5) + err
                up = side > 0.0 or (side == 0.0 and np.int64(low) % 2 == 1)
                m = np.int64(low) + (1 if up else 0)
                if m == top:
                    m = bottom
                    e += 1
                if m < bottom or m >= top:
                    slow[left] = i
                    left += 1
                    continue
                mant[i], ndig[i], point[i], kind[i] = (-m if v < 0 else m), digits, e + 1, 0
            if left:
                return row, p, left
            fixed = False
            for r in range(nb):
                for c in range(n_cols):
                    i = c * nb + r
                    m = mant[i]
                    t = kind[i]
                    if m < 0:
                        out[p] = 45  # "-"
                        p += 1
                        m = -m
                    if t == 1:  # zero
                        out[p] = 48
                        p += 1
                    elif t == 2:  # nan
                        out[p], out[p + 1], out[p + 2] = 110, 97, 110
                        p += 3
                    elif t == 3:  # inf
                        out[p], out[p + 1], out[p + 2] = 105, 110, 102
                        p += 3
                    else:
                        nd = np.int64(ndig[i])
                        u = np.uint64(m)
                        j = nd
                        while j >= 2:  # two digits at a time, from the table "00" ... "99"
                            q = u // np.uint64(100)
                            d = np.int64(u - q * np.uint64(100))
                            figures[j - 2], figures[j - 1] = pairs[2 * d], pairs[2 * d + 1]
                            u = q
                            j -= 2
                        if j == 1:
                            figures[0] = 48 + np.uint8(u)
                        while nd > 1 and figures[nd - 1] == 48:  # trailing zeros
                            nd -= 1
                        pt = np.int64(point[i])
                        if -5 <= pt <= 10:  # fixed, as for decimal exponents -6 to 9
                            if pt <= 0:
                                out[p], out[p + 1] = 48, 46  # "0."
                                p += 2
                                for _ in range(-pt):
                                    out[p] = 48
                                    p += 1
                                for j in range(nd):
                                    out[p + j] = figures[j]
                                p += nd
                            elif pt >= nd:
                                for j in range(nd):
                                    out[p + j] = figures[j]
                                p += nd
                                for _ in range(pt - nd):
                                    out[p] = 48
                                    p += 1
                            else:
                                for j in range(pt):
                                    out[p + j] = figures[j]
                                out[p + pt] = 46  # "."
                                for j in range(pt, nd):
                                    out[p + j + 1] = figures[j]
                                p += nd + 1
                        else:  # d.ddde-7, de+25
                            out[p] = figures[0]
                            p += 1
                            if nd > 1:
                                out[p] = 46
                                for j in range(1, nd):
                                    out[p + j] = figures[j]
                                p += nd
                            out[p] = 101  # "e"
                            ex = pt - 1
                            out[p + 1] = 45 if ex < 0 else 43
                            p += 2
                            ex = abs(ex)
                            w = 1 if ex < 10 else (2 if ex < 100 else 3)
                            for j in range(w - 1, -1, -1):
                                out[p + j] = 48 + ex % 10
                                ex //= 10
                            p += w
                    out[p] = sep if c < n_cols - 1 else 10
                    p += 1
            row += nb
        return row, p, 0

    return jit(text)


def _write_columns_arrow(path, columns: dict, digits: int, delimiter: str, head: str) -> None:
    """:func:`write_columns` through pyarrow's CSV writer: the reference text of the compiled
    writer, and the path for more than 13 digits or a multi-byte delimiter."""
    import pyarrow as pa  # heavy: pyarrow loads only for Parquet files and this writer
    import pyarrow.csv as pcsv  # heavy: pyarrow loads only for Parquet files and this writer

    def rounded(x):
        x = np.asarray(x, dtype=float)
        # the scaling of values past 1e300 or below 1e-300 overflows: printf decides those
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            exponent = np.floor(np.log10(np.abs(x)))
            k = digits - 1 - np.where(np.isfinite(exponent), exponent, 0.0).astype(int)
            scaled = x * 10.0**k
            mantissa = np.round(scaled)
            # m / 10^k and m * 10^-k are correctly rounded while the power of ten is exact
            out = np.where(k >= 0, mantissa / 10.0 ** np.clip(k, 0, 22), mantissa * 10.0**-k)
            # printf decides where the scaling may have: near a half, a power past 1e22
            slow = (np.abs(np.abs(scaled - np.floor(scaled)) - 0.5) < 1e-6) | (np.abs(k) > 22)
        slow &= np.isfinite(x)
        out[slow] = [float(f"{v:.{digits}g}") for v in x[slow]]
        return out

    table = pa.table({name: rounded(values) for name, values in columns.items()})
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
