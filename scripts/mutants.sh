#!/usr/bin/env bash
# Mutation testing with the field's tools (docs/mutation-testing.md):
#   cargo-mutants (crates.io, version pinned below) over the CPU side: the BC1 codec, the mip
#   weights and CPU mips, the scene checks, the bake's sampling;
#   mutmut (requirements-dev.txt) over the metrics, the baseline rule and the oracles: the NumPy
#   ground truth, the closed forms, the environment map, the bare-driver baseline's maths and
#   the three.js peer's Python side ([tool.mutmut] in pyproject.toml: those files against their
#   fast unit tests).
#
#   bash scripts/mutants.sh full    every mutant of the chosen functions (an hour on 2 idle cores)
#   bash scripts/mutants.sh python  the Python side of `full` only (mutmut; no Rust build)
#   bash scripts/mutants.sh ci      the fixed CI-sized subset (mutmut over the baseline rule),
#                                   failing under its kill-rate floor; `dev.sh test` runs it
#
# A survivor is either killed by a new test or listed as equivalent, with why, in
# docs/mutation-testing.md. A mutant no selected test reaches ("no tests") counts as survived.
set -euo pipefail
cd "$(dirname "$0")/.."

CARGO_MUTANTS_VERSION=27.1.0
VENV=${VENV:-.venv}
PY="$VENV/bin/python"
# The CPU functions cargo-mutants examines, each module against its own module's unit tests (a
# test-name filter) so that a mutant costs one incremental rebuild of one crate and a few
# seconds of tests: file, package, test filter, functions (a regex of their names).
RUST_MODULES=(
    "renderer/cpu/src/image/mips.rs footprint-cpu image:: mip_level_count|level_size|box_weights|lanczos3|mip_chain"
    "renderer/cpu/src/bc1/mod.rs footprint-cpu bc1:: decode_block|expand5|expand6|third|levels|pack|palette|better|quantise|evaluate"
    "renderer/cpu/src/bake/tracer.rs footprint-cpu bake:: cosine_direction|receives_light|sample_direction"
    "renderer/scene/src/check/textures.rs footprint-scene check:: check_textures|gpu_size_problem|check_baked_texture"
)
# The Python functions mutmut examines (mutant-name globs over [tool.mutmut]'s files): every
# metric and conversion (not flip_magma, the error map coloured for artifacts, nor
# flip_threads), the baseline rule, the ground truth's sampling, integration and image loop,
# and every function of the other oracles but the bare-driver baseline's frame loop (`run`:
# wgpu-native on a Vulkan adapter, which the bench family runs).
M=py_harness.core.metrics
GT=py_harness.oracles.ground_truth
O=py_harness.oracles
FULL_PY_MUTANTS=(
    "$M.x_srgb_to_linear__*" "$M.x_linear_to_srgb__*" "$M.x_srgb8_to_linear__*" "$M.x_linear_to_srgb8__*"
    "$M.x_as_srgb_float__*" "$M.x_flip__*" "$M.x_mse__*" "$M.x_psnr__*" "$M.x_ssim__*" "$M.x_all_metrics__*"
    "$M.x_disagreement__*" "$M.x_finite_report__*" "py_harness.core.baselines.*"
    "$GT.x__hat_integral__*" "$GT.x_box_weights__*" "$GT.x_resolves__*" "$GT.x_uv_transform__*"
    "$GT.x__strata__*" "$GT.x__jitter__*" "$GT.x__unorm8__*" "$GT.x_decode_texels__*" "$GT.x_render__*"
    "$GT.x__hits__*" "$GT.xǁTextureSamplerǁ*"
    "$O.analytic.*" "$O.environment.*" "$O.bare_plane.x_view_proj__*" "$O.bare_plane.x_mip_levels__*"
    "$O.bare_plane.x_main__*" "$O.threejs.*"
)
# The CI subset: the baseline rule that every sweep's and chart's per-method baseline goes
# through (py_harness/core/baselines.py: compare), against tests/system/test_metrics.py. It runs
# in a folder of its own (target/mutmut-ci) whose [tool.mutmut] names only that file and test,
# so that CI neither generates the full set's mutants nor runs its other tests. The floor is the
# kill rate measured (100%, every survivor killed or listed as equivalent in
# docs/mutation-testing.md) less a margin.
CI_PY_MUTANTS=("py_harness.core.baselines.x_compare*")
CI_PY_FLOOR=90

need_cargo_mutants() {
    if ! cargo mutants --version 2>/dev/null | grep -q "$CARGO_MUTANTS_VERSION"; then
        cargo install cargo-mutants --locked --version "$CARGO_MUTANTS_VERSION"
    fi
}

need_mutmut() {
    "$PY" -m mutmut --version >/dev/null 2>&1 || "$PY" -m pip install -q -r requirements-dev.txt
}

