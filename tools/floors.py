#!/usr/bin/env python3
"""The floors of include/backstep/: each header's first line,
`// Floor N: what it is` (or `// Floor N (note): what it is`), is the one
source of its floor. The rule: a header includes only headers of its own or a
lower floor (`#include "backstep/X.hpp"` with floor(X) <= floor(header)).

    ./tools/floors.py            check: every header has a floor line, no
                                 include points up, and the table in
                                 docs/development.md is the one it writes
    ./tools/floors.py --write    rewrite that table from the headers

The table sits between the marker comments FLOORS_BEGIN / FLOORS_END of
docs/development.md. Exit status 1 on any error, each named on stderr;
ctest `floors` runs the check.
"""
import argparse
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
HEADERS = ROOT / "include" / "backstep"
DOC = ROOT / "docs" / "development.md"
BEGIN = "<!-- FLOORS_BEGIN: written by tools/floors.py --write; edit the headers' first lines, not this table -->"
END = "<!-- FLOORS_END -->"

FLOOR_LINE = re.compile(r"^// Floor (\d+)(?: \(([^)]*)\))?: (.*)$")
INCLUDE = re.compile(r'^\s*#\s*include\s+"backstep/([^"]+)"', re.M)


def summary(lines):
    """What a header is: its comment's first sentence, from its first line
    on, without parentheses (citations, sections) and up to a colon."""
    text = []
    for line in lines:
        if not line.startswith("//"):
            break
        body = line[2:].strip()
        if not body:
            break
        text.append(body)
    joined = " ".join(text)
    while True:
        stripped = re.sub(r"\s*\([^()]*\)", "", joined)
        if stripped == joined:
            break
        joined = stripped
    m = re.search(r"\.(?=\s+[A-Z]|\s*$)|:(?=\s)", joined)
    return (joined[: m.start()] if m else joined).strip()


def read_headers():
    """{name: (floor, note, what, [included backstep headers])}, errors."""
    headers, errors = {}, []
    for path in sorted(HEADERS.glob("*.hpp")):
        lines = path.read_text(encoding="utf-8").splitlines()
        m = FLOOR_LINE.match(lines[0]) if lines else None
        if not m:
            errors.append(f"include/backstep/{path.name}:1: the first line is not `// Floor N: what it is`")
            continue
        what = summary(["// " + m.group(3)] + lines[1:])
        includes = INCLUDE.findall("\n".join(lines))
        headers[path.name] = (int(m.group(1)), m.group(2), what, includes)
    return headers, errors


def check_includes(headers):
    errors = []
    for name, (floor, _, _, includes) in headers.items():
        for inc in includes:
            if inc not in headers:
                errors.append(f"include/backstep/{name}: includes backstep/{inc}, which has no floor line (or does not exist)")
            elif headers[inc][0] > floor:
                errors.append(
                    f"include/backstep/{name} (floor {floor}) includes backstep/{inc} (floor {headers[inc][0]}): "
                    "an include points up")
    return errors


def table(headers):
    rows = ["| floor | header (`include/backstep/`) | what |", "|---|---|---|"]
    for name, (floor, note, what, _) in sorted(headers.items(), key=lambda kv: (kv[1][0], kv[0])):
        what = what.replace("|", "\\|")
        rows.append(f"| {floor} | `{name}` | {what}{f' ({note})' if note else ''} |")
    return "\n".join(rows)


def doc_with(text, tab):
    if text.count(BEGIN) != 1 or text.count(END) != 1 or text.index(BEGIN) > text.index(END):
        return None
    head, rest = text.split(BEGIN)
    _, tail = rest.split(END)
    return f"{head}{BEGIN}\n{tab}\n{END}{tail}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="rewrite the table in docs/development.md")
    args = ap.parse_args()
    headers, errors = read_headers()
    errors += check_includes(headers)
    text = DOC.read_text(encoding="utf-8")
    want = doc_with(text, table(headers))
    if want is None:
        errors.append(f"docs/development.md: needs one marker pair {BEGIN!r} ... {END!r}")
    elif args.write:
        if want != text:
            DOC.write_text(want, encoding="utf-8")
            print("docs/development.md: floor table written")
    elif want != text:
        errors.append("docs/development.md: the floor table differs from the headers' floor lines; "
                      "run ./tools/floors.py --write")
    for e in errors:
        print(e, file=sys.stderr)
    if not errors and not args.write:
        print(f"floors: {len(headers)} headers, every include on its own or a lower floor, table current")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
