#include "io/image.h"

#include <cerrno>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "core/error.h"
#include "core/fs.h"

namespace jr {

void WriteImage(const std::filesystem::path& path, const cv::Mat& image,
                const std::vector<int>& params) {
  errno = 0;
  bool ok = false;
  std::string what;
  try {
    ok = cv::imwrite(path.string(), image, params);
  } catch (const cv::Exception& e) {
    what = std::string(": ") + e.what();
  }
  JR_CHECK(ok, path.string(), ": cannot write image", WriteFailureReason(path), what);
}

}  // namespace jr
