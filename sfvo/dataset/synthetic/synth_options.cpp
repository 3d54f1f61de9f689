#include "sfvo/dataset/synthetic/synth_options.h"


#include "sfvo/dataset/synthetic/euroc_writer.h"
#include "sfvo/dataset/synthetic/kitti_writer.h"

#include <stdexcept>

namespace sfvo::dataset::synthetic {

SynthOptions SynthOptions::resolved() const {
  SynthOptions out = *this;
  const bool euroc = layout == "euroc";
  if (out.width == 0) out.width = euroc ? 752 : 640;
  if (out.height == 0) out.height = euroc ? 480 : 192;
  if (out.sequence.empty()) out.sequence = euroc ? "SYNTH_01" : "00";
  return out;
}

void SynthOptions::validate() const {
  std::string problems;
  auto check = [&](bool ok, const std::string& message) {
    if (!ok) problems += (problems.empty() ? "" : "; ") + message;
  };
  check(layout == "kitti" || layout == "euroc", "layout = '" + layout + "' violates one of kitti, euroc");
  check(!out_dir.empty(), "out_dir is empty");
  check(frames >= 2 && frames <= 100000, "frames = " + std::to_string(frames) + " violates 2 <= frames <= 100000");
  check(width >= 16 && width <= 8192, "width = " + std::to_string(width) + " violates 16 <= width <= 8192");
  check(height >= 16 && height <= 8192, "height = " + std::to_string(height) + " violates 16 <= height <= 8192");
  check(dynamic_objects >= 0 && dynamic_objects <= 1000,
        "dynamic_objects = " + std::to_string(dynamic_objects) + " violates 0 <= dynamic_objects <= 1000");
  check(threads >= 0, "threads = " + std::to_string(threads) + " violates >= 0");
  check(texture_variants >= 0 && texture_variants <= 16,
        "texture_variants = " + std::to_string(texture_variants) + " violates 0 <= texture_variants <= 16");
  check(!sequence.empty() && sequence.find('/') == std::string::npos && sequence != "." && sequence != "..",
        "sequence = '" + sequence + "' violates a plain folder name");
  if (!problems.empty()) throw std::invalid_argument("SynthOptions: " + problems);
}

SynthResult generate_sequence(const SynthOptions& options) {
  const SynthOptions resolved = options.resolved();
  resolved.validate();
  return resolved.layout == "euroc" ? write_euroc_sequence(resolved) : write_kitti_sequence(resolved);
}

}  // namespace sfvo::dataset::synthetic
