#!/usr/bin/env bash
# Fuzzes the scene-file parser, the probe loader and the OBJ/MTL mesh
# loader (issue 8) for a bounded time each, with cargo-fuzz (libFuzzer) on
# the nightly toolchain:
#
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]
#
# Defaults: 60 s, all three targets (scene_parser, probe_loader,
# mesh_loader). Needs `rustup toolchain install nightly` and `cargo install
# cargo-fuzz`. Not part of CI. Corpora grow in fuzz/corpus/<target>/
# (git-ignored), seeded on every run from scenes/*.toml, from the tiny
# probes committed in fuzz/seeds/probe_loader/ (written by
# fuzz/examples/seed_probes.rs: `(cd fuzz && cargo run --example seed_probes
# seeds/probe_loader)`) and from the hand-written OBJ + MTL pairs in
# fuzz/seeds/mesh_loader/ (an OBJ, a NUL byte, then the MTL that every
# `mtllib` gets). Crashes land in fuzz/artifacts/<target>/ and make the
# script exit non-zero. Reproduce one with
#   (cd fuzz && cargo +nightly fuzz run <target> artifacts/<target>/<file>)
# and turn it into a test in tests/fuzz_regressions.rs before fixing it.
set -euo pipefail

seconds="${1:-60}"
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
    targets=(scene_parser probe_loader mesh_loader)
fi
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root/fuzz"

mkdir -p corpus/scene_parser corpus/probe_loader corpus/mesh_loader
cp "$root"/scenes/*.toml corpus/scene_parser/
cp seeds/probe_loader/* corpus/probe_loader/
cp seeds/mesh_loader/* corpus/mesh_loader/

status=0
for target in "${targets[@]}"; do
    echo "== fuzzing $target for ${seconds} s"
    # -timeout: an input taking over 10 s is a hang; -rss_limit_mb (also the
    # single-allocation limit): a small file must not make the loader
    # allocate gigabytes.
    if ! cargo +nightly fuzz run "$target" "corpus/$target" -- \
        -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1; then
        echo "== $target: crash, see fuzz/artifacts/$target/" >&2
        status=1
    fi
done
exit $status
