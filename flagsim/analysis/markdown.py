"""Tables as Markdown, the way the docs quote them: floats to three significant digits."""

from __future__ import annotations

import pandas as pd


def markdown(rows: list[dict] | pd.DataFrame) -> str:
    """A Markdown table of ``rows`` (dicts, or a DataFrame's rows), a column per key."""
    if isinstance(rows, pd.DataFrame):
        rows = rows.to_dict("records")
    cols = list(dict.fromkeys(k for r in rows for k in r))
    head = "| " + " | ".join(cols) + " |\n|" + "---|" * len(cols) + "\n"
    body = "".join(
        "| "
        + " | ".join(
            f"{r[c]:.3g}" if isinstance(r.get(c), float) else str(r.get(c, "")) for c in cols
        )
        + " |\n"
        for r in rows
    )
    return head + body
