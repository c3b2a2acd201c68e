# The interactive report (out/paper/report.html), MCAP output for Foxglove and
# the pandas bridge: their Python packages (the optional extras `report`,
# `mcap`, `pandas` of pyproject.toml) and, for the browser test, Debian's
# Chromium and Playwright's Python package (which drives /usr/bin/chromium;
# it never downloads a browser of its own).
#
#   make report-deps   the packages above into .venv (make demo and make test need them)
#   make browser       Debian's chromium and a font for its screenshots (the browser test needs them)

REPORT_DEPS_STAMP := $(VENV)/.backstep-report-deps
BROWSER_PACKAGES := chromium fonts-liberation

.PHONY: report-deps browser

$(REPORT_DEPS_STAMP): mk/report.mk $(LOCK) | $(PY)
	$(PIP_INSTALL) $(call reqs,report mcap pandas test)
	@touch $@

report-deps: $(REPORT_DEPS_STAMP)

browser:
	@./tools/install-deps.sh $(BROWSER_PACKAGES)

# The tests that need these fail (instead of skipping) when they are missing (BACKSTEP_TEST_STRICT).
python-test-deps: report-deps browser
demo: report-deps
report: report-deps
