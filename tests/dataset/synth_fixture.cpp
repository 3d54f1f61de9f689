#include "tests/dataset/synth_fixture.h"

#include "tests/support.h"

#include <filesystem>
#include <map>
#include <mutex>

namespace sfvo::test {
namespace {

// The rendered sequences live until the test process ends, then their folders are removed.
struct Cache {
  std::map<std::string, TinySequence> sequences;
  ~Cache() {
    for (const auto& entry : sequences) {
      std::error_code ec;
      std::filesystem::remove_all(entry.second.root, ec);
    }
  }
};

const TinySequence& cached(const std::string& key, const dataset::synthetic::SynthOptions& options) {
  static std::mutex mutex;
  static Cache cache_holder;
  auto& cache = cache_holder.sequences;
  std::lock_guard<std::mutex> lock(mutex);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  TinySequence seq;
  seq.options = options;
  seq.options.out_dir = make_temp_dir("sfvo_" + key);
  seq.root = seq.options.out_dir;
  seq.result = dataset::synthetic::generate_sequence(seq.options);
  return cache.emplace(key, std::move(seq)).first->second;
}

}  // namespace

const TinySequence& tiny_kitti(bool dynamic) {
  dataset::synthetic::SynthOptions options;
  options.layout = "kitti";
  options.frames = 6;
  options.seed = 7;
  options.width = 160;
  options.height = 96;
  options.dynamic_objects = dynamic ? 3 : 0;
  options.threads = 2;
  return cached(dynamic ? "kitti_dynamic" : "kitti_static", options);
}

const TinySequence& tiny_euroc() {
  dataset::synthetic::SynthOptions options;
  options.layout = "euroc";
  options.frames = 8;
  options.seed = 5;
  options.width = 188;
  options.height = 120;
  options.threads = 2;
  return cached("euroc", options);
}

}  // namespace sfvo::test
