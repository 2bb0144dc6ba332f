"""HTML tables for notebooks (no pandas needed)."""

from __future__ import annotations

import html


def html_table(rows: list[dict], columns=None, *, cell_style=None, caption: str | None = None) -> str:
    """Render a list of dicts as an HTML table.

    Parameters
    ----------
    rows : list of dict
    columns : list of str, optional
        Column order; default the first row's keys.
    cell_style : callable, optional
        ``cell_style(column, value) -> css`` for a cell.
    """
    if not rows:
        return "<p><i>(empty table)</i></p>"
    columns = list(columns or rows[0].keys())
    out = ['<table style="border-collapse:collapse;font-size:12px">']
    if caption:
        out.append(f"<caption>{html.escape(caption)}</caption>")
    out.append("<tr>" + "".join(f'<th style="border:1px solid #ccc;padding:2px 6px">{html.escape(str(c))}</th>'
                                 for c in columns) + "</tr>")
    for r in rows:
        cells = []
        for c in columns:
            v = r.get(c, "")
            css = "border:1px solid #ccc;padding:2px 6px;"
            if cell_style:
                css += cell_style(c, v) or ""
            cells.append(f'<td style="{css}">{html.escape(str(v))}</td>')
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</table>")
    return "".join(out)
