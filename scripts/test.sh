#!/usr/bin/env bash
# The whole test suite, from a fresh Debian 12 machine: installs the packages, builds a Release
# tree and an AddressSanitizer+UBSan tree, and runs every test in both. Each phase's time is
# printed (scripts/phase.sh); scripts/compile-profile.py BUILD_DIR says where a build's went.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/phase.sh
total=$SECONDS

phase "install packages" bash scripts/install-deps.sh
phase "Release build" bash scripts/build.sh build -DHDC_WERROR=ON -DHDC_REQUIRE_PYTHON=ON
phase "Release tests" ctest --test-dir build --output-on-failure -j "$(nproc)" --timeout 900
# A single-node cluster of its own: the README's job array, merge and recovery.
phase "Slurm check" bash scripts/slurm-check.sh build

# The sanitizer tree builds the libraries, hdc-eval and the test programs it runs: no
# benchmarks, no Python module, no python-labelled tests (tests/CMakeLists.txt). -g1 (line
# tables: enough for sanitizer stack traces) compiles much faster than full -g.
phase "ASan+UBSan build" bash scripts/build.sh build-asan -DHDC_SANITIZE=ON \
  -DHDC_BUILD_BENCHMARKS=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG"
# Python-driven tests (torch parity) are covered by the Release run; under ASan they would load
# torch into an instrumented process tree for no extra coverage of our code.
phase "ASan+UBSan tests" env ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j "$(nproc)" --timeout 1800 -LE python
echo "== test.sh done in $((SECONDS - total)) s"
