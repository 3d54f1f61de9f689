#include "sfvo/checkpoint/pickle.h"

#include <cstring>
#include <limits>
#include <unordered_map>

#include "sfvo/core/error.h"

namespace sfvo::checkpoint {

const char* kind_name(PickleValue::Kind kind) {
  switch (kind) {
    case PickleValue::Kind::kNone: return "None";
    case PickleValue::Kind::kBool: return "bool";
    case PickleValue::Kind::kInt: return "int";
    case PickleValue::Kind::kFloat: return "float";
    case PickleValue::Kind::kString: return "str";
    case PickleValue::Kind::kBytes: return "bytes";
    case PickleValue::Kind::kTuple: return "tuple";
    case PickleValue::Kind::kList: return "list";
    case PickleValue::Kind::kDict: return "dict";
    case PickleValue::Kind::kGlobal: return "global";
    case PickleValue::Kind::kStorage: return "storage";
    case PickleValue::Kind::kTensor: return "tensor";
  }
  return "?";
}

const PickleValue* PickleDocument::find(const PickleValue& dict, const std::string& key) const {
  if (dict.kind != PickleValue::Kind::kDict) return nullptr;
  for (size_t i = 0; i + 1 < dict.items.size(); i += 2) {
    const auto& k = values[dict.items[i]];
    if (k.kind == PickleValue::Kind::kString && k.text == key) return &values[dict.items[i + 1]];
  }
  return nullptr;
}

namespace {

using Kind = PickleValue::Kind;

struct StorageClass {
  const char* name;
  torch::ScalarType dtype;
};
constexpr StorageClass kStorageClasses[] = {
    {"torch.FloatStorage", torch::kFloat32}, {"torch.DoubleStorage", torch::kFloat64},
    {"torch.HalfStorage", torch::kFloat16},  {"torch.BFloat16Storage", torch::kBFloat16},
    {"torch.LongStorage", torch::kInt64},    {"torch.IntStorage", torch::kInt32},
    {"torch.ShortStorage", torch::kInt16},   {"torch.CharStorage", torch::kInt8},
    {"torch.ByteStorage", torch::kUInt8},    {"torch.BoolStorage", torch::kBool},
};
constexpr const char* kOrderedDict = "collections.OrderedDict";
constexpr const char* kRebuildTensor = "torch._utils._rebuild_tensor_v2";
constexpr const char* kRebuildParameter = "torch._utils._rebuild_parameter";

const StorageClass* storage_class(const std::string& name) {
  for (const auto& entry : kStorageClasses)
    if (name == entry.name) return &entry;
  return nullptr;
}

bool is_allowed_global(const std::string& name) {
  return name == kOrderedDict || name == kRebuildTensor || name == kRebuildParameter || storage_class(name) != nullptr;
}

class Machine {
 public:
  Machine(const uint8_t* bytes, size_t size, const std::string& source, const PickleLimits& limits)
      : data_(bytes), size_(size), source_(source), limits_(limits) {}

  PickleDocument run() {
    while (true) {
      const size_t at = pos_;
      const uint8_t op = read_u8();
      if (op == '.') break;  // STOP
      step(op, at);
    }
    if (stack_.size() != 1) fail("one value on the stack at STOP, got " + std::to_string(stack_.size()));
    doc_.root = stack_.back();
    return std::move(doc_);
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw_input_error(source_, "pickle at byte " + std::to_string(pos_) + ": expected " + what);
  }

