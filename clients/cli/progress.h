// Progress: the one progress display of the long `tabula` commands (train, eval
// matches, endgame builds, tournaments). Use it like this:
//
//   Progress progress({.unit = "episodes", .total = target, .initial = before,
//                      .label = "train", .quiet = json});
//   for (...) progress.update(done, [&] { return "epsilon 0.52, 627 states"; });
//   progress.finish();
//
// It writes to standard error, as tqdm and cargo do: standard output keeps the
// command's result (a summary line, or the one JSON object under --json), so
// `tabula ... --json | jq` and `> out.txt` see no progress text.
//  - On a terminal: one line redrawn in place with \r, at most 10 times a second
//    ("train: [#######-----]  45% 900,000/2,000,000  2.13M episodes/s  ETA 0.5 s
//    epsilon 0.60, 627 states"; the bar takes the room the text leaves, and the
//    line is cut to the terminal's width), and at finish() the final line
//    ("train: 2,000,000/2,000,000 episodes in 0.95 s, 2.11M episodes/s; epsilon
//    0.10, 627 states") with a line end.
//  - Not a terminal (a log, a pipe): the same text without the bar as a plain
//    line every 10 seconds, and the final line.
//  - quiet (--json): nothing at all.
//
// Cost: update() is an inline store, decrement and compare; only every `stride`
// calls does it read the clock, and the stride adapts (1 to 1024) so that happens
// about once a millisecond whatever the caller's loop costs. A hot loop may call it
// per item (bench/progress_bench.cc measures it; docs/benchmarks.md). The detail
// function runs only when a line is drawn. Not thread-safe: one thread updates it.
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace tabula::cli {

struct ProgressOptions {
  std::string unit = "items";  // plural noun of what is counted: the rate reads "<unit>/s"
  std::int64_t total = 0;      // items when done; 0 if unknown (no bar, percentage or ETA)
  std::int64_t initial = 0;    // items done before this run (a resumed training): not in the rate
  std::string label;           // first word of the line ("train"); may be empty
  bool quiet = false;          // --json: draw nothing
  // Where and how to draw; the defaults are what commands want, tests change them.
  std::FILE* out = stderr;
  enum class Style { kAuto, kBar, kLines } style = Style::kAuto;  // kAuto: kBar on a terminal
};

class Progress {
 public:
  explicit Progress(ProgressOptions options);
  // Ends a drawn bar's line when finish() was not called (an error message follows).
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // `done` items so far, counting options.initial (a position, not an increment).
  void update(std::int64_t done) {
    done_ = done;
    if (--countdown_ <= 0 && due()) draw();
  }
  // The same; `detail()` returns the line's free text and runs only when it is drawn.
  template <class DetailFn>
  void update(std::int64_t done, DetailFn&& detail) {
    done_ = done;
    if (--countdown_ <= 0 && due()) {
      detail_ = detail();
      draw();
    }
  }
  // Sets the free text for the next line (a string copy: per round, not per item).
  void set_detail(std::string detail) { detail_ = std::move(detail); }
  // Prints `line` on a line of its own (above the bar, which is redrawn).
  void note(std::string_view line);
  // Prints the final line (done, elapsed time, rate, detail). Later calls do nothing.
  void finish();

 private:
  using Clock = std::chrono::steady_clock;
  bool due();  // reads the clock, adapts the stride; true when a line is due
  void draw();
  std::string text(bool final);
  void write_line(const std::string& line, bool end);

  ProgressOptions options_;
  bool bar_ = false;       // redraw in place (a terminal)
  bool finished_ = false;  // finish() ran, or quiet
  std::int64_t done_ = 0;
  std::int64_t countdown_ = 1, stride_ = 1;
  Clock::time_point start_, last_poll_, last_draw_;
  Clock::duration interval_;
  std::string detail_;
  std::size_t width_ = 79;            // the line's room on a terminal (its width - 1)
  std::size_t bar_width_ = SIZE_MAX;  // the bar's width once drawn (it only shrinks)
  std::size_t drawn_width_ = 0;       // of the line on screen now, 0 if none
};

}  // namespace tabula::cli
