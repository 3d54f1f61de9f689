#include "sfvo/config/sections.h"

namespace sfvo::config {

void read_section(JsonObject& in, PnpOptions& out) {
  in.read("iterations", out.iterations);
  in.read_choice("mode", out.mode, {{"decoupled", PnpMode::kDecoupled}, {"coupled", PnpMode::kCoupled}});
  in.read("min_correspondences", out.min_correspondences);
  in.read("relative_damping", out.relative_damping);
  in.read("rank_tolerance", out.rank_tolerance);
  in.read("condition_tolerance", out.condition_tolerance);
  in.read_choice("wahba", out.wahba,
                 {{"auto", WahbaMethod::kAuto}, {"svd", WahbaMethod::kSvd}, {"quaternion", WahbaMethod::kQuaternion}});
  in.read_choice("implementation", out.implementation,
                 {{"auto", PnpImplementation::kAuto}, {"tensor", PnpImplementation::kTensor},
                  {"fused", PnpImplementation::kFused}});
  in.read("record_history", out.record_history);
}

Json write_section(const PnpOptions& o) {
  Json j;
  j["iterations"] = o.iterations;
  j["mode"] = to_string(o.mode);
  j["min_correspondences"] = o.min_correspondences;
  j["relative_damping"] = o.relative_damping;
  j["rank_tolerance"] = o.rank_tolerance;
  j["condition_tolerance"] = o.condition_tolerance;
  j["wahba"] = to_string(o.wahba);
  j["implementation"] = to_string(o.implementation);
  j["record_history"] = o.record_history;
  return j;
}

}  // namespace sfvo::config
