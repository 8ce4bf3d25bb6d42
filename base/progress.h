// The progress line of a long command (trace, maps, render) on stderr.
//
// On a terminal the line is rewritten in place, at most four times a second. Otherwise (a log, a
// batch job) a whole line "<command>: progress: ..." is written every ten seconds, so a log shows
// that the work goes on without being flooded; scripts that check a failure's one-line error skip
// lines with that prefix (kProgressMarker). The final line ends the terminal's line; a log gets
// none (the command's summary follows on stdout).
//
// Thread safety: none; one reporter per command, on one thread.
#pragma once

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

namespace cellar {

// What every progress line written to a log holds after the command's name.
inline constexpr const char* kProgressMarker = ": progress: ";

class ProgressReporter {
 public:
  using Clock = std::chrono::steady_clock;

  // `command` names the lines ("render"); disabled, the reporter writes nothing.
  ProgressReporter(const char* command, bool enabled)
      : command_(command), enabled_(enabled), tty_(enabled && isatty(STDERR_FILENO)),
        last_(Clock::now()) {}

  bool enabled() const { return enabled_; }
  bool tty() const { return tty_; }

  // Whether a line is due now (the final line always is): the caller formats it only then.
  bool Due(bool final_line) const {
    if (!enabled_) return false;
    if (final_line) return tty_;
    const auto interval = tty_ ? std::chrono::milliseconds(250) : std::chrono::milliseconds(10000);
    return Clock::now() - last_ >= interval;
  }

  // Writes `text` (no newline, no command name) as the current line.
  void Show(const std::string& text, bool final_line) {
    if (!enabled_ || (final_line && !tty_)) return;
    last_ = Clock::now();
    if (tty_) {
      std::fprintf(stderr, "\r%s: %s   %s", command_, text.c_str(), final_line ? "\n" : "");
    } else {
      std::fprintf(stderr, "%s%s%s\n", command_, kProgressMarker, text.c_str());
    }
    std::fflush(stderr);
  }

 private:
  const char* command_;
  bool enabled_, tty_;
  Clock::time_point last_;
};

// "~12 s left", "~4 min left", "~1.5 h left"; "" when the estimate is not known (negative).
inline std::string FormatTimeLeft(double seconds) {
  if (!(seconds >= 0)) return "";
  char out[32];
  if (seconds < 100) {
    std::snprintf(out, sizeof(out), "~%.0f s left", seconds);
  } else if (seconds < 6000) {
    std::snprintf(out, sizeof(out), "~%.0f min left", seconds / 60);
  } else {
    std::snprintf(out, sizeof(out), "~%.1f h left", seconds / 3600);
  }
  return out;
}

}  // namespace cellar