  void need(size_t n) const {
    if (n > size_ - pos_) fail(std::to_string(n) + " more bytes, got " + std::to_string(size_ - pos_) + " (truncated)");
  }
  uint8_t read_u8() {
    need(1);
    return data_[pos_++];
  }
  uint64_t read_le(size_t n) {
    need(n);
    uint64_t v = 0;
    for (size_t i = 0; i < n; ++i) v |= uint64_t{data_[pos_ + i]} << (8 * i);
    pos_ += n;
    return v;
  }
  std::string read_bytes(uint64_t n) {
    if (n > limits_.max_string_bytes) fail("a string under " + std::to_string(limits_.max_string_bytes) + " bytes, got " + std::to_string(n));
    need(static_cast<size_t>(n));
    std::string s(reinterpret_cast<const char*>(data_ + pos_), static_cast<size_t>(n));
    pos_ += static_cast<size_t>(n);
    return s;
  }
  std::string read_line() {
    std::string s;
    while (true) {
      const uint8_t c = read_u8();
      if (c == '\n') return s;
      if (s.size() >= 256) fail("a global name under 256 bytes");
      s.push_back(static_cast<char>(c));
    }
  }

  size_t add(PickleValue value) {
    if (doc_.values.size() >= limits_.max_values) fail("fewer than " + std::to_string(limits_.max_values) + " values");
    doc_.values.push_back(std::move(value));
    return doc_.values.size() - 1;
  }
  void push(size_t index) {
    if (stack_.size() >= limits_.max_stack_depth) fail("a stack shallower than " + std::to_string(limits_.max_stack_depth));
    stack_.push_back(index);
  }
  size_t push_new(PickleValue value) {
    const size_t index = add(std::move(value));
    push(index);
    return index;
  }
  size_t pop() {
    if (stack_.size() <= stack_floor()) fail("a value on the stack, got an empty stack");
    const size_t v = stack_.back();
    stack_.pop_back();
    return v;
  }
  size_t top() const {
    if (stack_.size() <= stack_floor()) fail("a value on the stack, got an empty stack");
    return stack_.back();
  }
  size_t stack_floor() const { return marks_.empty() ? 0 : marks_.back(); }
  // Values above the last MARK, which is removed.
  std::vector<size_t> pop_mark() {
    if (marks_.empty()) fail("a MARK on the stack");
    const size_t mark = marks_.back();
    marks_.pop_back();
    std::vector<size_t> items(stack_.begin() + static_cast<std::ptrdiff_t>(mark), stack_.end());
    stack_.resize(mark);
    return items;
  }
  PickleValue& value(size_t index) { return doc_.values[index]; }

  void push_int(int64_t v) {
    PickleValue value;
    value.kind = Kind::kInt;
    value.integer = v;
    push_new(std::move(value));
  }
  void push_long(uint64_t n) {
    if (n > 8) fail("an integer of at most 8 bytes, got " + std::to_string(n));
    need(static_cast<size_t>(n));
    uint64_t v = 0;
    for (size_t i = 0; i < n; ++i) v |= uint64_t{data_[pos_ + i]} << (8 * i);
    if (n > 0 && n < 8 && (data_[pos_ + n - 1] & 0x80)) v |= ~uint64_t{0} << (8 * n);  // sign-extend
    pos_ += static_cast<size_t>(n);
    push_int(static_cast<int64_t>(v));
  }
  void push_text(std::string s, Kind kind) {
    PickleValue value;
    value.kind = kind;
    value.text = std::move(s);
    push_new(std::move(value));
  }
  void push_container(Kind kind, std::vector<size_t> items) {
    PickleValue value;
    value.kind = kind;
    value.items = std::move(items);
    push_new(std::move(value));
  }
  void push_global(const std::string& module, const std::string& name) {
    const std::string full = module + "." + name;
    if (!is_allowed_global(full)) {
      throw_input_error(source_, "pickle at byte " + std::to_string(pos_) + ": global '" + full +
                                     "' is not allowed in a checkpoint (allowed: collections.OrderedDict, "
                                     "torch._utils._rebuild_tensor_v2, torch._utils._rebuild_parameter, torch.*Storage)");
    }
    push_text(full, Kind::kGlobal);
  }
  void memo_put(uint64_t key) {
    const size_t v = top();
    if (memo_.size() >= limits_.max_values && !memo_.count(key)) fail("a smaller memo");
    memo_[key] = v;
  }
  void memo_get(uint64_t key) {
    const auto found = memo_.find(key);
    if (found == memo_.end()) fail("memo key " + std::to_string(key) + " to have been stored");
    push(found->second);
  }

