#include "sfvo/model/unimatch/matcher.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "sfvo/checkpoint/load_into.h"
#include "sfvo/checkpoint/state_dict.h"
#include "sfvo/core/error.h"
#include "sfvo/model/unimatch/input_padder.h"

namespace sfvo::unimatch {
namespace {

// The task a checkpoint was trained for, when it says so; empty when unknown.
std::string recorded_task(const checkpoint::StateDict& state, const std::string& path) {
  const auto found = state.metadata.find("task");
  if (found != state.metadata.end()) return found->second;
  // The official releases carry no task; their file names do (gmflow-scale1-..., gmstereo-scale1-...).
  const std::string name = std::filesystem::path(path).filename().string();
  const bool flow = name.find("gmflow") != std::string::npos;
  const bool stereo = name.find("gmstereo") != std::string::npos;
  if (flow != stereo) return flow ? "flow" : "stereo";
  return "";
}

// Redirects file descriptor 2 to /dev/null for its lifetime.
class QuietStderr {
 public:
  QuietStderr() {
    std::fflush(stderr);
    saved_ = ::dup(2);
    const int null = ::open("/dev/null", O_WRONLY);
    if (saved_ >= 0 && null >= 0) ::dup2(null, 2);
    if (null >= 0) ::close(null);
  }
  ~QuietStderr() {
    std::fflush(stderr);
    if (saved_ >= 0) {
      ::dup2(saved_, 2);
      ::close(saved_);
    }
  }
  QuietStderr(const QuietStderr&) = delete;
  QuietStderr& operator=(const QuietStderr&) = delete;

 private:
  int saved_ = -1;
};

}  // namespace

Matcher::Matcher(Task task, const std::string& checkpoint, const torch::Device& device)
    : task_(task), device_(device) {
  const auto state = checkpoint::load_state_dict(checkpoint);
  const std::string recorded = recorded_task(state, checkpoint);
  if (!recorded.empty() && recorded != to_string(task)) {
    throw_input_error(checkpoint, "expected a " + to_string(task) + " checkpoint, got one for task '" + recorded + "'");
  }
  UniMatchOptions options;
  options.task = task;
  model_ = UniMatch(options);
  checkpoint::load_into(*model_, state, checkpoint);
  model_->eval();
  model_->to(device_);
}

MatchResult Matcher::match(const torch::Tensor& image0, const torch::Tensor& image1, bool bidirectional,
                           bool full_resolution) {
  auto check = [](const torch::Tensor& image, const char* name) {
    if (image.dim() != 3 || image.size(2) != 3 || image.scalar_type() != torch::kUInt8) {
      throw InputError(std::string("expected ") + name + " as [H, W, 3] uint8 RGB, got " + c10::str(image.sizes()));
    }
  };
  check(image0, "image0");
  check(image1, "image1");
  if (image0.sizes() != image1.sizes()) {
    throw InputError("expected image0 and image1 of one size, got " + std::to_string(image0.size(1)) + "x" +
                     std::to_string(image0.size(0)) + " and " + std::to_string(image1.size(1)) + "x" +
                     std::to_string(image1.size(0)));
  }
  if (bidirectional && task_ != Task::kFlow) throw InputError("expected --bidir with the flow task only, got stereo");

  torch::NoGradGuard no_grad;
  auto prepare = [&](const torch::Tensor& image) {  // [H, W, 3] uint8 -> [1, 3, H, W] float
    auto x = image.permute({2, 0, 1}).unsqueeze(0).to(device_, torch::kFloat32);
    return task_ == Task::kStereo ? normalize_imagenet(x) : x;  // flow normalises inside the model
  };
  const InputPadder padder(image0.size(0), image0.size(1), model_->options().size_divisor());
  MatchRequest request;
  request.bidirectional = bidirectional;
  request.full_resolution = full_resolution;
  const auto out = model_->forward(padder.pad(prepare(image0)), padder.pad(prepare(image1)), request);

  MatchResult result;
  result.pad_left = padder.left();
  result.pad_top = padder.top();
  const auto& chosen = full_resolution ? out.full_res : out.propagated;  // [B', D, h, w]
  for (int64_t i = 0; i < chosen.size(0); ++i) {
    auto item = chosen[i];
    if (full_resolution) item = padder.unpad(item);
    result.outputs.push_back(item.to(torch::kCPU, torch::kFloat32).contiguous());
  }
  return result;
}

torch::Tensor read_rgb_image(const std::string& path) {
  cv::Mat bgr;
  {
    // libpng/libjpeg print their own diagnostics on stderr for broken files; the InputError
    // below is the one line the user should see.
    QuietStderr quiet;
    try {
      bgr = cv::imread(path, cv::IMREAD_COLOR);
    } catch (const cv::Exception& error) {
      throw_input_error(path, std::string("expected a readable image, got: ") + error.what());
    }
  }
  if (bgr.empty()) throw_input_error(path, "expected a readable image (PNG, JPEG, ...), got a file OpenCV cannot decode");
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return torch::from_blob(rgb.data, {rgb.rows, rgb.cols, 3}, torch::kUInt8).clone();
}

}  // namespace sfvo::unimatch
