#!/usr/bin/env bash
# ThreadSanitizer stage (docs/reliability.md): builds only what the threaded code paths need
# (test_mapping and test_pipeline) into build-tsan/ without benchmarks; the tests' helper
# processes (`jointrecon render` and `eval`, single-threaded) are the main build's binary
# (JR_MAIN_BIN, default build/bin/jointrecon, built by the first stage of scripts/test.sh).
# Then it runs the mapping tests (asynchronous bundle adjustment overlapping tracking,
# tests/mapping/async_overlap_test.cpp) and the pipeline tests that run BA async or two
# front-end threads (tests/pipeline/reliability_test.cpp, end_to_end_test.cpp). Ceres runs
# single-threaded (bundle_adjustment.cpp); CHOLMOD under it runs OpenMP regions in uninstrumented
# libgomp, and GDAL (under cv::imread) takes its own locks in both orders: the two suppressions
# of .ci/tsan.supp, with the reasons. OpenCV's pool is TBB, not instrumented either, so OpenCV
# runs serially in the pipeline tests (cv::setNumThreads(1) before any test,
# tests/pipeline/tsan_opencv_serial.cpp; the thread-count test varies only our own front-end
# thread there). Any report fails the stage (halt_on_error, exit code 66).
# JR_TSAN_PIPELINE=0 leaves the pipeline tests out (about 5 min of the stage).
# Usage: scripts/test-tsan.sh [extra gtest args...]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup-deps.sh
launcher=()
if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
if [[ ! -f build-tsan/CMakeCache.txt ]]; then
  cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DJR_SANITIZE=thread \
    -DJR_BUILD_BENCH=OFF "${launcher[@]}"
fi
t0=$SECONDS
targets=(test_mapping)
[[ ${JR_TSAN_PIPELINE:-1} == 1 ]] && targets+=(test_pipeline)
cmake --build build-tsan -j"${JR_JOBS:-2}" --target "${targets[@]}"
echo "tsan: build $((SECONDS - t0)) s" >&2
main_bin=${JR_MAIN_BIN:-$PWD/build/bin/jointrecon}
[[ -x $main_bin ]] || { echo "tsan: $main_bin not built (run scripts/build.sh first)" >&2; exit 1; }
ln -sf "$(realpath "$main_bin")" build-tsan/bin/jointrecon
export TSAN_OPTIONS="halt_on_error=1:exitcode=66:second_deadlock_stack=1:history_size=4:suppressions=$PWD/.ci/tsan.supp"
export OPENCV_FOR_THREADS_NUM=1
export JR_SOURCE_DIR="$PWD" JR_BIN_DIR="$PWD/build-tsan/bin"
t1=$SECONDS
build-tsan/bin/test_mapping "$@"
# The pipeline tests that run BA async (overlapping tracking, merging mid-run), two front-end
# threads, or check the prefetch worker of overlap_frontend (every run uses it).
if [[ ${JR_TSAN_PIPELINE:-1} == 1 ]]; then
  build-tsan/bin/test_pipeline --gtest_filter='*Async*:*Thread*:*Overlap*:*Prefetch*' "$@"
fi
echo "tsan: tests $((SECONDS - t1)) s, no report" >&2
