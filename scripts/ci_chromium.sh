#!/usr/bin/env bash
# Make sure headless Chromium and its WebDriver are here for the web app's browser tests
# (tests/test_app_browser.py), from Debian's packages `chromium` and `chromium-driver`.
#
#   bash scripts/ci_chromium.sh
#
# Does nothing when both are already installed. Otherwise installs them with apt-get, which
# needs root (CI runs as root); without root it says so and exits 1. Progress goes to stderr.
set -euo pipefail

say() { echo "ci_chromium: $*" >&2; }

present() {
    command -v chromium >/dev/null 2>&1 && command -v chromedriver >/dev/null 2>&1
}

if present; then
    say "found $(chromium --version 2>/dev/null || echo chromium) and chromedriver"
    exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
    say "chromium or chromedriver is missing and this is not root: cannot apt-get install them"
    exit 1
fi
say "installing Debian's chromium and chromium-driver"
export DEBIAN_FRONTEND=noninteractive
apt-get update -q >&2
apt-get install -y -q chromium chromium-driver >&2
if ! present; then
    say "apt-get ran but chromium or chromedriver is still not on PATH"
    exit 1
fi
say "installed $(chromium --version 2>/dev/null || echo chromium)"
