// Terminal-aware progress (progress.hpp).
#include "progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace cullkit::cli {

Progress::Progress(std::size_t total) : total_(total), terminal_(::isatty(2) == 1) {}

void Progress::step(const std::string& what) {
  ++done_;
  if (terminal_) draw(what);
}

void Progress::skip(std::size_t n) {
  done_ += n;
}

void Progress::line(const std::string& text) {
  if (mid_line_) std::fputc('\n', stderr);
  mid_line_ = false;
  last_percent_ = -1;  // the bar starts a fresh line after the note
  std::fprintf(stderr, "%s\n", text.c_str());
  std::fflush(stderr);
}

void Progress::draw(const std::string& what) {
  const int percent = total_ == 0 ? 100 : static_cast<int>(100 * done_ / total_);
  if (percent == last_percent_ && done_ != total_) return;  // redraw only when the bar moves
  last_percent_ = percent;
  const int width = 30;
  const int fill = total_ == 0 ? width : static_cast<int>(static_cast<std::size_t>(width) * done_ / total_);
  std::fprintf(stderr, "\r[%.*s%*s] %3d%% %-48.48s", fill, "==============================", width - fill, "",
               percent, what.c_str());
  mid_line_ = true;
  if (done_ >= total_) {
    std::fputc('\n', stderr);
    mid_line_ = false;
  }
  std::fflush(stderr);
}

}  // namespace cullkit::cli
