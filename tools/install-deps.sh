#!/usr/bin/env bash
# Install the Debian packages named on the command line that are missing
# (NAME, or NAME:ARCH for another architecture's, as multiarch names them).
# Needs root (or sudo) only when something is missing. Afterwards, a package
# whose installed version is not the one requirements/debian.txt names (the
# version the figures were measured with) is said, not refused: Debian 12
# keeps its packages' versions stable, and a point release moves only fixes.
set -euo pipefail
versions="$(dirname "$0")/../requirements/debian.txt"
missing=()
for pkg in "$@"; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "install-deps: need root to install: ${missing[*]}" >&2; exit 1; }
    SUDO=sudo
  fi
  export DEBIAN_FRONTEND=noninteractive
  # A package of another architecture (libgtest-dev:arm64, mk/arm64.mk): Debian multiarch
  # installs it once dpkg knows the architecture (the update below then reads its lists).
  for pkg in "${missing[@]}"; do
    arch=${pkg##*:}
    [ "$arch" != "$pkg" ] || continue
    [ "$arch" = "$(dpkg --print-architecture)" ] && continue
    dpkg --print-foreign-architectures | grep -qx "$arch" || $SUDO dpkg --add-architecture "$arch"
  done
  # One of these at a time (make test runs its prerequisites two at a time, CI has background
  # stages): our own lock, then apt's, waited for when another apt-get holds dpkg's.
  exec 9>"${TMPDIR:-/tmp}/backstep-install-deps.lock"
  flock 9
  $SUDO apt-get -o DPkg::Lock::Timeout=1200 update -qq
  $SUDO apt-get -o DPkg::Lock::Timeout=1200 install -y -qq --no-install-recommends "${missing[@]}"
fi
[ -f "$versions" ] || exit 0
for pkg in "$@"; do
  measured=$(awk -v p="$pkg" '$1 == p {print $2}' "$versions")
  [ -n "$measured" ] || continue
  have=$(dpkg-query -W -f='${Version}\n' "$pkg" 2>/dev/null | head -1 || true)  # (one line per architecture installed)
  [ "$have" = "$measured" ] || echo "install-deps: note: $pkg $have installed; the figures were measured with $measured (requirements/debian.txt)"
done
