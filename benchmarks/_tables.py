"""A benchmark's tables, printed as Markdown and, with ``--save DIR``, written as a file.

``DIR/table.json`` holds what the script printed (each cell the printed text), the
command that reproduces it, the machine line of :func:`_machine.describe` and the git
revision: the documentation renders it (``docs/scripts/results_pages.py``), so no
measured number is copied by hand.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Any

from _machine import describe, git_revision

#: Version of the ``table.json`` layout.
SCHEMA = 1


class Tables:
    """The tables one benchmark run prints, in order.

    Args:
        argv: The script's command-line arguments (``sys.argv[1:]``), recorded as the
            command that reproduces the tables (``--save`` and its folder left out).
    """

    def __init__(self, argv: list[str]) -> None:
        script = os.path.relpath(os.path.abspath(sys.argv[0]),
                                 Path(__file__).resolve().parents[1])
        kept, skip = [], False
        for arg in argv:
            if skip or arg == "--save":
                skip = not skip
                continue
            if arg.startswith("--save="):
                continue
            kept.append(arg if arg and " " not in arg else f'"{arg}"')
        self.command = " ".join(["python", script, *kept])
        self.machine = describe()
        self.tables: list[dict[str, Any]] = []

    def table(self, title: str, columns: list[str]) -> None:
        """Start a table: print its title and header."""
        self.tables.append({"title": title, "columns": columns, "rows": []})
        print(f"\n## {title}\n\n| " + " | ".join(columns) + " |\n|"
              + "---|" * len(columns), flush=True)

    def row(self, *cells: str) -> None:
        """Print a row of the current table (each cell as printed) and keep it."""
        table = self.tables[-1]
        if len(cells) != len(table["columns"]):
            raise ValueError(f"row of {len(cells)} cells in {table['title']!r}, "
                             f"which has {len(table['columns'])} columns")
        table["rows"].append([str(c) for c in cells])
        print("| " + " | ".join(table["rows"][-1]) + " |", flush=True)

    def save(self, folder: str | None) -> None:
        """Write ``folder/table.json`` (nothing when ``folder`` is ``None``)."""
        if folder is None:
            return
        out = Path(folder)
        out.mkdir(parents=True, exist_ok=True)
        doc = {"schema": SCHEMA, "command": self.command, "machine": self.machine,
               "git": git_revision(), "tables": self.tables}
        (out / "table.json").write_text(json.dumps(doc, indent=1, ensure_ascii=False) + "\n")
        print(f"\nwrote {out / 'table.json'}")