  const PickleValue& expect(size_t index, Kind kind, const char* what) {
    const auto& v = doc_.values[index];
    if (v.kind != kind) fail(std::string(what) + " to be a " + kind_name(kind) + ", got a " + kind_name(v.kind));
    return v;
  }
  std::vector<int64_t> int_tuple(size_t index, const char* what) {
    const auto& tuple = expect(index, Kind::kTuple, what);
    if (static_cast<int64_t>(tuple.items.size()) > limits_.max_tensor_dims) {
      fail(std::string(what) + " of at most " + std::to_string(limits_.max_tensor_dims) + " dims, got " +
           std::to_string(tuple.items.size()));
    }
    std::vector<int64_t> out;
    for (size_t item : tuple.items) {
      const auto& v = expect(item, Kind::kInt, what);
      if (v.integer < 0) fail(std::string(what) + " entries >= 0, got " + std::to_string(v.integer));
      out.push_back(v.integer);
    }
    return out;
  }

  // ('storage', <storage class>, key, location, numel) -> a kStorage value.
  void persistent_load(size_t pid) {
    const auto& tuple = expect(pid, Kind::kTuple, "the persistent id");
    if (tuple.items.size() != 5) fail("a 5-tuple persistent id ('storage', class, key, location, numel), got " + std::to_string(tuple.items.size()) + " items");
    const std::vector<size_t> items = tuple.items;
    const auto& tag = expect(items[0], Kind::kString, "the persistent id tag");
    if (tag.text != "storage") fail("persistent id tag 'storage', got '" + tag.text + "'");
    const auto& cls = expect(items[1], Kind::kGlobal, "the storage class");
    const auto* storage = storage_class(cls.text);
    if (!storage) fail("a typed storage class, got '" + cls.text + "'");
    const std::string key = expect(items[2], Kind::kString, "the storage key").text;
    if (key.empty() || key.size() > 64 || key.find_first_not_of("0123456789abcdefghijklmnopqrstuvwxyz_") != std::string::npos) {
      fail("a storage key of digits/letters, got '" + key.substr(0, 64) + "'");
    }
    expect(items[3], Kind::kString, "the storage location");
    const int64_t numel = expect(items[4], Kind::kInt, "the storage size").integer;
    if (numel < 0) fail("a storage size >= 0, got " + std::to_string(numel));
    PickleValue value;
    value.kind = Kind::kStorage;
    value.text = key;
    value.dtype = storage->dtype;
    value.storage_numel = numel;
    push_new(std::move(value));
  }

  void reduce(size_t callable, size_t args_index) {
    const std::string name = expect(callable, Kind::kGlobal, "the REDUCE callable").text;
    const std::vector<size_t> args = expect(args_index, Kind::kTuple, "the REDUCE arguments").items;
    if (name == kOrderedDict) {
      if (!args.empty()) fail("OrderedDict() without arguments, got " + std::to_string(args.size()));
      push_container(Kind::kDict, {});
    } else if (name == kRebuildTensor) {
      if (args.size() != 6 && args.size() != 7) fail("6 or 7 arguments to _rebuild_tensor_v2, got " + std::to_string(args.size()));
      const auto& storage = expect(args[0], Kind::kStorage, "the tensor storage");
      const int64_t offset = expect(args[1], Kind::kInt, "the storage offset").integer;
      if (offset < 0) fail("a storage offset >= 0, got " + std::to_string(offset));
      PickleValue tensor;
      tensor.kind = Kind::kTensor;
      tensor.storage = args[0];
      tensor.dtype = storage.dtype;
      tensor.storage_offset = offset;
      tensor.sizes = int_tuple(args[2], "the tensor size");
      tensor.strides = int_tuple(args[3], "the tensor stride");
      if (tensor.sizes.size() != tensor.strides.size()) {
        fail("as many strides as sizes, got " + std::to_string(tensor.strides.size()) + " and " + std::to_string(tensor.sizes.size()));
      }
      check_extent(tensor, storage.storage_numel);
      push_new(std::move(tensor));
    } else if (name == kRebuildParameter) {
      if (args.size() != 3) fail("3 arguments to _rebuild_parameter, got " + std::to_string(args.size()));
      expect(args[0], Kind::kTensor, "the parameter data");
      push(args[0]);
    } else {
      fail("a callable global (OrderedDict, _rebuild_tensor_v2, _rebuild_parameter), got '" + name + "'");
    }
  }

