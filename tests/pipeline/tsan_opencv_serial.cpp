// Under ThreadSanitizer the pipeline tests keep OpenCV serial (cv::setNumThreads(1) before any
// test runs): OpenCV's pool is TBB, which is not instrumented, so TSan cannot see TBB's
// hand-offs and reports e.g. SIFT keypoints made in a TBB worker and freed after the join.
// With one OpenCV thread, parallel_for_ runs its body in the calling thread; our own threads
// (the asynchronous bundle adjustment worker, the front end's geometry thread) are unchanged,
// and they are what the TSan stage checks (scripts/test-tsan.sh, docs/reliability.md).
#include <opencv2/core/utility.hpp>

#if defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define JR_TEST_TSAN 1
#endif
#endif
#if defined(__SANITIZE_THREAD__)
#define JR_TEST_TSAN 1
#endif

#ifdef JR_TEST_TSAN
namespace {
const bool kOpenCvSerial = [] {
  cv::setNumThreads(1);
  return true;
}();
}  // namespace
#endif
