#pragma once
// Writing images so that a failure names the file and its cause (a full disk, a missing folder).
#include <filesystem>
#include <vector>

namespace cv {
class Mat;
}

namespace jr {

// cv::imwrite(path, image, params); throws jr::Error naming the file and, where it can be told,
// why (e.g. "no space left on device") when the image cannot be written.
void WriteImage(const std::filesystem::path& path, const cv::Mat& image,
                const std::vector<int>& params = {});

}  // namespace jr
