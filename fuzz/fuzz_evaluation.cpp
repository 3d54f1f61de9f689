// libFuzzer target for trajectory evaluation (sfvo_eval): two trajectory files, parsed, associated,
// aligned, and measured by ATE, RPE and the KITTI metric. The first byte picks the two formats and
// the alignment; the rest is the ground truth and the estimate, split at the first "\n---\n".
// Allowed outcomes: success with finite figures, or sfvo::InputError. A NaN or inf figure, a crash
// or another exception is a bug (a degenerate alignment must be refused, not returned).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "fuzz/fuzz_input_file.h"
#include "sfvo/core/error.h"
#include "sfvo/eval/evaluation.h"

namespace {

using sfvo::eval::ErrorStatistics;

void require_finite(const ErrorStatistics& s) {
  for (double v : {s.rmse, s.mean, s.median, s.std, s.min, s.max}) {
    if (!std::isfinite(v)) std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  using sfvo::eval::Alignment;
  using sfvo::eval::TrajectoryFormat;
  constexpr TrajectoryFormat kFormats[3] = {TrajectoryFormat::kKitti, TrajectoryFormat::kTum, TrajectoryFormat::kEuroc};
  const TrajectoryFormat gt_format = kFormats[data[0] % 3], est_format = kFormats[(data[0] / 3) % 3];
  const Alignment alignment = (data[0] / 9) % 3 == 0 ? Alignment::kSe3 : (data[0] / 9) % 3 == 1 ? Alignment::kSim3 : Alignment::kNone;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  const size_t split = text.find("\n---\n");
  if (split == std::string::npos) return 0;
  sfvo::eval::EvaluationOptions options;
  options.alignment = alignment;
  try {
    const auto result = sfvo::eval::evaluate_files(sfvo::fuzz::write_input_file("gt.txt", text.substr(0, split)), gt_format,
                                                   sfvo::fuzz::write_input_file("est.txt", text.substr(split + 5)), est_format, options);
    require_finite(result.ate_m);
    require_finite(result.rpe_translation_m);
    require_finite(result.rpe_rotation_deg);
    if (result.kitti && !(std::isfinite(result.kitti->t_err_percent) && std::isfinite(result.kitti->r_err_deg_per_100m))) {
      std::abort();
    }
  } catch (const sfvo::InputError&) {
  }
  return 0;
}
