#!/usr/bin/env bash
# The explorer's end-to-end test in a real headless browser: installs Debian's chromium and
# Playwright (in a virtualenv under target/) when missing, builds poppet, runs
# scripts/e2e_explorer.py. Screenshots land in target/e2e/.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v chromium >/dev/null 2>&1; then
    echo "installing chromium (Debian package)"
    if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq chromium >/dev/null
fi
VENV=target/e2e-venv
if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c "import playwright" 2>/dev/null; then
    echo "installing Playwright (PyPI) into $VENV"
    python3 -m venv "$VENV"
    "$VENV/bin/pip" install -q playwright
fi
cargo build --release -p poppet-cli
CHROMIUM="$(command -v chromium)" "$VENV/bin/python" scripts/e2e_explorer.py target/release/poppet target/e2e
