#!/usr/bin/env bash
# Write requirements/debian.txt: every Debian package a make target installs
# (each tools/install-deps.sh call of the makefiles), with the version installed
# here. Run it on the machine the figures were measured on, after `bash .ci/run`.
set -euo pipefail
cd "$(dirname "$0")/.."
pkgs=$(make -pn -f Makefile 2>/dev/null \
  | sed -nE 's/^(APT_PACKAGES|BROWSER_PACKAGES|FW_PACKAGES|SAN_PACKAGES) :?= (.*)/\2/p'
  grep -hoE 'install-deps.sh [a-z0-9 .+-]+$' Makefile mk/*.mk | sed 's/install-deps.sh //')
{
  echo "# The Debian 12 packages the make targets install (tools/install-deps.sh), at the versions the"
  echo "# figures were measured with ($(. /etc/os-release && echo "$PRETTY_NAME"), $(date -u +%F)). install-deps.sh"
  echo "# says when an installed version differs. Regenerate: tools/debian-versions.sh"
  for p in $(tr ' ' '\n' <<<"$pkgs" | grep -v '^$' | sort -u); do
    v=$( (dpkg-query -W -f='${db:Status-Abbrev} ${Version}' "$p" 2>/dev/null || true) | awk '$1 == "ii" {print $2}')
    # Not installed when this ran: the version apt would install (Debian 12's candidate).
    [ -n "$v" ] || v="$(apt-cache policy "$p" 2>/dev/null | awk '/Candidate:/ {print $2}')  # candidate, not installed here"
    printf '%s %s\n' "$p" "$v"
  done
} > requirements/debian.txt
cat requirements/debian.txt
