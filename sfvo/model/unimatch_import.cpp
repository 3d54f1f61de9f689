#include "sfvo/model/unimatch_import.h"

#include "sfvo/checkpoint/load_into.h"
#include "sfvo/checkpoint/state_dict.h"

namespace sfvo::model {
namespace {

void load_one(unimatch::UniMatchImpl& model, const std::string& path) {
  checkpoint::StateDict state = checkpoint::load_state_dict(path);
  checkpoint::StateDict kept;
  kept.format = state.format;
  kept.metadata = state.metadata;
  for (auto& [name, tensor] : state.entries) {
    if (name.rfind("upsampler.", 0) != 0) kept.entries.emplace_back(name, tensor);
  }
  checkpoint::load_into(model, kept, path);
}

}  // namespace

void load_unimatch_weights(SfvoNetworkImpl& network, const std::string& stereo_path, const std::string& flow_path) {
  if (!network.options().share_unimatch) load_one(*network.stereo_model(), stereo_path);
  load_one(*network.flow_model(), flow_path);
}

}  // namespace sfvo::model
