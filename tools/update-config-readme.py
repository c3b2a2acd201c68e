#!/usr/bin/env python3
"""Regenerate the key table of config/README.md from the loader's key table.

Usage: tools/update-config-readme.py BUILD/src/backstep  (or `make config-readme`)
The table (from its header row to the first line that is not a table row) is
replaced by `backstep keys --markdown`; the text around it is kept.
"""
import pathlib
import subprocess
import sys

cli = sys.argv[1] if len(sys.argv) > 1 else "build/src/backstep"
readme = pathlib.Path(__file__).resolve().parent.parent / "config" / "README.md"
table = subprocess.run([cli, "keys", "--markdown"], check=True, capture_output=True, text=True).stdout
lines = readme.read_text().splitlines(keepends=True)
start = next(i for i, l in enumerate(lines) if l.startswith("| key | type |"))
end = next((i for i in range(start, len(lines)) if not lines[i].startswith("|")), len(lines))
readme.write_text("".join(lines[:start]) + table + "".join(lines[end:]))
print(f"config/README.md: {table.count(chr(10)) - 2} keys")
