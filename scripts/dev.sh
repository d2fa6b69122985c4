#!/usr/bin/env bash
# footprint's one entry point on a fresh machine.
#   bash scripts/dev.sh setup      install what is missing and build
#   bash scripts/dev.sh showcase   setup, then render every scene in scenes/ with a contact sheet
#   bash scripts/dev.sh report     setup, then build the HTML report into out/report (args: --quick, --out DIR)
#   bash scripts/dev.sh test       setup, then run every test (Rust unit tests, then pytest)
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
VENV=$ROOT/.venv

say() { printf '\n== %s\n' "$*"; }

install_system_packages() {
    # lavapipe (software Vulkan) and the Vulkan loader, from Debian; Chromium for the report's
    # browser test (tests/test_report.py drives it headless over the DevTools pipe).
    local missing=()
    for pkg in mesa-vulkan-drivers libvulkan1 chromium; do
        dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
    done
    if [ ${#missing[@]} -gt 0 ]; then
        say "installing ${missing[*]}"
        local sudo=""
        [ "$(id -u)" -eq 0 ] || sudo=sudo
        $sudo apt-get update -qq
        DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
    fi
}

install_python() {
    if [ ! -x "$VENV/bin/python" ]; then
        say "creating $VENV"
        python3 -m venv "$VENV"
    fi
    # Reinstall only when requirements.txt changed since the last install.
    local stamp=$VENV/.requirements.sha
    local want
    want=$(sha256sum requirements.txt | cut -d' ' -f1)
    if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
        say "installing Python packages"
        "$VENV/bin/pip" install -q --disable-pip-version-check -r requirements.txt
        echo "$want" > "$stamp"
    fi
}

build() {
    say "building the renderer (cargo build --release --locked)"
    cargo build --release --locked
}

setup() {
    install_system_packages
    install_python
    build
}

case "${1:-}" in
    setup)
        setup
        ;;
    showcase)
        setup
        say "rendering the showcase"
        "$VENV/bin/python" -m py_harness showcase "${@:2}"
        ;;
    report)
        setup
        say "building the report"
        "$VENV/bin/python" -m py_harness report "${@:2}"
        ;;
    test)
        setup
        say "Rust unit tests"
        cargo test --release --locked
        say "end-to-end tests (pytest)"
        "$VENV/bin/python" -m pytest "${@:2}"
        ;;
    *)
        echo "usage: bash scripts/dev.sh setup|showcase|report|test [args...]" >&2
        exit 2
        ;;
esac
