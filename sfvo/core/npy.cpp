#include "sfvo/core/npy.h"

#include <cstring>
#include <fstream>
#include <sstream>

#include "sfvo/core/atomic_file.h"
#include "sfvo/core/error.h"

namespace sfvo {
namespace {

constexpr char kMagic[] = "\x93NUMPY";
constexpr size_t kMagicSize = 6;
constexpr int64_t kMaxElements = int64_t{1} << 34;

struct DtypeEntry {
  const char* descr;
  torch::ScalarType type;
  size_t item_size;
};

constexpr DtypeEntry kDtypes[] = {
    {"<f4", torch::kFloat32, 4}, {"<f8", torch::kFloat64, 8}, {"<i4", torch::kInt32, 4},
    {"<i8", torch::kInt64, 8},   {"|u1", torch::kUInt8, 1},   {"<i2", torch::kInt16, 2},
    {"|b1", torch::kBool, 1},    {"|i1", torch::kInt8, 1},
};

// Value of `'key': <value>` in the header dict, as raw text up to the next top-level comma.
std::string header_value(const std::string& header, const std::string& key, const std::string& source) {
  const std::string quoted = "'" + key + "'";
  const size_t at = header.find(quoted);
  if (at == std::string::npos) throw_input_error(source, 0, "key " + quoted + " in the .npy header", header);
  size_t pos = header.find(':', at + quoted.size());
  if (pos == std::string::npos) throw_input_error(source, 0, "':' after " + quoted, header);
  ++pos;
  while (pos < header.size() && header[pos] == ' ') ++pos;
  size_t end = pos;
  if (end < header.size() && header[end] == '(') {
    end = header.find(')', end);
    if (end == std::string::npos) throw_input_error(source, 0, "')' closing the shape", header);
    ++end;
  } else {
    while (end < header.size() && header[end] != ',' && header[end] != '}') ++end;
  }
  return header.substr(pos, end - pos);
}

std::vector<int64_t> parse_shape(const std::string& text, const std::string& source) {
  if (text.size() < 2 || text.front() != '(' || text.back() != ')') {
    throw_input_error(source, 0, "a shape tuple", text);
  }
  std::vector<int64_t> shape;
  std::string inner = text.substr(1, text.size() - 2);
  std::stringstream stream(inner);
  std::string item;
  int64_t elements = 1;
  while (std::getline(stream, item, ',')) {
    const size_t first = item.find_first_not_of(' ');
    if (first == std::string::npos) continue;  // trailing comma of a 1-tuple
    const std::string digits = item.substr(first, item.find_last_not_of(' ') - first + 1);
    if (digits.empty() || digits.size() > 12 || digits.find_first_not_of("0123456789") != std::string::npos) {
      throw_input_error(source, 0, "non-negative integer dimensions", text);
    }
    const int64_t dim = std::stoll(digits);
    elements *= std::max<int64_t>(dim, 1);
    if (elements > kMaxElements) throw_input_error(source, 0, "at most 2^34 elements", text);
    shape.push_back(dim);
  }
  return shape;
}

}  // namespace

torch::Tensor parse_npy(const std::string& bytes, const std::string& source) {
  if (bytes.size() < kMagicSize + 4 || std::memcmp(bytes.data(), kMagic, kMagicSize) != 0) {
    throw_input_error(source, 0, "a .npy file (magic \\x93NUMPY)", "other content");
  }
  const auto major = static_cast<unsigned char>(bytes[6]);
  size_t header_length = 0;
  size_t header_start = 0;
  if (major == 1) {
    header_length = static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
    header_start = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) throw_input_error(source, 0, "a complete .npy preamble", "a truncated file");
    for (int i = 3; i >= 0; --i) header_length = (header_length << 8) | static_cast<unsigned char>(bytes[8 + i]);
    header_start = 12;
  } else {
    throw_input_error(source, 0, ".npy format version 1, 2 or 3", "version " + std::to_string(major));
  }
  if (header_length > bytes.size() - header_start) {
    throw_input_error(source, 0, "a header of " + std::to_string(header_length) + " bytes", "a truncated file");
  }
  const std::string header = bytes.substr(header_start, header_length);
  const std::string descr_text = header_value(header, "descr", source);
  const std::string fortran = header_value(header, "fortran_order", source);
  const std::vector<int64_t> shape = parse_shape(header_value(header, "shape", source), source);
  if (fortran != "False") throw_input_error(source, 0, "fortran_order False (C order)", fortran);

  const DtypeEntry* dtype = nullptr;
  for (const auto& entry : kDtypes) {
    if (descr_text == std::string("'") + entry.descr + "'") dtype = &entry;
  }
  if (dtype == nullptr) throw_input_error(source, 0, "dtype <f4, <f8, <i2, <i4, <i8, |u1, |i1 or |b1", descr_text);

  int64_t count = 1;
  for (int64_t dim : shape) count *= dim;
  const size_t data_start = header_start + header_length;
  const size_t data_size = static_cast<size_t>(count) * dtype->item_size;
  if (bytes.size() - data_start != data_size) {
    throw_input_error(source, 0, std::to_string(data_size) + " data bytes for shape " + header_value(header, "shape", source),
                      std::to_string(bytes.size() - data_start));
  }
  torch::Tensor tensor = torch::empty(shape, torch::TensorOptions().dtype(dtype->type));
  if (data_size > 0) std::memcpy(tensor.data_ptr(), bytes.data() + data_start, data_size);
  if (dtype->type == torch::kBool) {
    // Any byte other than 0 or 1 would be an invalid bool inside the tensor.
    const auto* raw = reinterpret_cast<const unsigned char*>(bytes.data() + data_start);
    for (size_t i = 0; i < data_size; ++i) {
      if (raw[i] > 1) throw_input_error(source, 0, "bool bytes 0 or 1", std::to_string(raw[i]));
    }
  }
  return tensor;
}

torch::Tensor read_npy(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw_input_error(path, "cannot open for reading");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return parse_npy(buffer.str(), path);
}

void write_npy(const std::string& path, const torch::Tensor& tensor) {
  const torch::Tensor data = tensor.detach().to(torch::kCPU).contiguous();
  const DtypeEntry* dtype = nullptr;
  for (const auto& entry : kDtypes) {
    if (entry.type == data.scalar_type()) dtype = &entry;
  }
  TORCH_CHECK(dtype != nullptr, "write_npy(", path, "): unsupported dtype ", data.scalar_type());
  std::string shape = "(";
  for (int64_t i = 0; i < data.dim(); ++i) shape += std::to_string(data.size(i)) + (data.dim() == 1 ? "," : (i + 1 < data.dim() ? ", " : ""));
  shape += ")";
  std::string header = "{'descr': '" + std::string(dtype->descr) + "', 'fortran_order': False, 'shape': " + shape + ", }";
  // Pad so that the data starts on a 64-byte boundary, as NumPy does.
  const size_t unpadded = kMagicSize + 4 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header.push_back('\n');
  write_file_atomically(path, [&](std::ostream& out) {
    out.write(kMagic, kMagicSize);
    out.put(1);
    out.put(0);
    out.put(static_cast<char>(header.size() & 0xff));
    out.put(static_cast<char>((header.size() >> 8) & 0xff));
    out.write(header.data(), static_cast<std::streamsize>(header.size()));
    out.write(static_cast<const char*>(data.data_ptr()), static_cast<std::streamsize>(data.numel() * data.element_size()));
  });
}

}  // namespace sfvo