  // The view [offset, offset + sum((size - 1) * stride)] must lie inside the storage.
  void check_extent(const PickleValue& tensor, int64_t storage_numel) {
    constexpr int64_t kMax = int64_t{1} << 62;
    int64_t numel = 1, last = tensor.storage_offset;
    for (size_t d = 0; d < tensor.sizes.size(); ++d) {
      const int64_t size = tensor.sizes[d], stride = tensor.strides[d];
      if (size == 0) return;  // an empty tensor touches no storage
      if (size > kMax / numel) fail("a tensor of fewer than 2^62 elements");
      numel *= size;
      if (stride != 0 && size - 1 > (kMax - last) / stride) fail("a tensor extent under 2^62 elements");
      last += (size - 1) * stride;
    }
    if (last >= storage_numel) {
      fail("the tensor view (offset " + std::to_string(tensor.storage_offset) + ", last element " +
           std::to_string(last) + ") inside its storage of " + std::to_string(storage_numel) + " elements");
    }
  }

  void step(uint8_t op, size_t at) {
    switch (op) {
      case 0x80: {  // PROTO
        const uint8_t proto = read_u8();
        if (proto < 2 || proto > 5) fail("pickle protocol 2 to 5, got " + std::to_string(proto));
        return;
      }
      case 0x95: read_le(8); return;  // FRAME: a hint only
      case '(': marks_.push_back(stack_.size()); return;
      case '}': push_container(Kind::kDict, {}); return;
      case ']': push_container(Kind::kList, {}); return;
      case ')': push_container(Kind::kTuple, {}); return;
      case 't': push_container(Kind::kTuple, pop_mark()); return;
      case 'l': push_container(Kind::kList, pop_mark()); return;
      case 'd': {
        auto items = pop_mark();
        if (items.size() % 2) fail("key/value pairs in DICT");
        push_container(Kind::kDict, std::move(items));
        return;
      }
      case 0x85: case 0x86: case 0x87: {  // TUPLE1..3
        const size_t n = op - 0x84u;
        std::vector<size_t> items(n);
        for (size_t i = n; i-- > 0;) items[i] = pop();
        push_container(Kind::kTuple, std::move(items));
        return;
      }
      case 'a': {  // APPEND
        const size_t item = pop();
        append(top(), {item});
        return;
      }
      case 'e': {  // APPENDS
        auto items = pop_mark();
        append(top(), items);
        return;
      }
      case 's': {  // SETITEM
        const size_t v = pop(), k = pop();
        set_items(top(), {k, v});
        return;
      }
      case 'u': {  // SETITEMS
        auto items = pop_mark();
        if (items.size() % 2) fail("key/value pairs in SETITEMS");
        set_items(top(), items);
        return;
      }
      case 'J': push_int(static_cast<int32_t>(static_cast<uint32_t>(read_le(4)))); return;
      case 'K': push_int(static_cast<int64_t>(read_le(1))); return;
      case 'M': push_int(static_cast<int64_t>(read_le(2))); return;
      case 0x8a: push_long(read_le(1)); return;
      case 0x8b: push_long(read_le(4)); return;
      case 'G': {  // BINFLOAT, big-endian
        need(8);
        uint64_t bits = 0;
        for (size_t i = 0; i < 8; ++i) bits = (bits << 8) | data_[pos_ + i];
        pos_ += 8;
        PickleValue value;
        value.kind = Kind::kFloat;
        std::memcpy(&value.real, &bits, 8);
        push_new(std::move(value));
        return;
      }
      case 'N': push_new(PickleValue{}); return;
      case 0x88: case 0x89: {
        PickleValue value;
        value.kind = Kind::kBool;
        value.boolean = op == 0x88;
        push_new(std::move(value));
        return;
      }
      case 'X': push_text(read_bytes(read_le(4)), Kind::kString); return;
      case 0x8c: push_text(read_bytes(read_le(1)), Kind::kString); return;
      case 0x8d: push_text(read_bytes(read_le(8)), Kind::kString); return;
      case 'T': push_text(read_bytes(read_le(4)), Kind::kString); return;  // py2 str
      case 'U': push_text(read_bytes(read_le(1)), Kind::kString); return;
      case 'B': push_text(read_bytes(read_le(4)), Kind::kBytes); return;
      case 'C': push_text(read_bytes(read_le(1)), Kind::kBytes); return;
      case 0x8e: push_text(read_bytes(read_le(8)), Kind::kBytes); return;
      case 'c': {  // GLOBAL
        const std::string module = read_line();
        const std::string name = read_line();
        push_global(module, name);
        return;
      }
      case 0x93: {  // STACK_GLOBAL
        const size_t name = pop(), module = pop();
        const std::string n = expect(name, Kind::kString, "the global name").text;
        const std::string m = expect(module, Kind::kString, "the global module").text;
        push_global(m, n);
        return;
      }
      case 'R': {  // REDUCE
        const size_t args = pop(), callable = pop();
        reduce(callable, args);
        return;
      }
      case 'b': {  // BUILD: the state of an OrderedDict (its _metadata) is not needed
        pop();
        const auto& target = doc_.values[top()];
        if (target.kind != Kind::kDict) fail(std::string("BUILD on a dict, got a ") + kind_name(target.kind));
        return;
      }
      case 'Q': persistent_load(pop()); return;
      case 'q': memo_put(read_le(1)); return;
      case 'r': memo_put(read_le(4)); return;
      case 0x94: memo_put(memo_.size()); return;  // MEMOIZE
      case 'h': memo_get(read_le(1)); return;
      case 'j': memo_get(read_le(4)); return;
      case '0': pop(); return;
      case '1': pop_mark(); return;
      case '2': push(top()); return;
      default: {
        pos_ = at;
        char hex[8];
        std::snprintf(hex, sizeof hex, "0x%02x", op);
        fail(std::string("an opcode of the torch.save subset, got ") + hex);
      }
    }
  }

