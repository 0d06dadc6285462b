"""Tables as the book shows them: units in the headers, significant digits, no index, a dash for n/a.

One helper, :func:`table`, formats every table a chapter displays; the data
behind it (``data/results/``) keep their full precision and their column
names (``peak_force_N``, ``omega_bar``). Column names are read as
``<quantity>_<unit>``: the unit suffixes of :data:`UNITS` become a bracketed
unit in the header and the quantity's known symbols (:data:`SYMBOLS`) are
spelled as the paper does.
"""

from __future__ import annotations

import html
import math
import numbers
from typing import Any, Mapping

import numpy as np
import pandas as pd

__all__ = ["table", "noted_table", "NotedTable", "header", "number", "bound", "UNITS", "SYMBOLS", "DASH",
           "CELL_PADDING"]

#: what a table shows where a value does not apply (NaN, None)
DASH = "\u2014"

#: the padding of every cell, so that neighbouring columns of words never run together
CELL_PADDING = "0.25em 0.75em"

#: unit suffixes of column names, longest first, and how a header writes them
UNITS = {
    "_N_m_s_per_rad": "N m s/rad", "_N_m_per_rad": "N m/rad", "_N_s_per_m": "N s/m", "_N_per_m": "N/m",
    "_m_per_s": "m/s", "_rad_per_s": "rad/s", "_per_mm": "1/mm", "_per_m": "1/m", "_kg_m2": "kg m\u00b2",
    "_N_m": "N m", "_mrad": "mrad", "_rad": "rad", "_mm": "mm", "_um": "\u00b5m", "_Hz": "Hz",
    "_rpm": "rpm", "_kg": "kg", "_W": "W", "_ms": "ms", "_s": "s", "_N": "N", "_m": "m", "_pct": "%",
    "_percent": "%",
}

#: names of quantities and how a header writes them
SYMBOLS = {
    "omega_bar": "\u03c9\u0304", "eps2": "\u03b52", "eps1": "\u03b51", "sigma_g": "\u03c3_g", "sigma": "\u03c3",
    "delta1": "\u03b41", "delta2": "\u03b42", "delta3": "\u03b43", "F_gu": "F_gu", "rho": "\u03c1",
    "T_p1": "T_p1", "mu": "\u03bc", "N": "N",
}


def header(name: Any) -> str:
    """A column name as a header: ``peak_force_N`` -> ``peak force [N]``, ``eps2_mm`` -> ``ε2 [mm]``.

    Parameters
    ----------
    name : Any
        A column name.

    Returns
    -------
    str
        A column name as a header: ``peak_force_N`` -> ``peak force [N]``, ``eps2_mm`` -> ``ε2 [mm]``.
    """
    s = str(name)
    unit = ""
    for suf, u in UNITS.items():
        if s.endswith(suf) and len(s) > len(suf):
            s, unit = s[: -len(suf)], u
            break
    sym = ""
    for k, v in sorted(SYMBOLS.items(), key=lambda kv: -len(kv[0])):
        if s == k or s.startswith(k + "_") or s.endswith("_" + k) or f"_{k}_" in s:
            s, sym = s.replace(k, "\x00", 1), v
            break
    s = s.replace("_", " ").replace("\x00", sym)
    return f"{s} [{unit}]" if unit else s


def bound(v: float, resolution: float, digits: int = 2) -> str:
    """A small value as prose states it after "within" or "at most": the value to ``digits`` significant
    digits, or ``resolution`` itself when the value is below it (round-off, whose digits change with the
    CPU, is not a result; the resolution is a true bound of it).

    Parameters
    ----------
    v : float
        The value.
    resolution : float
        The smallest value stated as such.
    digits : int, optional
        Significant digits; default ``2``.

    Returns
    -------
    str
        The text.
    """
    return f"{resolution:g}" if abs(v) < resolution else f"{v:.{digits}g}"


