// The progress display writing into a temporary file, in each style: what it
// draws, how often, and that a hot loop of updates draws (and builds its detail
// text) only a few times. tests/progress_pty_test.cc runs `tabula train` on a
// real pseudo-terminal.
#include "clients/cli/progress.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <regex>
#include <thread>

namespace tabula::cli {
namespace {

using namespace std::chrono_literals;
using Style = ProgressOptions::Style;

// A Progress writing into a temporary file, and what it wrote.
class Capture {
 public:
  Capture() : file_(std::tmpfile()) {}
  ~Capture() { std::fclose(file_); }
  std::FILE* file() const { return file_; }
  std::string text() const {
    std::fflush(file_);
    std::string out;
    std::rewind(file_);
    char buffer[4096];
    for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, file_)) > 0;)
      out.append(buffer, n);
    return out;
  }

 private:
  std::FILE* file_;
};

ProgressOptions options(Style style, std::FILE* out) {
  return {.unit = "episodes", .total = 1000, .label = "train", .out = out, .style = style};
}

std::int64_t count(const std::string& text, char c) {
  return std::count(text.begin(), text.end(), c);
}

TEST(Progress, LinesStyleWritesOnlyTheFinalLineForAShortRun) {
  Capture capture;
  {
    Progress progress(options(Style::kLines, capture.file()));
    for (int i = 1; i <= 1000; ++i) progress.update(i, [] { return std::string("epsilon 0.5"); });
    progress.set_detail("epsilon 0.10, 627 states");
    progress.finish();
    progress.finish();  // once only
  }
  const std::string text = capture.text();
  EXPECT_EQ(count(text, '\n'), 1) << text;
  EXPECT_EQ(count(text, '\r'), 0) << text;
  EXPECT_TRUE(std::regex_match(text, std::regex("train: 1,000/1,000 episodes in [0-9.]+ s, "
                                                "[0-9.]+[kMG]? episodes/s; epsilon 0.10, 627 "
                                                "states\n")))
      << text;
}

TEST(Progress, BarRedrawsOneLineInPlaceAndEndsIt) {
  Capture capture;
  {
    Progress progress(options(Style::kBar, capture.file()));
    progress.update(100);
    std::this_thread::sleep_for(120ms);  // past the 0.1 s redraw interval
    progress.update(250, [] { return std::string("epsilon 0.75"); });
    std::this_thread::sleep_for(120ms);
    progress.update(500, [] { return std::string("epsilon 0.5"); });
    progress.finish();
  }
  const std::string text = capture.text();
  EXPECT_EQ(count(text, '\n'), 1) << text;  // the final line only
  EXPECT_EQ(text.back(), '\n');
  ASSERT_EQ(count(text, '\r'), 3) << text;  // two redraws and the final line
  // Each draw: the bar (its width what the 79 columns leave, 80 assumed when the
  // file is not a terminal), the fraction, the counts, the rate, the ETA, the detail.
  const std::regex draw(
      "\rtrain: \\[(#*)(-*)\\] +([0-9]+)% ([0-9,]+)/1,000  [0-9.]+k? episodes/s  ETA [0-9.]+ s  "
      "epsilon ([0-9.]+)");
  std::vector<std::string> seen;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), draw); it != std::sregex_iterator();
       ++it) {
    const std::smatch& m = *it;
    const std::size_t width = m[1].length() + m[2].length();
    EXPECT_GE(width, 10u) << text;
    EXPECT_LE(width, 30u) << text;
    EXPECT_EQ(static_cast<std::size_t>(m[1].length()), width * std::stoi(m[3]) / 100) << text;
    EXPECT_LE(m[0].length(), 1u + 79) << text;  // \r and the line
    seen.push_back(m[3].str() + " " + m[4].str() + " " + m[5].str());
  }
  EXPECT_EQ(seen, (std::vector<std::string>{"25 250 0.75", "50 500 0.5"})) << text;
  const std::string last = text.substr(text.rfind('\r') + 1);
  EXPECT_EQ(last.rfind("train: 500/1,000 episodes in ", 0), 0u) << last;
  EXPECT_NE(last.find("episodes/s; epsilon 0.5"), std::string::npos) << last;
}

TEST(Progress, AHotLoopBuildsItsDetailOnlyWhenALineIsDrawn) {
  Capture capture;
  int details = 0;
  const auto start = std::chrono::steady_clock::now();
  {
    Progress progress(options(Style::kBar, capture.file()));
    for (std::int64_t i = 0; i < 20'000'000; ++i)
      progress.update(i % 1000, [&] {
        ++details;
        return std::string("x");
      });
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LE(details, static_cast<int>(seconds * 10) + 1);  // at most 10 draws a second
  EXPECT_EQ(count(capture.text(), '\r'), details);
}

TEST(Progress, QuietDrawsNothing) {
  Capture capture;
  {
    ProgressOptions o = options(Style::kBar, capture.file());
    o.quiet = true;
    Progress progress(o);
    progress.update(10);
    std::this_thread::sleep_for(120ms);
    progress.update(20);
    progress.note("a note");
    progress.finish();
  }
  EXPECT_EQ(capture.text(), "");
}

TEST(Progress, NoteClearsTheBarAndAnUnfinishedBarEndsItsLine) {
  Capture capture;
  {
    Progress progress(options(Style::kBar, capture.file()));
    std::this_thread::sleep_for(120ms);
    progress.update(300);
    progress.note("checkpoint written");
    std::this_thread::sleep_for(120ms);
    progress.update(400);
  }  // no finish(): an error would follow, on a line of its own
  const std::string text = capture.text();
  const auto note = text.find("\rcheckpoint written\n");
  ASSERT_NE(note, std::string::npos) << text;
  EXPECT_NE(text.find(" 30% 300/1,000"), std::string::npos) << text;
  EXPECT_GT(text.find(" 40% 400/1,000"), note) << text;
  EXPECT_EQ(text.back(), '\n');
}

TEST(Progress, UnknownTotalShowsCountAndRateOnly) {
  Capture capture;
  {
    ProgressOptions o = options(Style::kBar, capture.file());
    o.total = 0;
    o.unit = "games";
    o.initial = 5;
    Progress progress(o);
    std::this_thread::sleep_for(120ms);
    progress.update(1234567);
  }
  const std::string text = capture.text();
  EXPECT_NE(text.find("\rtrain: 1,234,567  "), std::string::npos) << text;
  EXPECT_NE(text.find(" games/s"), std::string::npos) << text;
  EXPECT_EQ(text.find('['), std::string::npos) << text;
  EXPECT_EQ(text.find("ETA"), std::string::npos) << text;
}

}  // namespace
}  // namespace tabula::cli
