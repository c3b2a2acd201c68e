#!/usr/bin/env bash
# Every public name of the C++ API (include/backstep/, src/backstep_io/*.hpp)
# has a doc comment: Doxygen with docs/cpp/Doxyfile, no output, every warning
# (an undocumented name, a malformed comment) an error. ctest runs it as
# doc_comments_cpp; `make docs` builds the HTML from the same file.
# Usage: tests/check_doc_comments.sh WORK_DIR
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
WORK="${1:?usage: check_doc_comments.sh WORK_DIR}"
if ! command -v doxygen >/dev/null; then
  echo "check_doc_comments: doxygen is not installed (make docs-deps, or tools/install-deps.sh doxygen)" >&2
  exit 1
fi
mkdir -p "$WORK"
cd "$ROOT"
if ! { cat docs/cpp/Doxyfile; echo "OUTPUT_DIRECTORY = $WORK"; echo "GENERATE_HTML = NO"; echo "GENERATE_XML = YES"; echo "XML_PROGRAMLISTING = NO"; } | doxygen - >"$WORK/doxygen.log" 2>&1; then
  echo "check_doc_comments: every public name needs a doc comment (/// before it, ///< after a member):" >&2
  cat "$WORK/doxygen.log" >&2
  exit 1
fi
echo "check_doc_comments: every public name of include/backstep/ and src/backstep_io/ is documented"