def number(v: Any, digits: int = 4) -> str:
    """One value as a table shows it: ``digits`` significant digits, integers whole, a dash for n/a.

    Parameters
    ----------
    v : Any
        The value.
    digits : int, optional
        Significant digits; default ``4``.

    Returns
    -------
    str
        One value as a table shows it: ``digits`` significant digits, integers whole, a dash for n/a.
    """
    if v is None or (isinstance(v, float) and math.isnan(v)) or v is pd.NA or v is pd.NaT:
        return DASH
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, numbers.Integral):
        return f"{int(v):d}"
    if isinstance(v, numbers.Real):
        x = float(v)
        if math.isinf(x):
            return "\u221e" if x > 0 else "\u2212\u221e"
        if x == 0:
            return "0"
        if x == round(x) and abs(x) < 10 ** digits:
            return f"{x:.0f}"
        a = abs(x)
        if 10 ** digits <= a < 1e6:
            out = f"{x:.0f}"
        elif 1e-3 <= a < 10 ** digits:
            out = f"{x:.{digits}g}"
        else:
            m, e = f"{x:.{max(digits - 1, 0)}e}".split("e")
            m = m.rstrip("0").rstrip(".") if "." in m else m
            out = f"{m}e{int(e)}"
        return out.replace("-", "\u2212")
    if isinstance(v, str):
        return v if v.strip() else DASH
    return str(v)


class _Tables:
    """Several tables shown one after the other (a wide table split by columns)."""

    def __init__(self, parts: list) -> None:
        self.parts = parts

    def _repr_html_(self) -> str:
        return "".join(p.to_html() for p in self.parts)


def table(frame: pd.DataFrame, digits: int | Mapping[str, int] = 4, *, columns: list[str] | None = None,
          rename: Mapping[str, str] | None = None, max_columns: int = 9, keep: list[str] | None = None,
          formats: Mapping[str, str] | None = None, colours: Mapping[str, Mapping[str, str]] | None = None,
          raw_html: tuple[str, ...] = (), caption: str | None = None):
    """A table for the book.

    Parameters
    ----------
    frame : DataFrame
        The data, with units in the column names (``peak_force_N``). A
        named or labelled index is shown as columns; unnamed row numbers are dropped.
    digits : int or mapping
        Significant digits, for every column or by column name (default 4).
    columns : list of str, optional
        The columns to show, in order (default all).
    rename : mapping, optional
        Headers to use instead of the ones read from the column names.
    max_columns : int
        A table wider than this is split into tables of at most this many
        columns, each repeating the ``keep`` columns (default: the first).
    keep : list of str, optional
        The columns every part of a split table repeats (default the first).
    formats : mapping, optional
        ``{column: format string}`` instead of significant digits, e.g.
        ``"{:.2%}"`` for a fraction shown in per cent (n/a still a dash).
    colours : mapping, optional
        ``{column: {value: css colour}}``: background colours of cells.
    raw_html : tuple of str
        Columns whose values are HTML (links) and are not escaped.
    caption : str, optional

    Returns
    -------
    pandas Styler, or an object that shows several
    """
    if not isinstance(frame, pd.DataFrame):
        frame = pd.DataFrame(frame)
    df = frame.copy()
    # a named or labelled index is data (shown as columns); an unnamed integer one is row numbers
    if any(n is not None for n in df.index.names) or not pd.api.types.is_integer_dtype(df.index):
        df = df.reset_index()
    else:
        df = df.reset_index(drop=True)
    if columns is not None:
        missing = [c for c in columns if c not in df.columns]
        if missing:
            raise ValueError(f"columns must be columns of the frame ({', '.join(map(str, df.columns))}), "
                             f"got {missing}")
        df = df[list(columns)]
    df.columns = [str(c) for c in df.columns]
    keep = list(keep) if keep is not None else df.columns[:1].tolist()
    rest = [c for c in df.columns if c not in keep]
    width = max(max_columns - len(keep), 1)
    groups = [rest[i:i + width] for i in range(0, len(rest), width)] or [[]]
    parts = []
    for g in groups:
        part = df[keep + g] if len(groups) > 1 else df
        parts.append(_style(part, digits, rename or {}, formats or {}, colours or {}, raw_html,
                            caption if not parts else None))
    return parts[0] if len(parts) == 1 else _Tables(parts)


