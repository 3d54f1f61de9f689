#pragma once

#include <string>

#include "sfvo/model/sfvo_network.h"

namespace sfvo::model {

/// Loads official UniMatch checkpoints (GMStereo-scale1 and GMFlow-scale1 .pth, or our state
/// dicts of the same keys) into the network's stereo and flow models. The network works at 1/8
/// without upsampling, so the checkpoints' `upsampler.*` keys are skipped; every other key must
/// match exactly. With share_unimatch only the flow checkpoint is read (stereo_path may be empty).
/// Throws InputError naming the file and the missing, unexpected or mis-shaped keys.
void load_unimatch_weights(SfvoNetworkImpl& network, const std::string& stereo_path, const std::string& flow_path);

}  // namespace sfvo::model
