"""The robots' table of ``assets/robots/README.md`` is what ``scripts/robots_table.py``
measures on the models now."""

from __future__ import annotations

import importlib.util

from app.paths import ROOT


def test_the_robots_table_is_current() -> None:
    spec = importlib.util.spec_from_file_location("robots_table", ROOT / "scripts" / "robots_table.py")
    assert spec is not None and spec.loader is not None
    table = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(table)
    expected = f"{table.BEGIN}\n{table.markdown()}\n{table.END}"
    readme = (ROOT / "assets" / "robots" / "README.md").read_text()
    assert expected in readme, "assets/robots/README.md is stale: run python scripts/robots_table.py --update"
