#include "tests/pipeline/sequence_fixture.h"

#include <map>
#include <mutex>
#include <tuple>

#include "tests/support.h"

namespace sfvo::test {

const SyntheticKitti& synthetic_kitti(int frames, int width, int height, uint64_t seed) {
  static std::mutex mutex;
  static std::map<std::tuple<int, int, int, uint64_t>, SyntheticKitti> cache;
  std::lock_guard<std::mutex> lock(mutex);
  const auto key = std::make_tuple(frames, width, height, seed);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  dataset::synthetic::SynthOptions options;
  options.layout = "kitti";
  options.frames = frames;
  options.seed = seed;
  options.width = width;
  options.height = height;
  options.gray = false;
  options.threads = 2;
  options.out_dir = make_temp_dir("sfvo_pipeline_kitti");
  SyntheticKitti seq;
  seq.root = options.out_dir;
  seq.result = dataset::synthetic::generate_sequence(options);
  return cache.emplace(key, std::move(seq)).first->second;
}

}  // namespace sfvo::test