def _style(df: pd.DataFrame, digits, rename, formats, colours, raw_html, caption):
    fmt = {}
    for c in df.columns:
        d = digits.get(c, 4) if isinstance(digits, Mapping) else int(digits)
        if c in formats:
            fmt[c] = (lambda f: lambda v: DASH if number(v) == DASH else html.escape(f.format(v)))(formats[c])
        elif c in raw_html:
            fmt[c] = lambda v: DASH if number(v) == DASH else str(v)
        else:
            fmt[c] = (lambda d_: lambda v: html.escape(number(v, d_)))(d)
    heads = {c: rename.get(c, header(c)) for c in df.columns}
    st = df.style.format(fmt).hide(axis="index").relabel_index([heads[c] for c in df.columns], axis="columns")
    # numbers right-aligned on one line; words from the left, wrapping
    text = [c for c in df.columns if not pd.api.types.is_numeric_dtype(df[c]) or pd.api.types.is_bool_dtype(df[c])]
    nums = [c for c in df.columns if c not in text]
    if nums:
        st = st.set_properties(subset=nums, **{"text-align": "right", "white-space": "nowrap"})
    if text:
        st = st.set_properties(subset=text, **{"text-align": "left", "white-space": "normal"})
    st = st.set_table_styles({c: [{"selector": "th", "props": f"text-align: {'left' if c in text else 'right'};"}]
                              for c in df.columns}, overwrite=False)
    st = st.set_table_styles([{"selector": "th, td", "props": f"padding: {CELL_PADDING}; vertical-align: top;"}],
                             overwrite=False)
    for c, cmap in colours.items():
        if c in df.columns:
            st = st.map(lambda s, cmap=cmap: f"background-color: {cmap.get(s, '')}", subset=[c])
    if caption:
        st = st.set_caption(caption)
    return st


class NotedTable:
    """A table whose rows each carry a note, shown in a row of its own below them (HTML).

    Parameters
    ----------
    html_text : str
        The table as HTML.
    """

    def __init__(self, html_text: str) -> None:
        self.html = html_text

    def to_html(self) -> str:
        """The table as HTML.

        Returns
        -------
        str
        """
        return self.html

    def _repr_html_(self) -> str:
        return self.html


def noted_table(frame: pd.DataFrame, columns: list[str], notes: list[str], *,
                colours: Mapping[str, Mapping[str, str]] | None = None, rename: Mapping[str, str] | None = None,
                collapse_at: int = 160) -> NotedTable:
    """A table of words whose long texts go below each row instead of squeezing the columns.

    Each row of ``frame`` is one row of ``columns``, followed by a row that
    spans them all holding the ``notes`` columns (``"<header>: <text>"``,
    joined by " · "; empty ones left out). A note row longer than
    ``collapse_at`` characters is collapsed: a ``<details>`` element whose
    summary is its beginning.

    Parameters
    ----------
    frame : DataFrame
        The rows (values shown as text, n/a as a dash).
    columns : list of str
        The columns of the table, in order.
    notes : list of str
        The columns shown below each row.
    colours : mapping, optional
        ``{column: {value: css colour}}``: background colours of cells.
    rename : mapping, optional
        Headers to use instead of the ones read from the column names.
    collapse_at : int
        Note rows longer than this many characters are collapsed.

    Returns
    -------
    NotedTable
        An object a notebook shows as an HTML table.
    """
    colours, rename = colours or {}, rename or {}
    missing = [c for c in (*columns, *notes) if c not in frame.columns]
    if missing:
        raise ValueError(f"columns and notes must be columns of the frame ({', '.join(map(str, frame.columns))}), "
                         f"got {missing}")
    pad = f"padding: {CELL_PADDING}; text-align: left; vertical-align: top;"
    head = "".join(f'<th style="{pad}">{html.escape(rename.get(c, header(c)))}</th>' for c in columns)
    body = []
    for r in frame.to_dict("records"):
        cells = []
        for c in columns:
            v = number(r[c])
            bg = colours.get(c, {}).get(str(r[c]), "")
            style = pad + (f" background-color: {bg};" if bg else "") + (" white-space: nowrap;" if bg else "")
            cells.append(f'<td style="{style}">{html.escape(v)}</td>')
        body.append(f'<tr class="noted-row">{"".join(cells)}</tr>')
        parts = [(rename.get(c, header(c)), str(r[c]).strip()) for c in notes]
        text = " \u00b7 ".join(f"{k}: {v}" for k, v in parts if v and v != DASH)
        if text:
            if len(text) > collapse_at:
                cut = text.rfind(" ", 0, 90)
                content = (f"<details><summary>{html.escape(text[:cut if cut > 0 else 90])} \u2026</summary>"
                           f"{html.escape(text)}</details>")
            else:
                content = html.escape(text)
            body.append(f'<tr class="noted-note"><td colspan="{len(columns)}" style="{pad} font-size: 0.85em; '
                        f'color: #555; border-bottom: 1px solid #ccc;">{content}</td></tr>')
    return NotedTable(f'<table class="noted-table" style="border-collapse: collapse;"><thead><tr>{head}</tr>'
                      f'</thead><tbody>{"".join(body)}</tbody></table>')
