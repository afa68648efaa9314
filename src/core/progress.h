#pragma once
// Progress on stderr for long work: a redrawn bar on a TTY, otherwise one line every N items so
// logs of nightly runs stay readable.
#include <string>

#include "core/timer.h"

namespace jr {

class Progress {
 public:
  Progress(std::string label, int total, bool enabled = true);
  void Update(int done);  // call with the number of finished items
  void Finish();

 private:
  std::string label_;
  int total_;
  bool enabled_, tty_;
  int last_line_ = -1;
  double last_draw_ms_ = -1e9;
  Timer timer_;
};

}  // namespace jr
