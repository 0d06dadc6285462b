"""The book's one table helper: headers with units, significant digits, a dash for n/a, no index."""

import numpy as np
import pandas as pd
import pytest

from driveline.tables import DASH, header, number, table


@pytest.mark.parametrize("name, shown", [
    ("peak_force_N", "peak force [N]"), ("omega_bar", "ω̄"), ("eps2_mm", "ε2 [mm]"),
    ("delta1_max_rad", "δ1 max [rad]"), ("rattle_index_W", "rattle index [W]"),
    ("max_impact_velocity_m_per_s", "max impact velocity [m/s]"), ("sigma_g_per_mm", "σ_g [1/mm]"),
    ("amplitude_N_m", "amplitude [N m]"), ("impacts_per_period", "impacts per period"), ("N", "N"),
])
def test_headers_read_the_unit_from_the_name(name, shown):
    assert header(name) == shown


@pytest.mark.parametrize("value, digits, shown", [
    (363.007875, 4, "363"), (251.53, 6, "251.53"), (1e10, 4, "1e10"), (1e-8, 4, "1e\u22128"),
    (0.000123456, 4, "1.235e\u22124"), (-0.0299, 4, "\u22120.0299"), (12345.6, 4, "12346"), (0.0, 4, "0"),
    (3, 4, "3"), (np.int64(5), 4, "5"), (np.nan, 4, DASH), (None, 4, DASH), ("", 4, DASH), (True, 4, "yes"),
    (np.inf, 4, "\u221e"),
])
def test_numbers_by_significant_digits(value, digits, shown):
    assert number(value, digits) == shown


def _cells(html):
    import re
    return re.findall(r'<td [^>]*>(.*?)</td>', html)


def test_a_table_drops_row_numbers_and_keeps_a_named_index():
    df = pd.DataFrame({"peak_force_N": [363.007875, np.nan]}, index=[7, 3])
    html = table(df).to_html()
    assert _cells(html) == ["363", DASH] and "peak force [N]" in html
    named = table(df.rename_axis("omega_bar")).to_html()
    assert _cells(named)[:2] == ["7", "363"] and "ω̄" in named


def test_formats_escaping_and_split():
    df = pd.DataFrame({"case": ["<b>x</b>"], "err": [0.01234], "link": ['<a href="a.html">a</a>']})
    html = table(df, formats={"err": "{:.1%}"}, raw_html=("link",)).to_html()
    assert "&lt;b&gt;x&lt;/b&gt;" in html and "1.2%" in html and '<a href="a.html">a</a>' in html
    wide = pd.DataFrame({f"c{i}": [i] for i in range(12)})
    parts = table(wide, max_columns=5).parts
    assert len(parts) == 3 and all(p.data.columns[0] == "c0" for p in parts)
    with pytest.raises(ValueError, match="columns must be columns of the frame"):
        table(wide, columns=["nope"])


def test_a_noted_table_puts_long_texts_below_each_row():
    from driveline.tables import CELL_PADDING, noted_table

    df = pd.DataFrame({"statement": ["short", "long"], "status": ["reproduced", "differs"],
                       "note": ["a few words", "word " * 60]})
    html = noted_table(df, ["statement", "status"], notes=["note"], colours={"status": {"differs": "#f00"}}).to_html()
    assert html.count('<tr class="noted-row">') == 2 and html.count('<tr class="noted-note">') == 2
    assert html.count("<th ") == 2  # the note is no column
    assert 'colspan="2"' in html and "background-color: #f00" in html and CELL_PADDING in html
    assert html.count("<details>") == 1  # only the long note is collapsed
    with pytest.raises(ValueError, match="columns and notes must be columns of the frame"):
        noted_table(df, ["statement", "nothing"], notes=[])


def test_every_cell_of_a_table_is_padded():
    from driveline.tables import CELL_PADDING

    html = table(pd.DataFrame({"scope": ["beyond the paper"], "status": ["confirmed"]})).to_html()
    assert f"padding: {CELL_PADDING}" in html


def test_a_small_value_is_stated_by_its_bound_below_the_resolution():
    from driveline.tables import bound

    assert bound(7.9e-13, 1e-10) == "1e-10" == bound(-1.2e-13, 1e-10)
    assert bound(3.2e-9, 1e-10) == "3.2e-09" and bound(0.0123, 1e-10, digits=3) == "0.0123"
