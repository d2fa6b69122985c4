#!/usr/bin/env bash
# Fuzz a target of fuzz/ with cargo-fuzz (libFuzzer, coverage-guided) for a bounded time:
# `scene`, the scene parser (load::parse + load::check + render::prepare, no GPU), or `gltf`,
# any bytes as a .gltf/.glb file (container, document, import, every primitive and image).
# Needs a nightly toolchain; installs cargo-fuzz from crates.io when it is missing.
#   bash scripts/fuzz.sh [TARGET] [SECONDS]   fuzz for SECONDS (default 60), growing fuzz/corpus/TARGET
#   bash scripts/fuzz.sh [TARGET] cmin        minimise fuzz/corpus/TARGET (before committing it)
#   bash scripts/fuzz.sh seed                 rewrite the seed corpora, fuzz/files/ and fuzz/scene.dict
# TARGET defaults to scene. A crash is saved under fuzz/artifacts/TARGET/; `cargo test`
# replays that folder and the corpus on stable (renderer/cpu/tests/fuzz_corpus.rs), so commit
# a crash with its fix.
# FUZZ_SANITIZER=address builds with AddressSanitizer (slower; default none: the code is safe
# Rust, and panics, overflows and debug assertions are what the target looks for).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD

if ! rustup toolchain list 2>/dev/null | grep -q '^nightly'; then
    echo "scripts/fuzz.sh: cargo-fuzz needs a nightly toolchain: rustup toolchain install nightly" >&2
    exit 2
fi
if ! cargo fuzz --version >/dev/null 2>&1; then
    echo "== installing cargo-fuzz"
    cargo install cargo-fuzz --locked
fi

sanitizer=${FUZZ_SANITIZER:-none}
cd "$ROOT/fuzz"
target=scene
case "${1:-}" in
    scene|gltf) target=$1; shift ;;
esac
# the scene parser's dictionary: JSON tokens, which a .gltf file is made of too
dict=(-dict=scene.dict)
case "${1:-60}" in
    cmin)
        cargo +nightly fuzz cmin --sanitizer "$sanitizer" "$target" "corpus/$target" -- "${dict[@]}"
        ;;
    seed)
        "$ROOT/.venv/bin/python" seed_corpus.py
        ;;
    *[!0-9]*)
        echo "usage: bash scripts/fuzz.sh [scene|gltf] [SECONDS|cmin|seed]" >&2
        exit 2
        ;;
    *)
        secs=${1:-60}
        echo "== fuzzing target $target for ${secs} s (corpus: fuzz/corpus/$target)"
        # -timeout: an input slower than 10 s is a finding; -rss_limit_mb: so is one using over
        # 4 GiB (the budget is 2 GiB of GPU memory, checked before the big allocations).
        cargo +nightly fuzz run --sanitizer "$sanitizer" "$target" "corpus/$target" -- \
            -max_total_time="$secs" "${dict[@]}" -timeout=10 -rss_limit_mb=4096 -max_len=65536 \
            -print_final_stats=1
        ;;
esac
