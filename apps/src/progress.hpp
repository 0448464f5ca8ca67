#pragma once
// Progress on stderr for work that takes more than a second: nothing for
// quick jobs, then "what NN %" at most four times a second (rewritten in
// place on a terminal, one line per 10 % otherwise).
#include <chrono>
#include <cstdio>
#include <ostream>
#include <string>

#include <unistd.h>

namespace dtof::tool {

class progress_meter {
  public:
    progress_meter(std::ostream& err, std::string what)
        : err_(err), what_(std::move(what)), start_(clock::now()), terminal_(::isatty(2) != 0) {}
    progress_meter(const progress_meter&) = delete;
    progress_meter& operator=(const progress_meter&) = delete;
    ~progress_meter() { finish(); }

    void operator()(double fraction) {
        const auto now = clock::now();
        if (now - start_ < std::chrono::seconds(1) && fraction < 1.0) return;
        if (fraction >= 1.0 && !shown_) return; // finished before it was worth showing
        const int percent = static_cast<int>(fraction * 100.0);
        if (percent == last_percent_) return;
        if (terminal_) {
            if (now - last_ < std::chrono::milliseconds(250) && fraction < 1.0) return;
            err_ << '\r' << what_ << ' ' << percent << " %" << std::flush;
        } else {
            if (percent / 10 == last_decile_ && fraction < 1.0) return;
            last_decile_ = percent / 10;
            err_ << what_ << ' ' << percent << " %\n" << std::flush;
        }
        shown_ = true;
        last_ = now;
        last_percent_ = percent;
    }
    void finish() {
        if (shown_ && terminal_) err_ << '\n' << std::flush;
        shown_ = false;
    }

  private:
    using clock = std::chrono::steady_clock;
    std::ostream& err_;
    std::string what_;
    clock::time_point start_, last_{};
    bool terminal_;
    bool shown_ = false;
    int last_decile_ = -1;
    int last_percent_ = -1;
};

} // namespace dtof::tool
