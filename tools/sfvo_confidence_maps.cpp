// sfvo_confidence_maps: what a trained SFVO checkpoint's confidence head learned, on a sequence
// with dense ground truth (sfvo_synth). Over the first pairs it measures, for the forward maps,
// whether far points get more rotation weight and near points more translation weight (mean
// weight of the farther half of the valid 1/8 pixels over that of the nearer half) and whether
// moving objects get low weight (mean weight on moving pixels over that on static ones; a pixel
// moves where its ground-truth flow departs by more than a pixel from the flow that the
// ground-truth depth and camera motion give). Prints the figures, writes them as JSON and draws
// one frame: the image, the ground-truth depth and the two forward maps with the moving objects
// outlined. For the translation weights it also gives the residual L_conf^t weighs, |t_i - t_gt|
// under the network's own depth and flow (moving against static cells, and weighted against a
// plain mean), the weights' effective share of the cells and their share on moving ones. The
// study itself is sfvo::experiment::study_confidence.
#include <cxxopts.hpp>

#include <cstdio>

#include "sfvo/core/atomic_file.h"
#include "sfvo/core/cli_main.h"
#include "sfvo/core/error.h"
#include "sfvo/eval/line_chart.h"
#include "sfvo/experiment/confidence_study.h"
#include "tools/checkpoint_on_sequence_cli.h"

int main(int argc, char** argv) {
  cxxopts::Options cli("sfvo_confidence_maps", "What the confidence head weighs: near/far and moving/static");
  sfvo::tools::add_checkpoint_on_sequence_options(cli, "a dataset kind with dense ground truth (sfvo_synth: kitti-color)");
  cli.add_options()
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
    const auto opened = sfvo::tools::open_checkpoint_on_sequence(args, /*dense_ground_truth=*/true);
    const size_t drawn = args["frame"].as<size_t>();
    cv::Mat drawing;
    const auto study = sfvo::experiment::study_confidence(opened.network, *opened.pairs, args["pairs"].as<size_t>(),
                                                          opened.sequence->name(), drawn,
                                                          args.count("plot") ? &drawing : nullptr);
    if (args.count("plot")) sfvo::eval::write_png(args["plot"].as<std::string>(), {drawing});
    std::printf("sfvo_confidence_maps: %s, %zu pairs (%zu with moving objects at 1/8; %.2f %% of pixels move)\n",
                study.sequence.c_str(), study.pairs, study.pairs_with_moving_pixels, 100.0 * study.moving_pixel_share);
    const auto& r = study.rotation_far_near;
    std::printf("  rotation weight     far %.4f  near %.4f  far/near %.3f   moving/static %.3f\n", r.mean_a(), r.mean_b(),
                r.ratio(), study.rotation_moving_static.ratio());
    if (study.decoupled) {
      const auto& t = study.translation_near_far;
      std::printf("  translation weight  near %.4f  far %.4f  near/far %.3f   moving/static %.3f\n", t.mean_a(), t.mean_b(),
                  t.ratio(), study.translation_moving_static.ratio());
      const auto& r = study.translation_residuals;
      std::printf("  translation residual |t_i - t_gt|  moving %.4f m  static %.4f m   weighted %.4f m  uniform %.4f m\n",
                  r.moving_static.mean_a(), r.moving_static.mean_b(), r.weighted(), r.uniform());
      std::printf("  translation residual, static cells  near %.4f m  far %.4f m\n", r.static_near_far.mean_a(),
                  r.static_near_far.mean_b());
      std::printf("  translation weight  effective share %.4f   share on moving cells %.4f\n", r.effective_share(),
                  r.moving_share());
    }
    if (args.count("json")) {
      sfvo::write_file_atomically(args["json"].as<std::string>(),
                                  [&](std::ostream& out) { out << study.to_json().dump(2) << "\n"; });
    }
    return 0;
  });
}
