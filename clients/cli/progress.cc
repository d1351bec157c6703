#include "clients/cli/progress.h"

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace tabula::cli {
namespace {

using namespace std::chrono_literals;

constexpr auto kBarInterval = 100ms;  // redraws at most 10 times a second
constexpr auto kLineInterval = 10s;   // a plain line every 10 seconds
constexpr auto kPollInterval = 1ms;   // how often update() aims to read the clock
constexpr std::int64_t kMaxStride = 1024;
constexpr std::size_t kMinBarWidth = 10, kMaxBarWidth = 30;

std::string format_count(std::int64_t n) {
  std::string digits = std::to_string(n < 0 ? -n : n), out;
  for (std::size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) out += ',';
    out += digits[i];
  }
  return n < 0 ? "-" + out : out;
}

std::string format_number(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

// 3 significant figures with k/M/G: 853, 85.3k, 2.13M.
std::string format_rate(double per_second) {
  const char* suffix = "";
  for (const char* s : {"k", "M", "G"}) {
    if (per_second < 999.5) break;
    per_second /= 1000;
    suffix = s;
  }
  const char* format = per_second < 9.995 ? "%.2f" : per_second < 99.95 ? "%.1f" : "%.0f";
  return format_number(format, per_second) + suffix;
}

// 0.4 s, 12 s, 3:07, 1:02:03.
std::string format_duration(double seconds) {
  if (seconds < 9.95) return format_number("%.1f s", seconds);
  if (seconds < 59.5) return format_number("%.0f s", seconds);
  const auto whole = static_cast<std::int64_t>(std::llround(seconds));
  char buffer[32];
  if (whole < 3600) {
    std::snprintf(buffer, sizeof buffer, "%d:%02d", int(whole / 60), int(whole % 60));
  } else {
    std::snprintf(buffer, sizeof buffer, "%lld:%02d:%02d", static_cast<long long>(whole / 3600),
                  int(whole / 60 % 60), int(whole % 60));
  }
  return buffer;
}

std::size_t terminal_width(std::FILE* out) {
  winsize size{};
  if (ioctl(fileno(out), TIOCGWINSZ, &size) == 0 && size.ws_col > 0) return size.ws_col;
  return 80;
}

}  // namespace

Progress::Progress(ProgressOptions options)
    : options_(std::move(options)),
      start_(Clock::now()),
      last_poll_(start_ - std::chrono::seconds(1)),  // the first call reads the clock again soon
      last_draw_(start_) {
  using Style = ProgressOptions::Style;
  bar_ = options_.style == Style::kBar ||
         (options_.style == Style::kAuto && isatty(fileno(options_.out)) == 1);
  interval_ = bar_ ? Clock::duration(kBarInterval) : Clock::duration(kLineInterval);
  if (options_.quiet) {
    finished_ = true;
    countdown_ = stride_ = INT64_MAX;
  }
  done_ = options_.initial;
}

Progress::~Progress() {
  if (!finished_ && drawn_width_ > 0) {
    std::fputc('\n', options_.out);
    std::fflush(options_.out);
  }
}

bool Progress::due() {
  const Clock::time_point now = Clock::now();
  // Aim at one clock read per kPollInterval: the calls since the last read took
  // `since`, so stride * kPollInterval / since calls take about kPollInterval.
  const Clock::duration since = now - last_poll_, poll = kPollInterval;
  if (since < poll / 2) {
    stride_ = std::min(stride_ * 2, kMaxStride);
  } else if (since > poll * 2) {
    stride_ = std::max<std::int64_t>(1, stride_ * poll.count() / since.count());
  }
  countdown_ = stride_;
  last_poll_ = now;
  if (finished_ || now - last_draw_ < interval_) return false;
  last_draw_ = now;
  return true;
}

void Progress::draw() {
  if (bar_) width_ = terminal_width(options_.out) - 1;  // a terminal may be resized
  write_line(text(false), !bar_);
}

void Progress::note(std::string_view line) {
  if (options_.quiet) return;
  if (drawn_width_ > 0) {  // clear the bar, print the line, the bar comes back at the next draw
    std::fprintf(options_.out, "\r%*s\r", static_cast<int>(drawn_width_), "");
    drawn_width_ = 0;
  }
  std::fwrite(line.data(), 1, line.size(), options_.out);
  std::fputc('\n', options_.out);
  std::fflush(options_.out);
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  if (bar_) width_ = terminal_width(options_.out) - 1;
  write_line(text(true), true);
}

std::string Progress::text(bool final) {
  const double seconds = std::chrono::duration<double>(Clock::now() - start_).count();
  const double rate = seconds > 0 ? static_cast<double>(done_ - options_.initial) / seconds : 0.0;
  const std::string rate_text = format_rate(rate) + " " + options_.unit + "/s";
  std::string count = format_count(done_);
  if (options_.total > 0) count.append("/").append(format_count(options_.total));
  std::string line;
  if (!options_.label.empty()) line.append(options_.label).append(": ");
  if (final) {
    line.append(count).append(" ").append(options_.unit).append(" in ");
    line.append(format_duration(seconds)).append(", ").append(rate_text);
    if (!detail_.empty()) line.append("; ").append(detail_);
    return line;
  }
  double fraction = 0;
  std::string rest;  // everything after the bar
  if (options_.total > 0) {
    fraction =
        std::clamp(static_cast<double>(done_) / static_cast<double>(options_.total), 0.0, 1.0);
    rest.append(format_number("%3.0f%% ", std::floor(fraction * 100)));
  }
  rest.append(count).append("  ").append(rate_text);
  if (options_.total > 0 && rate > 0 && done_ < options_.total) {
    rest.append("  ETA ").append(
        format_duration(static_cast<double>(options_.total - done_) / rate));
  }
  if (!detail_.empty()) rest.append("  ").append(detail_);
  if (bar_ && options_.total > 0) {
    // The bar takes the room the text leaves on the line, 10 to 30 characters;
    // it only ever shrinks, so it does not jitter as the numbers change.
    const std::size_t used = line.size() + rest.size() + 3;  // and "[" "] "
    bar_width_ = std::min({bar_width_, width_ > used ? width_ - used : 0, kMaxBarWidth});
    if (bar_width_ >= kMinBarWidth) {
      const auto filled = static_cast<std::size_t>(fraction * static_cast<double>(bar_width_));
      line.append("[").append(filled, '#').append(bar_width_ - filled, '-').append("] ");
    }
  }
  return line + rest;
}

void Progress::write_line(const std::string& line, bool end) {
  if (!bar_) {
    std::fprintf(options_.out, "%s\n", line.c_str());
    std::fflush(options_.out);
    return;
  }
  // One screen line: cut to the width (a wrapped line would not be redrawn in
  // place), and spaces over what is left of a longer previous line.
  const std::string shown = line.substr(0, width_);
  const std::size_t pad = drawn_width_ > shown.size() ? drawn_width_ - shown.size() : 0;
  std::fprintf(options_.out, "\r%s%*s%s", shown.c_str(), static_cast<int>(pad), "",
               end ? "\n" : "");
  std::fflush(options_.out);
  drawn_width_ = end ? 0 : shown.size();
}

}  // namespace tabula::cli
