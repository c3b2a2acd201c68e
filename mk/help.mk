# The list of make targets, read from the makefiles themselves.
#
#   make help   every target of Makefile and mk/*.mk, one line each, with what it does
#
# A target's line is its `#   make TARGET  description` line of a file's header
# comment (with the lines that continue it). A target named in a .PHONY line
# without one gets the comment directly above its rule (up to two lines), else
# the sentence of its file's comments that names `make TARGET`, else the first
# command of its rule, else its prerequisites. Nothing here names a target: a new
# one appears by itself (tests/python/test_make_help.py checks every .PHONY one).

.PHONY: help

HELP_FILES := Makefile $(sort $(filter-out mk/help.mk,$(wildcard mk/*.mk))) mk/help.mk

# The awk program ($$ is awk's $; POSIX awk, as Debian's mawk runs it).
define HELP_AWK
function trim(s) { sub(/^[ \t]+/, "", s); sub(/[ \t]+$$/, "", s); return s }
function uncomment(s) { sub(/^#[ \t]*/, "", s); return s }
function add(t, f) { if (!(t in home)) { home[t] = f; order[f] = order[f] " " t } }
FNR == 1 {
  files[++nfiles] = FILENAME; header = 1; cont = ""; block = ""; nblock = 0; recipe_for = ""; phony_cont = 0
}
# The header: the comment lines the file starts with.
header && /^#/ {
  if (!(FILENAME in titled)) {  # the title: the header's first paragraph, to its first full stop
    if (trim(uncomment($$0)) == "") { if (title[FILENAME] != "") titled[FILENAME] = 1 }
    else {
      title[FILENAME] = trim(title[FILENAME] " " trim(uncomment($$0)))
      if (title[FILENAME] ~ /:$$/) titled[FILENAME] = 1
    }
    if ((k = index(title[FILENAME] " ", ". ")) > 0) { title[FILENAME] = substr(title[FILENAME], 1, k); titled[FILENAME] = 1 }
  }
  if ($$0 ~ /^#   make [A-Za-z0-9_.-]+/) {
    s = $$0; sub(/^#   make /, "", s); t = s; sub(/[ \t].*$$/, "", t)
    d = trim(substr(s, length(t) + 1))
    if (!(t in desc)) { desc[t] = d; cont = t } else cont = ""
    add(t, FILENAME)
  } else if (cont != "" && $$0 ~ /^#     +[^ \t]/) {
    desc[cont] = desc[cont] " " trim(uncomment($$0))
  } else cont = ""
}
!/^#/ { header = 0; cont = "" }
/^#/ { text[FILENAME] = text[FILENAME] " " trim(uncomment($$0)) }
# .PHONY lines (a backslash continues one).
phony_cont || /^\.PHONY[ \t]*:/ {
  s = $$0; sub(/^\.PHONY[ \t]*:/, "", s); phony_cont = (s ~ /\\$$/); sub(/\\$$/, "", s)
  n = split(s, ts, /[ \t]+/)
  for (i = 1; i <= n; i++) if (ts[i] != "") { phony[ts[i]] = 1; add(ts[i], FILENAME) }
  block = ""; nblock = 0; next
}
# The first command of a rule whose description may come from it.
recipe_for != "" && /^\t/ { s = trim($$0); sub(/^[@-]+/, "", s); sub(/[ \t]*\\$$/, " ...", s); recipe[recipe_for] = s; recipe_for = "" }
recipe_for != "" && !/^\t/ { recipe_for = "" }
# A rule: `targets: prerequisites` (not an assignment).
/^[A-Za-z0-9_.\/$$()-][^=:]*:([^=]|$$)/ && !/^\t/ {
  s = $$0; i = index(s, ":"); ts_s = substr(s, 1, i - 1); pre = trim(substr(s, i + 1))
  n = split(ts_s, ts, /[ \t]+/)
  for (i = 1; i <= n; i++) {
    t = ts[i]; if (t == "") continue
    if (!(t in above) && nblock >= 1 && nblock <= 2) above[t] = trim(block)
    if (!(t in prereq)) { prereq[t] = pre; recipe_for = t }
  }
}
/^#/ { block = block " " trim(uncomment($$0)); nblock++ ; next }
{ block = ""; nblock = 0 }
function named(t,    f, s, k, key) {
  key = "`make " t "`"
  for (f = 1; f <= nfiles; f++) {
    s = text[files[f]]; k = index(s, key)
    if (k > 0) {
      s = trim(substr(s, k + length(key)))
      k = index(s, ". "); if (k > 0) s = substr(s, 1, k)
      return s
    }
  }
  return ""
}
END {
  for (f = 1; f <= nfiles; f++) {
    file = files[f]
    if (order[file] == "") continue
    printf "%s: %s\n", file, title[file]
    n = split(trim(order[file]), ts, / /)
    for (i = 1; i <= n; i++) {
      t = ts[i]
      if (t in desc) d = desc[t]
      else if (t in above) d = above[t]
      else if ((d = named(t)) != "") d = d
      else if (recipe[t] != "") d = "runs: " recipe[t]
      else if (prereq[t] != "") d = "makes: " prereq[t]
      else d = "(no description)"
      printf "  make %-22s %s\n", t, d
    }
  }
}
endef
export HELP_AWK

help:
	@awk "$$HELP_AWK" $(HELP_FILES)
