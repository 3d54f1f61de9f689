#pragma once

// Hand-assembled pickles for the checkpoint reader's tests and the fuzzer's seed corpus.
#include <cstdint>
#include <string>

namespace sfvo::test {

/// Appends pickle opcodes to a byte string.
struct PickleBuilder {
  std::string bytes = std::string("\x80\x02", 2);

  PickleBuilder& op(char c) { bytes.push_back(c); return *this; }
  PickleBuilder& text(const std::string& s) {
    bytes.push_back('X');
    const uint32_t n = static_cast<uint32_t>(s.size());
    for (int i = 0; i < 4; ++i) bytes.push_back(static_cast<char>((n >> (8 * i)) & 0xff));
    bytes += s;
    return *this;
  }
  PickleBuilder& global(const std::string& module, const std::string& name) {
    bytes += "c" + module + "\n" + name + "\n";
    return *this;
  }
  PickleBuilder& small_int(uint8_t v) { bytes.push_back('K'); bytes.push_back(static_cast<char>(v)); return *this; }
  PickleBuilder& ints(std::initializer_list<uint8_t> values) {
    op('(');
    for (auto v : values) small_int(v);
    return op('t');
  }
  /// _rebuild_tensor_v2(('storage', FloatStorage, key, 'cpu', numel), offset, sizes, strides, False, OrderedDict())
  PickleBuilder& float_tensor(const std::string& key, uint8_t numel, uint8_t offset, std::initializer_list<uint8_t> sizes,
                              std::initializer_list<uint8_t> strides) {
    global("torch._utils", "_rebuild_tensor_v2").op('(');
    op('(').text("storage").global("torch", "FloatStorage").text(key).text("cpu").small_int(numel).op('t').op('Q');
    small_int(offset).ints(sizes).ints(strides).op('\x89');
    global("collections", "OrderedDict").op(')').op('R');
    return op('t').op('R');
  }
  std::string done() { return bytes + "."; }
};

/// {'model': OrderedDict(w = tensor [2, 2] over storage '0' of 4 floats), 'step': 7}.
inline std::string tiny_checkpoint_pickle() {
  PickleBuilder p;
  p.op('}').op('(').text("model").global("collections", "OrderedDict").op(')').op('R').op('(');
  p.text("w").float_tensor("0", 4, 0, {2, 2}, {2, 1});
  p.op('u').text("step").small_int(7).op('u');
  return p.done();
}

}  // namespace sfvo::test
