"""What the studies (imperfections, generalisation) share: their two output files."""

from __future__ import annotations

import json
import os
from typing import Any, Dict, List


def write_study(out_dir: str, rows: List[Dict[str, Any]], lines: List[str]) -> str:
    """summary.json (the rows) and report.md (the lines) in out_dir; returns the report's path."""
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "summary.json"), "w", encoding="utf-8") as f:
        json.dump(rows, f, indent=1)
    path = os.path.join(out_dir, "report.md")
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(lines))
    return path
