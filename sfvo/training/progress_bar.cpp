#include "sfvo/training/progress_bar.h"

#include <cmath>
#include <cstdio>

namespace sfvo::training {

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--:--";
  const auto s = static_cast<int64_t>(std::lround(seconds));
  char text[32];
  std::snprintf(text, sizeof(text), "%02lld:%02lld:%02lld", static_cast<long long>(s / 3600),
                static_cast<long long>((s / 60) % 60), static_cast<long long>(s % 60));
  return text;
}

void ProgressBar::update(int64_t epoch, int64_t epochs, int64_t done, int64_t total, double samples_per_s,
                         double eta_s, const std::string& status) {
  if (!enabled_) return;
  const int width = 20;
  const double fraction = total > 0 ? static_cast<double>(done) / static_cast<double>(total) : 0.0;
  const int filled = static_cast<int>(fraction * width);
  std::string bar(static_cast<size_t>(filled), '#');
  bar += std::string(static_cast<size_t>(width - filled), '-');
  std::fprintf(stderr, "\r\033[Kepoch %lld/%lld [%s] %lld/%lld %3d%%  %.1f samples/s  ETA %s  %s",
               static_cast<long long>(epoch + 1), static_cast<long long>(epochs), bar.c_str(),
               static_cast<long long>(done), static_cast<long long>(total), static_cast<int>(fraction * 100),
               samples_per_s, format_duration(eta_s).c_str(), status.c_str());
  std::fflush(stderr);
  drawn_ = true;
}

void ProgressBar::finish() {
  if (enabled_ && drawn_) std::fprintf(stderr, "\n");
  drawn_ = false;
}

}  // namespace sfvo::training
