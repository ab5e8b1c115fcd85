#!/usr/bin/env bash
# Rewrites the committed seed corpus tests/fuzz/corpus/<target>/ with socnav_make_fuzz_corpus
# (make_corpus.cc: valid inputs made with the project's encoders), built in the fuzz preset, then
# checks it as ctest Fuzz.CorpusIsValid does. Run it after changing an encoder or a target's
# input layout, and commit what it writes.
# Usage: tests/fuzz/make_corpus.sh
set -euo pipefail
cd "$(dirname "$(readlink -f "$0")")/../.."
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz -j "$(nproc)" --target socnav_make_fuzz_corpus
build/fuzz/tests/fuzz/socnav_make_fuzz_corpus tests/fuzz/corpus
build/fuzz/tests/fuzz/socnav_make_fuzz_corpus --check tests/fuzz/corpus
