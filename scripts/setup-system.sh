#!/usr/bin/env bash
# Installs the system packages the tests and the lab need, if they are missing:
# Debian's chromium (driven by Playwright in the end-to-end tests) and Node.js + npm
# (to bundle js/). Idempotent; does nothing when all are present.
set -euo pipefail

missing=()
command -v chromium >/dev/null 2>&1 || missing+=(chromium)
command -v node >/dev/null 2>&1 || missing+=(nodejs)
command -v npm >/dev/null 2>&1 || missing+=(npm)
[ ${#missing[@]} -eq 0 ] && exit 0

if [ "$(id -u)" -eq 0 ]; then
  SUDO=""
elif command -v sudo >/dev/null 2>&1; then
  SUDO="sudo"
else
  echo "setup: please install these Debian packages (needs root): ${missing[*]}" >&2
  exit 1
fi
echo "setup: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