rate() {  # caught missed -> percentage (integer)
    local k=$1 m=$2
    if (( k + m == 0 )); then echo 0; else echo $(( 100 * k / (k + m) )); fi
}

rust() {  # file package test-filter functions: those functions' mutants against that crate's unit tests
    local file=$1 package=$2 filter=$3 fns=$4 out
    out=target/mutants/$(basename "$(dirname "$file")")-$(basename "$file" .rs)
    # In place (the tree is restored after each mutant), the release profile made incremental
    # for the workspace's crates only (registry crates never build incrementally, so the
    # release build's dependencies are reused): a mutant rebuilds one crate's changed codegen
    # units, seconds instead of the minutes of a whole-crate release build.
    CARGO_PROFILE_RELEASE_INCREMENTAL=true cargo mutants --in-place --profile release --no-shuffle \
        -p "$package" --test-workspace=false --cargo-arg=--lib --timeout-multiplier 3 \
        --minimum-test-timeout 60 --output "$out" -f "$file" -F " in ($fns)\$" -F ": replace ($fns) " \
        -- "$filter" || true
    local caught missed
    caught=$(( $(wc -l < "$out/mutants.out/caught.txt") + $(wc -l < "$out/mutants.out/timeout.txt") ))
    missed=$(wc -l < "$out/mutants.out/missed.txt")
    echo "cargo-mutants $file: caught $caught, missed $missed (unviable $(wc -l < "$out/mutants.out/unviable.txt"))"
    RUST_CAUGHT=$(( RUST_CAUGHT + caught )); RUST_MISSED=$(( RUST_MISSED + missed ))
}

python_mutants() {  # mutant name globs... (run in the current folder, under its pyproject.toml)
    rm -rf mutants
    # One OpenMP thread: mutmut forks each mutant's test run from a process that has already
    # run FLIP (flip_evaluator is OpenMP), and a fork of a process with OpenMP threads hangs
    # in the child until mutmut's timeout, which would count every FLIP mutant as killed.
    OMP_NUM_THREADS=1 "$PY" -m mutmut run --max-children 2 "$@" >/dev/null || true
    local res killed survived
    res=$("$PY" -m mutmut results --all true 2>/dev/null || true)
    killed=$(grep -cE ': (killed|timeout)$' <<<"$res" || true)
    survived=$(grep -cE ': (survived|no tests)$' <<<"$res" || true)
    echo "mutmut: killed $killed, survived $survived"
    grep -E ': (survived|no tests)$' <<<"$res" || true
    PY_RATE=$(rate "$killed" "$survived")
}

ci_folder() {  # target/mutmut-ci: the repository's Python side under a [tool.mutmut] of the CI subset
    local dir=target/mutmut-ci
    rm -rf "$dir"
    mkdir -p "$dir"
    ln -s ../../py_harness "$dir/py_harness"
    ln -s ../../tests "$dir/tests"
    cp pytest.ini "$dir/"
    cat > "$dir/pyproject.toml" <<'TOML'
[tool.mutmut]
source_paths = ["py_harness"]
only_mutate = ["py_harness/core/baselines.py"]
pytest_add_cli_args_test_selection = ["tests/system/test_metrics.py"]
pytest_add_cli_args = ["-p", "no:cacheprovider", "-q"]
also_copy = ["pytest.ini"]
TOML
    echo "$dir"
}

case "${1:-}" in
    full)
        need_cargo_mutants
        need_mutmut
        RUST_CAUGHT=0 RUST_MISSED=0
        for m in "${RUST_MODULES[@]}"; do
            # shellcheck disable=SC2086
            rust $m
        done
        python_mutants "${FULL_PY_MUTANTS[@]}"
        echo "kill rates: cargo-mutants $(rate "$RUST_CAUGHT" "$RUST_MISSED")%, mutmut ${PY_RATE}%"
        ;;
    python)
        need_mutmut
        python_mutants "${FULL_PY_MUTANTS[@]}"
        echo "kill rate: mutmut ${PY_RATE}%"
        ;;
    ci)
        need_mutmut
        PY=$(realpath -s "$PY")  # the venv's own path (its python is a link out of it)
        cd "$(ci_folder)"
        python_mutants "${CI_PY_MUTANTS[@]}"
        echo "kill rate: mutmut ${PY_RATE}% (floor $CI_PY_FLOOR)"
        if (( PY_RATE < CI_PY_FLOOR )); then
            echo "mutation testing: kill rate ${PY_RATE}% under its floor ${CI_PY_FLOOR}%: a test no longer tells a wrong baseline rule from the right one" >&2
            exit 1
        fi
        ;;
    *)
        echo "usage: bash scripts/mutants.sh full|python|ci" >&2
        exit 2
        ;;
esac
