#include "sfvo/config/sections.h"

namespace sfvo::config {
namespace {

std::vector<dataset::SequenceSet> read_sets(JsonObject& in, const std::string& key) {
  std::vector<dataset::SequenceSet> sets;
  for (JsonObject item : in.objects(key)) {
    dataset::SequenceSet s;
    item.read("dataset", s.dataset);
    item.read("root", s.root);
    item.read("sequences", s.sequences);
    item.read("rig", s.rig);
    item.read("synthetic_frames", s.synthetic_frames);
    item.read("synthetic_texture_variants", s.synthetic_texture_variants);
    item.read("synthetic_textures", s.synthetic_textures);
    item.finish();
    sets.push_back(std::move(s));
  }
  return sets;
}

Json write_sets(const std::vector<dataset::SequenceSet>& sets) {
  Json a = Json::array();
  for (const auto& s : sets) {
    Json j;
    j["dataset"] = s.dataset;
    j["root"] = s.root;
    j["sequences"] = s.sequences;
    j["rig"] = s.rig;
    j["synthetic_frames"] = s.synthetic_frames;
    j["synthetic_texture_variants"] = s.synthetic_texture_variants;
    j["synthetic_textures"] = s.synthetic_textures;
    a.push_back(j);
  }
  return a;
}

}  // namespace

void read_section(JsonObject& in, dataset::DataOptions& out) {
  out.train = read_sets(in, "train");
  out.validation = read_sets(in, "validation");
  in.read("validation_max_frames", out.validation_max_frames);
  in.read("prefetch_batches", out.prefetch_batches);
  JsonObject s = in.object("samples");
  auto& o = out.samples;
  s.read("stride", o.stride);
  s.read("width", o.width);
  s.read("height", o.height);
  s.read("factor", o.factor);
  s.read("resize_mode", o.resize_mode);
  s.read("augment", o.augment);
  s.read("brightness", o.brightness);
  s.read("contrast", o.contrast);
  s.read("gamma", o.gamma);
  s.read("augment_per_image", o.augment_per_image);
  s.finish();
}

Json write_section(const dataset::DataOptions& out) {
  Json j;
  j["train"] = write_sets(out.train);
  j["validation"] = write_sets(out.validation);
  j["validation_max_frames"] = out.validation_max_frames;
  j["prefetch_batches"] = out.prefetch_batches;
  const auto& o = out.samples;
  Json s;
  s["stride"] = o.stride;
  s["width"] = o.width;
  s["height"] = o.height;
  s["factor"] = o.factor;
  s["resize_mode"] = o.resize_mode;
  s["augment"] = o.augment;
  s["brightness"] = o.brightness;
  s["contrast"] = o.contrast;
  s["gamma"] = o.gamma;
  s["augment_per_image"] = o.augment_per_image;
  j["samples"] = s;
  return j;
}

}  // namespace sfvo::config
