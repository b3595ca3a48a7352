#pragma once
// Progress on stderr that follows the terminal convention: a redrawn bar (carriage returns) only
// when stderr is a terminal, otherwise one plain line per finished unit of work, so a logged
// stderr (`2> log`) holds lines, not every redraw.
#include <cstddef>
#include <string>

namespace cullkit::cli {

/// A progress meter over `total` steps.
class Progress {
 public:
  /// Draws a bar when stderr is a terminal (isatty(2)); otherwise stays quiet until line().
  explicit Progress(std::size_t total);
  /// Advances by one step; redraws the bar when its percentage moves (terminal only).
  void step(const std::string& what);
  /// Skips `n` steps (work that was not done, e.g. a structure this build lacks).
  void skip(std::size_t n);
  /// Prints a whole line: on a terminal it ends the bar's line first. Use for notes and for the
  /// per-scene lines a non-terminal gets.
  void line(const std::string& text);
  /// True when the bar is drawn.
  [[nodiscard]] bool terminal() const noexcept { return terminal_; }

 private:
  void draw(const std::string& what);
  std::size_t total_;
  std::size_t done_{0};
  int last_percent_{-1};
  bool terminal_;
  bool mid_line_{false};
};

}  // namespace cullkit::cli
