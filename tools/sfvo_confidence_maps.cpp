// sfvo_confidence_maps: what a trained SFVO checkpoint's confidence head learned, on a sequence
// with dense ground truth (sfvo_synth). Over the first pairs it measures, for the forward maps,
// whether far points get more rotation weight and near points more translation weight (mean
// weight of the farther half of the valid 1/8 pixels over that of the nearer half) and whether
// moving objects get low weight (mean weight on moving pixels over that on static ones; a pixel
// moves where its ground-truth flow departs by more than a pixel from the flow that the
// ground-truth depth and camera motion give). Prints the figures, writes them as JSON and draws
// one frame: the image, the ground-truth depth and the two forward maps with the moving objects
// outlined.
#include <cxxopts.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <torch/torch.h>

#include <cstdio>
#include <vector>

#include "sfvo/core/atomic_file.h"
#include "sfvo/core/cli_main.h"
#include "sfvo/core/error.h"
#include "sfvo/dataset/samples.h"
#include "sfvo/eval/line_chart.h"
#include "sfvo/experiment/checkpoint_on_sequence.h"
#include "sfvo/experiment/sfvo_task.h"

namespace {

namespace F = torch::nn::functional;

// [B, C, H, W] -> [B, C, H/f, W/f] by block averages.
torch::Tensor area_down(const torch::Tensor& x, int64_t factor) {
  return F::avg_pool2d(x.to(torch::kFloat32), F::AvgPool2dFuncOptions(factor).stride(factor));
}

// Where the ground-truth forward flow is not the rigid flow of the ground-truth depth and motion.
// Shapes: depth [1, 1, H, W], flow [1, 2, H, W], intrinsics [1, 4], T [1, 4, 4] -> [1, 1, H, W] bool.
torch::Tensor moving_pixels(const torch::Tensor& depth, const torch::Tensor& flow, const torch::Tensor& intrinsics,
                            const torch::Tensor& T) {
  const int64_t H = depth.size(2), W = depth.size(3);
  const auto k = intrinsics.to(torch::kFloat64)[0];
  const double fx = k[0].item<double>(), fy = k[1].item<double>(), cx = k[2].item<double>(), cy = k[3].item<double>();
  const auto v = torch::arange(H, torch::kFloat64).view({H, 1}).expand({H, W});
  const auto u = torch::arange(W, torch::kFloat64).view({1, W}).expand({H, W});
  const auto Z = depth[0][0].to(torch::kFloat64);
  const auto X = torch::stack({(u - cx) / fx * Z, (v - cy) / fy * Z, Z}, 0).view({3, -1});  // [3, HW]
  const auto T64 = T.to(torch::kFloat64)[0];
  const auto Xn = torch::matmul(T64.narrow(0, 0, 3).narrow(1, 0, 3), X) + T64.narrow(0, 0, 3).narrow(1, 3, 1);
  const auto z = Xn[2].clamp_min(1e-6);
  const auto du = (fx * Xn[0] / z + cx).view({H, W}) - u, dv = (fy * Xn[1] / z + cy).view({H, W}) - v;
  const auto f = flow[0].to(torch::kFloat64);
  const auto departure = ((f[0] - du).square() + (f[1] - dv).square()).sqrt();
  return (departure > 1.0).logical_and(Xn[2].view({H, W}) > 0).view({1, 1, H, W});
}

// A [1, 1, h, w] map as a colour image of `size`, scaled to [lo, hi].
cv::Mat colour_map(const torch::Tensor& map, double lo, double hi, const cv::Size& size) {
  const auto m = ((map[0][0].to(torch::kFloat32) - lo) / (hi - lo)).clamp(0, 1).mul(255).to(torch::kUInt8).contiguous();
  cv::Mat gray(static_cast<int>(m.size(0)), static_cast<int>(m.size(1)), CV_8UC1, m.data_ptr<uint8_t>());
  cv::Mat resized, coloured;
  cv::resize(gray, resized, size, 0, 0, cv::INTER_NEAREST);
  cv::applyColorMap(resized, coloured, cv::COLORMAP_VIRIDIS);
  return coloured;
}

void label(cv::Mat& image, const std::string& text) {
  cv::rectangle(image, {0, 0}, {9 * static_cast<int>(text.size()) + 12, 24}, cv::Scalar(255, 255, 255), cv::FILLED);
  cv::putText(image, text, {6, 17}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
}

void outline(cv::Mat& image, const torch::Tensor& mask) {
  const auto m = mask[0][0].to(torch::kUInt8).mul(255).contiguous();
  cv::Mat small(static_cast<int>(m.size(0)), static_cast<int>(m.size(1)), CV_8UC1, m.data_ptr<uint8_t>());
  cv::Mat big;
  cv::resize(small, big, image.size(), 0, 0, cv::INTER_NEAREST);
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(big, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  cv::drawContours(image, contours, -1, cv::Scalar(0, 0, 255), 2, cv::LINE_AA);
}

struct Ratios {
  double sum_a = 0, sum_b = 0;
  int64_t n_a = 0, n_b = 0;
  void add(const torch::Tensor& weights, const torch::Tensor& in_a, const torch::Tensor& in_b) {
    sum_a += weights.masked_select(in_a).sum().item<double>();
    sum_b += weights.masked_select(in_b).sum().item<double>();
    n_a += in_a.sum().item<int64_t>();
    n_b += in_b.sum().item<int64_t>();
  }
  double mean_a() const { return n_a ? sum_a / n_a : NAN; }
  double mean_b() const { return n_b ? sum_b / n_b : NAN; }
  double ratio() const { return mean_a() / mean_b(); }
};

}  // namespace

int main(int argc, char** argv) {
  cxxopts::Options cli("sfvo_confidence_maps", "What the confidence head weighs: near/far and moving/static");
  cli.add_options()
      ("checkpoint", "SFVO training checkpoint", cxxopts::value<std::string>())
      ("dataset", "a dataset kind with dense ground truth (sfvo_synth: kitti-color)",
       cxxopts::value<std::string>()->default_value("kitti-color"))
      ("root", "dataset root", cxxopts::value<std::string>())
      ("sequence", "sequence name", cxxopts::value<std::string>()->default_value("00"))
      ("pairs", "frame pairs measured", cxxopts::value<size_t>()->default_value("40"))
      ("frame", "the pair drawn", cxxopts::value<size_t>()->default_value("0"))
      ("plot", "PNG of the drawn pair", cxxopts::value<std::string>())
      ("json", "JSON file of the figures", cxxopts::value<std::string>())
      ("h,help", "this help");
  return sfvo::run_main<cxxopts::exceptions::exception>("sfvo_confidence_maps", [&]() -> int {
    const auto args = cli.parse(argc, argv);
    if (args.count("help")) {
      std::printf("%s\n", cli.help().c_str());
      return 0;
    }
    if (!args.count("checkpoint") || !args.count("root")) {
      throw sfvo::InputError("usage: expected --checkpoint CKPT --root DIR (see --help)");
    }
    const auto opened = sfvo::experiment::open_checkpoint_on_sequence(
        args["checkpoint"].as<std::string>(), args["dataset"].as<std::string>(), args["root"].as<std::string>(),
        args["sequence"].as<std::string>(), /*dense_ground_truth=*/true);
    auto network = opened.network;
    const auto& sequence = opened.sequence;
    const auto& pairs = *opened.pairs;
    const int64_t height = opened.height, width = opened.width;
    const size_t count = std::min(args["pairs"].as<size_t>(), pairs.size());
    const size_t drawn = args["frame"].as<size_t>();
    if (count == 0 || drawn >= pairs.size()) {
      throw sfvo::InputError(sequence->name() + ": expected --pairs >= 1 and --frame below " + std::to_string(pairs.size()));
    }
    const int64_t factor = network->options().flow.upsample_factor;

    torch::NoGradGuard no_grad;
    Ratios rotation_far_near, translation_near_far, rotation_moving, translation_moving;
    size_t with_motion = 0;
    double moving_share = 0.0;  // of the full-resolution pixels, mean over the pairs
    for (size_t k = 0; k < std::max(count, drawn + 1); ++k) {
      if (k >= count && k != drawn) continue;
      const auto batch = sfvo::dataset::collate({pairs.get(k, 0)});
      if (!batch.depth.defined() || !batch.flow_fw.defined()) {
        throw sfvo::InputError(sequence->name() + ": expected dense ground truth (depth and forward flow) for pair " +
                               std::to_string(k));
      }
      auto inputs = sfvo::experiment::network_inputs(batch);
      inputs.solve = false;
      const auto out = network->forward(inputs);
      const auto& c = out.confidence;
      const bool decoupled = c.translation_forward.defined();
      // 1/8 fields: depth where the whole block has depth; moving where most of the block moves.
      const auto depth_valid = area_down(batch.depth_valid, factor) > 0.999;
      const auto depth = area_down(batch.depth * batch.depth_valid, factor);
      const auto moving_full = moving_pixels(batch.depth, batch.flow_fw, batch.intrinsics, batch.T_next_cur)
                                   .logical_and(batch.depth_valid.to(torch::kBool))
                                   .logical_and(batch.flow_fw_valid.to(torch::kBool));
      const auto moving = area_down(moving_full, factor) > 0.5;
      const auto valid = out.correspondences.forward.valid.view_as(depth_valid).to(torch::kBool).logical_and(depth_valid);
      if (k < count) {
        const auto median = depth.masked_select(valid).median();
        const auto far = valid.logical_and(depth > median), near = valid.logical_and(depth <= median);
        const auto statics = valid.logical_and(moving.logical_not()), movers = valid.logical_and(moving);
        rotation_far_near.add(c.rotation_forward, far.logical_and(statics), near.logical_and(statics));
        rotation_moving.add(c.rotation_forward, movers, statics);
        if (decoupled) {
          translation_near_far.add(c.translation_forward, near.logical_and(statics), far.logical_and(statics));
          translation_moving.add(c.translation_forward, movers, statics);
        }
        with_motion += movers.any().item<bool>() ? 1 : 0;
        moving_share += moving_full.to(torch::kFloat64).mean().item<double>() / static_cast<double>(count);
      }
      if (k == drawn && args.count("plot")) {
        const cv::Size panel(static_cast<int>(width * 2), static_cast<int>(height * 2));
        const auto rgb = batch.left[0].permute({1, 2, 0}).clamp(0, 255).to(torch::kUInt8).contiguous();
        cv::Mat image(static_cast<int>(rgb.size(0)), static_cast<int>(rgb.size(1)), CV_8UC3, rgb.data_ptr<uint8_t>());
        cv::Mat left;
        cv::cvtColor(image, left, cv::COLOR_RGB2BGR);
        cv::resize(left, left, panel, 0, 0, cv::INTER_AREA);
        outline(left, moving);
        label(left, "left image t (red: moving objects)");
        const auto log_depth = torch::where(depth_valid, depth.clamp_min(1e-3).log(), torch::zeros_like(depth));
        const double lo = log_depth.masked_select(depth_valid).min().item<double>();
        const double hi = log_depth.masked_select(depth_valid).max().item<double>();
        cv::Mat depth_panel = colour_map(log_depth, lo, hi, panel);
        label(depth_panel, "ground-truth depth at 1/8 (log; bright = far)");
        cv::Mat rotation_panel = colour_map(c.rotation_forward, 0, 1, panel);
        outline(rotation_panel, moving);
        label(rotation_panel, "rotation weight, forward (0..1)");
        std::vector<cv::Mat> column = {left, depth_panel, rotation_panel};
        if (decoupled) {
          cv::Mat translation_panel = colour_map(c.translation_forward, 0, 1, panel);
          outline(translation_panel, moving);
          label(translation_panel, "translation weight, forward (0..1)");
          column.push_back(translation_panel);
        }
        cv::Mat stacked;
        cv::vconcat(column, stacked);
        sfvo::eval::write_png(args["plot"].as<std::string>(), {stacked});
      }
    }
    nlohmann::json figures = {
        {"sequence", sequence->name()},
        {"pairs", count},
        {"pairs_with_moving_pixels", with_motion},
        {"moving_pixel_share", moving_share},
        {"rotation_weight_far", rotation_far_near.mean_a()},
        {"rotation_weight_near", rotation_far_near.mean_b()},
        {"rotation_far_over_near", rotation_far_near.ratio()},
        {"rotation_moving_over_static", rotation_moving.ratio()},
    };
    std::printf("sfvo_confidence_maps: %s, %zu pairs (%zu with moving objects at 1/8; %.2f %% of pixels move)\n",
                sequence->name().c_str(), count, with_motion, 100.0 * moving_share);
    std::printf("  rotation weight     far %.4f  near %.4f  far/near %.3f   moving/static %.3f\n",
                rotation_far_near.mean_a(), rotation_far_near.mean_b(), rotation_far_near.ratio(), rotation_moving.ratio());
    if (translation_near_far.n_a + translation_near_far.n_b > 0) {
      figures["translation_weight_near"] = translation_near_far.mean_a();
      figures["translation_weight_far"] = translation_near_far.mean_b();
      figures["translation_near_over_far"] = translation_near_far.ratio();
      figures["translation_moving_over_static"] = translation_moving.ratio();
      std::printf("  translation weight  near %.4f  far %.4f  near/far %.3f   moving/static %.3f\n",
                  translation_near_far.mean_a(), translation_near_far.mean_b(), translation_near_far.ratio(),
                  translation_moving.ratio());
    }
    if (args.count("json")) {
      sfvo::write_file_atomically(args["json"].as<std::string>(), [&](std::ostream& out) { out << figures.dump(2) << "\n"; });
    }
    return 0;
  });
}
