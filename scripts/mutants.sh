#!/usr/bin/env bash
# Mutation testing with the field's tools (docs/mutation-testing.md):
#   cargo-mutants (crates.io, version pinned below) over the CPU side: the BC1 codec, the mip
#   weights and CPU mips, the scene checks, the bake;
#   mutmut (requirements-dev.txt) over the metrics and the baseline rule ([tool.mutmut] in
#   pyproject.toml).
#
#   bash scripts/mutants.sh full    every mutant of the chosen modules (hours on 2 cores)
#   bash scripts/mutants.sh ci      the fixed CI-sized subset, failing under its kill-rate floor
#
# A survivor is either killed by a new test or listed as equivalent, with why, in
# docs/mutation-testing.md.
set -euo pipefail
cd "$(dirname "$0")/.."

CARGO_MUTANTS_VERSION=27.1.0
VENV=${VENV:-.venv}
PY="$VENV/bin/python"
# The CPU modules cargo-mutants examines in full.
RUST_FILES=(renderer/cpu/src/bc1/mod.rs renderer/cpu/src/image/mips.rs renderer/scene/src/check/textures.rs
            renderer/cpu/src/bake/tracer.rs)
# The CI subset: the BC1 decoder's functions (what every compressed texel goes through) and the
# baseline rule with the metrics' cross-check. Floors: the kill rates measured, less a margin.
CI_RUST_RE=' in (decode_block|expand5|expand6|third|levels|pack)$'
CI_RUST_FLOOR=90
CI_PY_MUTANTS=("py_harness.core.baselines.x_compare*" "py_harness.core.metrics.x_disagreement*")
CI_PY_FLOOR=85

need_tools() {
    if ! cargo mutants --version 2>/dev/null | grep -q "$CARGO_MUTANTS_VERSION"; then
        cargo install cargo-mutants --locked --version "$CARGO_MUTANTS_VERSION"
    fi
    "$PY" -m mutmut --version >/dev/null 2>&1 || "$PY" -m pip install -q -r requirements-dev.txt
}

rate() {  # caught missed -> percentage (integer)
    local k=$1 m=$2
    if (( k + m == 0 )); then echo 0; else echo $(( 100 * k / (k + m) )); fi
}

rust() {  # extra cargo-mutants args...
    # --in-place: the build reuses the target directory; the tree is restored after each mutant
    cargo mutants --in-place --profile release --no-shuffle -p footprint-cpu -p footprint-scene \
        --output target/mutants "$@" || true
    local out=target/mutants/mutants.out
    local caught missed
    caught=$(wc -l < "$out/caught.txt"); missed=$(wc -l < "$out/missed.txt")
    caught=$(( caught + $(wc -l < "$out/timeout.txt") ))
    echo "cargo-mutants: caught $caught, missed $missed (unviable $(wc -l < "$out/unviable.txt"))"
    RUST_RATE=$(rate "$caught" "$missed")
}

python_mutants() {  # mutant name globs...
    rm -rf mutants
    "$PY" -m mutmut run --max-children 2 "$@" >/dev/null || true
    local res killed survived
    res=$("$PY" -m mutmut results --all true 2>/dev/null || true)
    killed=$(grep -cE ': (killed|timeout)$' <<<"$res" || true)
    survived=$(grep -cE ': survived$' <<<"$res" || true)
    echo "mutmut: killed $killed, survived $survived"
    grep -E ': survived$' <<<"$res" || true
    PY_RATE=$(rate "$killed" "$survived")
}

case "${1:-}" in
    full)
        need_tools
        args=()
        for f in "${RUST_FILES[@]}"; do args+=(-f "$f"); done
        rust "${args[@]}"
        python_mutants
        echo "kill rates: cargo-mutants ${RUST_RATE}%, mutmut ${PY_RATE}%"
        ;;
    ci)
        need_tools
        rust -f renderer/cpu/src/bc1/mod.rs -F "$CI_RUST_RE"
        python_mutants "${CI_PY_MUTANTS[@]}"
        echo "kill rates: cargo-mutants ${RUST_RATE}% (floor $CI_RUST_FLOOR), mutmut ${PY_RATE}% (floor $CI_PY_FLOOR)"
        (( RUST_RATE >= CI_RUST_FLOOR && PY_RATE >= CI_PY_FLOOR ))
        ;;
    *)
        echo "usage: bash scripts/mutants.sh full|ci" >&2
        exit 2
        ;;
esac
