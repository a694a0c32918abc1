"""The page's modules without a circle: no module of app/live imports one that imports it
(through any module of app/, counting imports inside functions too), the widgets reach the app
only through app/live/page_api.py, and the access checks know neither viser nor the app."""

from __future__ import annotations

import ast
import pathlib

from app.paths import ROOT

APP = ROOT / "app"
WIDGETS = ("app.live.ui", "app.live.gizmos", "app.live.record_panel", "app.live.control_lock")


def _module(path: pathlib.Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports() -> dict[str, set[str]]:
    """Module -> the modules of app/ it imports (anywhere in it)."""
    modules = {_module(p): p for p in APP.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        found: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                found.add(node.module)
                found.update(f"{node.module}.{a.name}" for a in node.names)
            elif isinstance(node, ast.Import):
                found.update(a.name for a in node.names)
        graph[name] = {m for m in found if m in modules and m != name}
    return graph


def test_no_module_imports_one_that_imports_it():
    graph = imports()
    cycles = []
    for start in (m for m in graph if m.startswith("app.live.")):
        stack, seen = [(start, (start,))], set()
        while stack:
            node, path = stack.pop()
            for nxt in graph[node]:
                if nxt == start:
                    cycles.append(" -> ".join((*path, nxt)))
                elif nxt not in seen:
                    seen.add(nxt)
                    stack.append((nxt, (*path, nxt)))
    assert not cycles, "import circles:\n" + "\n".join(sorted(set(cycles)))


def test_the_widgets_reach_the_app_only_through_the_page_api():
    graph = imports()
    app_side = {
        "app.live.live_app",
        "app.live.server",
        "app.session.sources",
        "app.recorder.switch",
        "app.live.zenoh_bridge",
    }  # fmt: skip (app.live.runner they may import: its Snapshot type)
    for widget in WIDGETS:
        reached = graph[widget] & app_side
        assert not reached, f"{widget} imports {sorted(reached)}: use app.live.page_api.PageApi"


def test_the_checks_know_neither_viser_nor_the_app():
    for name in ("access", "page_messages", "page_gate"):
        tree = ast.parse((APP / "live" / f"{name}.py").read_text())
        names = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
        names |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        assert not {m for m in names if m and m.split(".")[0] in ("viser", "websockets", "mujoco")}, (name, names)
        assert not {m for m in names if m and m.startswith("app.") and m not in (
            "app.errors", "app.live.access", "app.live.page_messages")}, (name, names)  # fmt: skip