  void append(size_t list, const std::vector<size_t>& items) {
    auto& target = value(list);
    if (target.kind != Kind::kList) fail(std::string("APPEND to a list, got a ") + kind_name(target.kind));
    if (target.items.size() + items.size() > limits_.max_values) fail("a shorter list");
    target.items.insert(target.items.end(), items.begin(), items.end());
  }
  void set_items(size_t dict, const std::vector<size_t>& items) {
    auto& target = value(dict);
    if (target.kind != Kind::kDict) fail(std::string("SETITEM on a dict, got a ") + kind_name(target.kind));
    if (target.items.size() + items.size() > limits_.max_values) fail("a smaller dict");
    target.items.insert(target.items.end(), items.begin(), items.end());
  }

  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
  const std::string& source_;
  PickleLimits limits_;
  PickleDocument doc_;
  std::vector<size_t> stack_;
  std::vector<size_t> marks_;
  std::unordered_map<uint64_t, size_t> memo_;
};

}  // namespace

PickleDocument parse_pickle(const uint8_t* bytes, size_t size, const std::string& source, const PickleLimits& limits) {
  if (bytes == nullptr && size != 0) throw_input_error(source, "expected pickle bytes, got a null buffer");
  return Machine(bytes, size, source, limits).run();
}

}  // namespace sfvo::checkpoint
