#!/usr/bin/env bash
# footprint's one entry point on a fresh machine.
#   bash scripts/dev.sh setup      install what is missing and build
#   bash scripts/dev.sh showcase   setup, then render every scene in scenes/ with a contact sheet
#   bash scripts/dev.sh report     setup, then build the HTML report into out/report (args: --quick, --out DIR)
#   bash scripts/dev.sh test       setup, then the static checks, then every test (Rust tests, then pytest,
#                                  then the CI subset of mutation testing)
#   bash scripts/dev.sh lint       only the static checks: rustfmt, clippy, ruff, the import cycle check
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
VENV=$ROOT/.venv

# Each step names itself with the seconds since the script started, so a CI log shows where the
# time goes.
say() { printf '\n== [%ss] %s\n' "$SECONDS" "$*"; }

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
    # Reinstall only when the requirements changed since the last install. requirements-dev.txt
    # is requirements.txt and the test tools (mutmut, for `scripts/mutants.sh ci`).
    local stamp=$VENV/.requirements.sha
    local want
    want=$(cat requirements.txt requirements-dev.txt | sha256sum | cut -d' ' -f1)
    if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
        say "installing Python packages"
        "$VENV/bin/pip" install -q --disable-pip-version-check -r requirements-dev.txt
        echo "$want" > "$stamp"
    fi
}

install_node_packages() {
    # three.js, the peer renderer of the three.js page (py_harness/oracles/threejs.py), pinned in
    # package-lock.json. npm from Debian where there is none (a Node.js from elsewhere brings its
    # own npm, which Debian's package would conflict with). `npm ci` only when the lock changed
    # since the last install; --prefer-offline takes what npm's cache has, so a re-install needs
    # no network.
    if ! command -v npm >/dev/null 2>&1; then
        say "installing nodejs npm"
        local sudo=""
        [ "$(id -u)" -eq 0 ] || sudo=sudo
        $sudo apt-get update -qq
        DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends nodejs npm
    fi
    local stamp=node_modules/.package-lock.sha
    local want
    want=$(sha256sum package-lock.json | cut -d' ' -f1)
    if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
        say "installing three.js (npm ci)"
        npm ci --prefer-offline --no-audit --no-fund
        echo "$want" > "$stamp"
    fi
}

install_rust_components() {
    # rustfmt and clippy for the static checks (a minimal rustup profile has neither).
    local missing=()
    cargo fmt --version >/dev/null 2>&1 || missing+=(rustfmt)
    cargo clippy --version >/dev/null 2>&1 || missing+=(clippy)
    if [ ${#missing[@]} -gt 0 ]; then
        say "installing ${missing[*]} (rustup component add)"
        rustup component add "${missing[@]}"
    fi
}

build() {
    # The whole workspace in one build, the binding's crate included: Cargo resolves features
    # over the packages it builds, and the binding's dependencies (numpy, pyo3) turn on features
    # of crates that sit under everything (num-traits under half, image and naga; syn under
    # serde's derive). Built without the binding, the program's crates would all be compiled a
    # second time, with those features, by maturin below (tests/system/test_workspace.py holds
    # the two resolutions equal). PYO3_BUILD_EXTENSION_MODULE, which maturin also sets, links
    # the binding as a Python extension (no libpython).
    say "building the renderer and the binding's crates (cargo build --release --locked --workspace)"
    PYO3_BUILD_EXTENSION_MODULE=1 cargo build --release --locked --workspace
    # The Python package (pyproject.toml) into .venv, editable: `import footprint` is the
    # binding built here, in the same target folder, so only PyO3's crates and the binding's
    # compile again (maturin's interpreter settings re-run PyO3's build scripts); py_harness
    # is imported from the checkout. `pip install .` does the same into any environment, from
    # a fresh build.
    say "building the Python binding into $VENV (maturin develop --release --locked)"
    VIRTUAL_ENV="$VENV" "$VENV/bin/maturin" develop --release --locked -q
}

setup() {
    install_system_packages
    install_python
    install_node_packages
    install_rust_components
    build
}

# The static checks, each named in the output. All of them run; the step fails at the end if
# any of them failed, naming which.
lint() {
    local failed=()
    check() {
        local name=$1
        shift
        say "$name ($*)"
        "$@" || failed+=("$name")
    }
    check rustfmt cargo fmt --all --check
    # --release: the release build's profile, so clippy shares its build scripts and proc-macros
    # and keeps its own checked dependencies in target/release between runs.
    check clippy cargo clippy --workspace --all-targets --release --locked -- -D warnings
    check ruff "$VENV/bin/ruff" check .
    check "import cycles" "$VENV/bin/python" scripts/check_cycles.py .
    if [ ${#failed[@]} -gt 0 ]; then
        local list
        list=$(printf ', %s' "${failed[@]}")
        printf '\n== static checks failed: %s\n' "${list:2}" >&2
        return 1
    fi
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
    lint)
        install_python
        install_rust_components
        lint
        ;;
    test)
        setup
        lint
        say "Rust tests (cargo test --release --locked --workspace)"
        cargo test --release --locked --workspace
        # One pytest process per core (pytest-xdist), up to four, each given whole files
        # (--dist loadfile: a file's module fixtures are built once); tests/conftest.py starts the
        # longest files first. Lavapipe's own threads leave a core idle while Python and NumPy
        # work, which the second process fills.
        procs=$(nproc)
        (( procs > 4 )) && procs=4
        (( procs < 2 )) && procs=2
        say "end-to-end tests (pytest, $procs processes)"
        "$VENV/bin/python" -m pytest -n "$procs" --dist loadfile "${@:2}"
        say "mutation testing, the CI subset (scripts/mutants.sh ci: mutmut over the baseline rule, kill-rate floor)"
        VENV="$VENV" bash scripts/mutants.sh ci
        say "every test passed"
        ;;
    *)
        echo "usage: bash scripts/dev.sh setup|showcase|report|test|lint [args...]" >&2
        exit 2
        ;;
esac
