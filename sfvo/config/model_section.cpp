#include "sfvo/config/sections.h"

namespace sfvo::config {
namespace {

void read_unimatch(JsonObject in, unimatch::UniMatchOptions& out) {
  in.read("feature_channels", out.feature_channels);
  in.read("num_transformer_layers", out.num_transformer_layers);
  in.read("ffn_dim_expansion", out.ffn_dim_expansion);
  in.read("num_head", out.num_head);
  in.read("attn_splits", out.attn_splits);
  in.finish();
}

Json write_unimatch(const unimatch::UniMatchOptions& o) {
  Json j;
  j["feature_channels"] = o.feature_channels;
  j["num_transformer_layers"] = o.num_transformer_layers;
  j["ffn_dim_expansion"] = o.ffn_dim_expansion;
  j["num_head"] = o.num_head;
  j["attn_splits"] = o.attn_splits;
  return j;
}

}  // namespace

void read_section(JsonObject& in, model::SfvoNetworkOptions& out) {
  read_unimatch(in.object("stereo"), out.stereo);
  read_unimatch(in.object("flow"), out.flow);
  in.read("share_unimatch", out.share_unimatch);
  JsonObject c = in.object("confidence");
  c.read("d_model", out.confidence.d_model);
  c.read("num_heads", out.confidence.num_heads);
  c.read("encoder_layers", out.confidence.encoder_layers);
  c.read("decoder_layers", out.confidence.decoder_layers);
  c.read("ffn_dim", out.confidence.ffn_dim);
  c.read("depth_prior_scale", out.confidence.depth_prior_scale);
  c.read("depth_prior_clamp", out.confidence.depth_prior_clamp);
  c.finish();
  in.read("min_disparity", out.min_disparity);
}

Json write_section(const model::SfvoNetworkOptions& o) {
  Json j;
  j["stereo"] = write_unimatch(o.stereo);
  j["flow"] = write_unimatch(o.flow);
  j["share_unimatch"] = o.share_unimatch;
  Json c;
  c["d_model"] = o.confidence.d_model;
  c["num_heads"] = o.confidence.num_heads;
  c["encoder_layers"] = o.confidence.encoder_layers;
  c["decoder_layers"] = o.confidence.decoder_layers;
  c["ffn_dim"] = o.confidence.ffn_dim;
  c["depth_prior_scale"] = o.confidence.depth_prior_scale;
  c["depth_prior_clamp"] = o.confidence.depth_prior_clamp;
  j["confidence"] = c;
  j["min_disparity"] = o.min_disparity;
  return j;
}

void read_section(JsonObject& in, model::ObjectiveOptions& out) {
  in.read_choice("supervision", out.supervision,
                 {{"pose", model::Supervision::kPose}, {"self", model::Supervision::kSelf}});
  in.read("photometric_weight", out.photometric_weight);
  in.read("correspondence_supervision_weight", out.correspondence_supervision_weight);
  in.read("correspondence_matching_weight", out.correspondence_matching_weight);
  in.read("flow_gain_weight", out.flow_gain_weight);
  in.read("translation_weight", out.terms.translation_weight);
  in.read("rotation_weight", out.terms.rotation_weight);
  in.read_choice("correspondence_resolution", out.terms.correspondence.resolution,
                 {{"flow", loss::CorrespondenceResolution::kFlow}, {"image", loss::CorrespondenceResolution::kImage}});
  in.read("erode_mask", out.terms.correspondence.erode_mask);
  in.read("reference_margin", out.terms.confidence.reference_margin);
  in.read_choice("reference_form", out.terms.confidence.reference_form,
                 {{"weight", loss::ReferenceForm::kWeight}, {"log_weight", loss::ReferenceForm::kLogWeight}});
  in.read("weight_epsilon", out.terms.confidence.weight_epsilon);
  in.read("cos_clamp", out.terms.confidence.cos_clamp);
}

Json write_section(const model::ObjectiveOptions& o) {
  Json j;
  j["supervision"] = model::to_string(o.supervision);
  j["photometric_weight"] = o.photometric_weight;
  j["correspondence_supervision_weight"] = o.correspondence_supervision_weight;
  j["correspondence_matching_weight"] = o.correspondence_matching_weight;
  j["flow_gain_weight"] = o.flow_gain_weight;
  j["translation_weight"] = o.terms.translation_weight;
  j["rotation_weight"] = o.terms.rotation_weight;
  j["correspondence_resolution"] =
      o.terms.correspondence.resolution == loss::CorrespondenceResolution::kFlow ? "flow" : "image";
  j["erode_mask"] = o.terms.correspondence.erode_mask;
  j["reference_margin"] = o.terms.confidence.reference_margin;
  j["reference_form"] = o.terms.confidence.reference_form == loss::ReferenceForm::kWeight ? "weight" : "log_weight";
  j["weight_epsilon"] = o.terms.confidence.weight_epsilon;
  j["cos_clamp"] = o.terms.confidence.cos_clamp;
  return j;
}

}  // namespace sfvo::config
