#include "core/progress.h"

#include <unistd.h>

#include <cstdio>

namespace jr {

Progress::Progress(std::string label, int total, bool enabled)
    : label_(std::move(label)), total_(total), enabled_(enabled), tty_(::isatty(2) != 0) {}

void Progress::Update(int done) {
  if (!enabled_ || total_ <= 0) return;
  const double ms = timer_.ElapsedMs();
  const double rate = ms > 0 ? done * 1000.0 / ms : 0.0;
  if (tty_) {
    if (ms - last_draw_ms_ < 100 && done < total_) return;
    last_draw_ms_ = ms;
    const int width = 30;
    const int fill = static_cast<int>(static_cast<double>(width) * done / total_);
    std::fprintf(stderr, "\r%s [%.*s%*s] %d/%d %.1f/s", label_.c_str(), fill,
                 "##############################", width - fill, "", done, total_, rate);
    std::fflush(stderr);
  } else {
    const int step = total_ >= 100 ? total_ / 10 : 10;
    if (done / step == last_line_ && done < total_) return;
    last_line_ = done / step;
    std::fprintf(stderr, "%s: %d/%d (%.1f/s)\n", label_.c_str(), done, total_, rate);
  }
}

void Progress::Finish() {
  if (enabled_ && tty_) std::fprintf(stderr, "\n");
}

}  // namespace jr
