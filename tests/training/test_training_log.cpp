#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <fstream>

#include "sfvo/training/progress_bar.h"
#include "sfvo/training/trainer.h"
#include "tests/support.h"
#include "tests/training/tiny_task.h"

using namespace sfvo::training;

TEST_CASE("every iteration is a parseable JSON line with every loss term", "[training][log]") {
  const std::string dir = sfvo::test::make_temp_dir("log");
  TrainingOptions options;
  options.epochs = 2;
  options.batch_size = 8;
  options.lr = 1e-2;
  options.device = "cpu";
  options.progress = ProgressMode::kNever;
  options.output_dir = dir;
  options.checkpoint_every_steps = 0;
  sfvo::test::TinyModel model;
  sfvo::test::TinyStream stream(4, 8, 3);
  stream.poison_iterations = {2};
  auto task = make_training_task(model, stream);
  REQUIRE(Trainer(options, "{}").fit(*task).status == TrainStatus::kCompleted);

  std::ifstream in(dir + "/train_log.jsonl");
  std::string line;
  int train_lines = 0;
  while (std::getline(in, line)) {
    const auto j = nlohmann::json::parse(line);
    REQUIRE(j["type"] == "train");
    CHECK(j["iteration"] == train_lines);
    CHECK(j["terms"].contains("mse"));
    CHECK(j["terms"].contains("l1_weights"));
    CHECK(j["lr"].get<double>() == Approx(1e-2));
    CHECK(j["samples_per_s"].get<double>() > 0);
    if (train_lines == 2) {
      CHECK(j["skipped"] == true);
      CHECK(j["total"].is_null());  // NaN is written as null
    } else {
      CHECK(j["skipped"] == false);
      CHECK(j["total"].get<double>() == Approx(j["terms"]["mse"].get<double>() + j["terms"]["l1_weights"].get<double>()));
      CHECK(j["grad_norm"].get<double>() > 0);
    }
    ++train_lines;
  }
  CHECK(train_lines == 8);
  const cv::Mat plot = cv::imread(dir + "/loss.png");
  REQUIRE(!plot.empty());
  CHECK(plot.cols == 1200);
  CHECK(plot.rows == 700);
  CHECK(cv::imread(dir + "/config.json").empty());  // written, as text
  std::ifstream config(dir + "/config.json");
  std::string text((std::istreambuf_iterator<char>(config)), std::istreambuf_iterator<char>());
  CHECK(text == "{}\n");
}

TEST_CASE("a resumed log keeps exactly the lines written before the checkpoint", "[training][log]") {
  const std::string path = sfvo::test::make_temp_dir("log") + "/train_log.jsonl";
  {
    TrainingLog log(path, -1);
    for (int i = 0; i < 5; ++i) {
      StepRecord r;
      r.iteration = i;
      r.step = i;
      r.total = 1.0 / (i + 1);
      r.terms = {{"a", r.total}};
      log.write(r);
    }
    CHECK(log.lines() == 5);
  }
  TrainingLog resumed(path, 3);
  CHECK(resumed.records().size() == 3);
  CHECK(resumed.records()[2].total == 1.0 / 3);
  CHECK(resumed.lines() == 3);
  CHECK_THROWS_WITH(TrainingLog(path, 9), Catch::Matchers::Contains("expected at least 9 lines"));
}

TEST_CASE("the loss plot draws many steps with a skipped one", "[training][log][plot]") {
  std::vector<StepRecord> records;
  for (int i = 0; i < 400; ++i) {
    StepRecord r;
    r.iteration = i;
    r.step = i;
    r.total = 2.0 * std::exp(-i / 100.0) + 0.05 * ((i * 7919) % 13) / 13.0 + 0.01;
    r.terms = {{"photometric", 0.7 * r.total}, {"pose", 0.2 * r.total}, {"confidence", 0.1 * r.total}};
    r.skipped = i == 200;
    records.push_back(r);
  }
  const std::string path = sfvo::test::make_temp_dir("plot") + "/loss.png";
  write_loss_plot(path, records, "tiny run");
  const cv::Mat image = cv::imread(path);
  REQUIRE(!image.empty());
  // The curves put colour into the plot area (not just the white background and grey grid).
  cv::Mat hsv;
  cv::cvtColor(image, hsv, cv::COLOR_BGR2HSV);
  std::vector<cv::Mat> channels;
  cv::split(hsv, channels);
  CHECK(cv::countNonZero(channels[1] > 100) > 500);
}

TEST_CASE("durations print as hh:mm:ss", "[training][progress]") {
  CHECK(format_duration(3723.4) == "01:02:03");
  CHECK(format_duration(std::nan("")) == "--:--:--");
}
