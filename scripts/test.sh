#!/usr/bin/env bash
# The whole test suite, from a fresh Debian 12 machine: installs the packages, builds a Release
# tree and an AddressSanitizer+UBSan tree, and runs every test in both.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh

echo "== Release build"
bash scripts/build.sh build -DHDC_WERROR=ON -DHDC_REQUIRE_PYTHON=ON
echo "== Release tests"
ctest --test-dir build --output-on-failure -j "$(nproc)" --timeout 900
echo "== Slurm check (a single-node cluster of its own; README's job array, merge and recovery)"
bash scripts/slurm-check.sh build

echo "== ASan+UBSan build"
# -g1 (line tables: enough for sanitizer stack traces) compiles much faster than full -g.
bash scripts/build.sh build-asan -DHDC_SANITIZE=ON -DHDC_BUILD_BENCHMARKS=OFF \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG"
echo "== ASan+UBSan tests"
# Python-driven tests (torch parity) are covered by the Release run; under ASan they would load
# torch into an instrumented process tree for no extra coverage of our code.
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j "$(nproc)" --timeout 1800 -LE python
