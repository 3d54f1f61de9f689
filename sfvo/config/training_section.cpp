#include "sfvo/config/sections.h"

namespace sfvo::config {

using namespace sfvo::training;

namespace {

const std::vector<std::pair<std::string, MixedPrecision>> kMixedPrecision = {
    {"off", MixedPrecision::kOff}, {"bf16", MixedPrecision::kBf16}, {"fp16", MixedPrecision::kFp16}};
const std::vector<std::pair<std::string, FreezeGroup>> kFreeze = {
    {"none", FreezeGroup::kNone}, {"backbone", FreezeGroup::kBackbone}, {"head", FreezeGroup::kHead}};
const std::vector<std::pair<std::string, InitFrom>> kInit = {
    {"none", InitFrom::kNone}, {"unimatch", InitFrom::kUnimatch}, {"sfvo", InitFrom::kSfvo}};
const std::vector<std::pair<std::string, SchedulerType>> kScheduler = {
    {"constant", SchedulerType::kConstant}, {"cosine", SchedulerType::kCosine}, {"step", SchedulerType::kStep}};
const std::vector<std::pair<std::string, ProgressMode>> kProgress = {
    {"auto", ProgressMode::kAuto}, {"always", ProgressMode::kAlways}, {"never", ProgressMode::kNever}};

}  // namespace

void read_section(JsonObject& in, TrainingOptions& out) {
  in.read("epochs", out.epochs);
  in.read("batch_size", out.batch_size);
  in.read("lr", out.lr);
  in.read("weight_decay", out.weight_decay);
  in.read("adam_beta1", out.adam_beta1);
  in.read("adam_beta2", out.adam_beta2);
  in.read("adam_eps", out.adam_eps);
  in.read("grad_clip_norm", out.grad_clip_norm);
  in.read_choice("mixed_precision", out.mixed_precision, kMixedPrecision);
  in.read("tf32", out.tf32);
  in.read("seed", out.seed);
  in.read("device", out.device);
  in.read("checkpoint_every_steps", out.checkpoint_every_steps);
  in.read("max_consecutive_nonfinite", out.max_consecutive_nonfinite);
  in.read("log_every_steps", out.log_every_steps);
  in.read_choice("progress", out.progress, kProgress);
  in.read("num_workers", out.num_workers);
  in.read("output_dir", out.output_dir);
  {
    JsonObject init = in.object("init");
    init.read_choice("from", out.init.from, kInit);
    init.read("unimatch_stereo", out.init.unimatch_stereo);
    init.read("unimatch_flow", out.init.unimatch_flow);
    init.read("checkpoint", out.init.checkpoint);
    init.read("prefixes", out.init.prefixes);
    init.finish();
  }
  in.read_choice("freeze", out.freeze, kFreeze);
  in.read("validate_every_epochs", out.validate_every_epochs);
  {
    JsonObject scheduler = in.object("scheduler");
    scheduler.read_choice("type", out.scheduler.type, kScheduler);
    scheduler.read("warmup_steps", out.scheduler.warmup_steps);
    scheduler.read("min_lr", out.scheduler.min_lr);
    scheduler.read("step_size_steps", out.scheduler.step_size_steps);
    scheduler.read("gamma", out.scheduler.gamma);
    scheduler.finish();
  }
}

Json write_section(const TrainingOptions& o) {
  Json j;
  j["epochs"] = o.epochs;
  j["batch_size"] = o.batch_size;
  j["lr"] = o.lr;
  j["weight_decay"] = o.weight_decay;
  j["adam_beta1"] = o.adam_beta1;
  j["adam_beta2"] = o.adam_beta2;
  j["adam_eps"] = o.adam_eps;
  j["grad_clip_norm"] = o.grad_clip_norm;
  j["mixed_precision"] = to_string(o.mixed_precision);
  j["tf32"] = o.tf32;
  j["seed"] = o.seed;
  j["device"] = o.device;
  j["checkpoint_every_steps"] = o.checkpoint_every_steps;
  j["max_consecutive_nonfinite"] = o.max_consecutive_nonfinite;
  j["log_every_steps"] = o.log_every_steps;
  j["progress"] = to_string(o.progress);
  j["num_workers"] = o.num_workers;
  j["output_dir"] = o.output_dir;
  j["init"]["from"] = to_string(o.init.from);
  j["init"]["unimatch_stereo"] = o.init.unimatch_stereo;
  j["init"]["unimatch_flow"] = o.init.unimatch_flow;
  j["init"]["checkpoint"] = o.init.checkpoint;
  j["init"]["prefixes"] = o.init.prefixes;
  j["freeze"] = to_string(o.freeze);
  j["validate_every_epochs"] = o.validate_every_epochs;
  j["scheduler"]["type"] = to_string(o.scheduler.type);
  j["scheduler"]["warmup_steps"] = o.scheduler.warmup_steps;
  j["scheduler"]["min_lr"] = o.scheduler.min_lr;
  j["scheduler"]["step_size_steps"] = o.scheduler.step_size_steps;
  j["scheduler"]["gamma"] = o.scheduler.gamma;
  return j;
}

}  // namespace sfvo::config
