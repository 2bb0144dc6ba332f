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


def table3_beside_paper(rows: list[dict]) -> str:
    """Table III: each pattern's learning cost and summed error, the paper's beside imitlab's.

    ``rows`` are ``experiments.table3()["rows"]`` ({pattern, order, cost, error}); the paper's
    numbers come from :data:`imitlab.paper.TABLE3`.  Least-cost rows are bold, in each column pair.
    """
    from ..paper import TABLE3

    ours = {r["order"]: r for r in rows}
    best_paper = min(c for _, c, _ in TABLE3.values())
    best_ours = min((r["cost"] for r in rows), default=None)
    out = []
    for p, (order, cost, err) in TABLE3.items():
        r = ours.get(order, {})
        out.append({"pattern": p, "order": " ".join(order), "cost (paper)": cost,
                    "cost (imitlab)": r.get("cost", "—"), "error (paper, deg)": f"{err:.1f}",
                    "error (imitlab, deg)": f"{r['error']:.1f}" if "error" in r else "—"})

    def style(col, v):
        if (col == "cost (paper)" and v == best_paper) or (col == "cost (imitlab)" and v == best_ours):
            return "font-weight:bold;background:#e3f1df"
        return ""

    return html_table(out, cell_style=style,
                      caption="Table III: the 24 orders of A, B, D, G (bold: the least learning cost)")
