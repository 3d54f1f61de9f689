#include "sfvo/loss/sfvo_loss.h"

#include "sfvo/loss/pose_loss.h"

namespace sfvo::loss {

LossTerms sfvo_loss(const SfvoLossInputs& inputs, const SfvoLossOptions& options) {
  LossTerms terms;
  terms.add_all("corr/", correspondence_loss(inputs.correspondence, options.correspondence));
  terms.add("trans", options.translation_weight * translation_loss(inputs.t_pred, inputs.t_gt));
  terms.add("rot", options.rotation_weight * rotation_loss(inputs.R_pred, inputs.R_gt));
  terms.add_all("conf/", confidence_loss(inputs.confidence_forward, inputs.confidence_backward, options.confidence));
  return terms;
}

}  // namespace sfvo::loss
