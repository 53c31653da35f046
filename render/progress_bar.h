// A one-line terminal progress bar with elapsed time and ETA, for long renders and solves.
#ifndef IVORY_RENDER_PROGRESS_BAR_H_
#define IVORY_RENDER_PROGRESS_BAR_H_

#include <chrono>
#include <cstdio>
#include <string>

namespace ivory {

class ProgressBar {
 public:
  // `total` units of work; output goes to stderr.
  ProgressBar(std::string label, long total)
      : label_(std::move(label)), total_(total), start_(std::chrono::steady_clock::now()) {}

  // Redraws the bar for `done` units; `extra` is appended (e.g. "loss 1.2e-3").
  void Update(long done, const std::string& extra = "") {
    const double elapsed = Elapsed();
    const double fraction = total_ > 0 ? static_cast<double>(done) / total_ : 1.0;
    const double eta = fraction > 0 ? elapsed * (1 - fraction) / fraction : 0;
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(fraction * kWidth + 0.5);
    std::string bar(filled, '#');
    bar.resize(kWidth, '.');
    std::fprintf(stderr, "\r%s [%s] %ld/%ld  %.1fs elapsed  ETA %.1fs %s", label_.c_str(),
                 bar.c_str(), done, total_, elapsed, eta, extra.c_str());
    if (done >= total_) std::fputc('\n', stderr);
    std::fflush(stderr);
  }

  double Elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::string label_;
  long total_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace ivory

#endif  // IVORY_RENDER_PROGRESS_BAR_H_
