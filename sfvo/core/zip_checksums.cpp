#include "sfvo/core/zip_checksums.h"

#include <array>
#include <cstdint>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <vector>

#include "sfvo/core/error.h"

namespace sfvo {

namespace {

// CRC-32 of zip (IEEE 802.3, reflected 0xEDB88320). Written here because LibTorch's miniz has no
// stable public API for it and the GPU machine's build has no zlib headers.
uint32_t crc32_update(uint32_t crc, const unsigned char* data, size_t size) {
  static const std::array<uint32_t, 256> table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  crc = ~crc;
  for (size_t i = 0; i < size; ++i) crc = table[(crc ^ data[i]) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

uint64_t little_endian(const unsigned char* p, int bytes) {
  uint64_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

class Archive {
 public:
  Archive(std::istream& in, std::string source) : in_(in), source_(std::move(source)) {
    in_.seekg(0, std::ios::end);
    size_ = static_cast<uint64_t>(in_.tellg());
  }
  uint64_t size() const { return size_; }

  std::vector<unsigned char> read(uint64_t offset, uint64_t length, const std::string& what) {
    require_inside(offset, length, what);
    std::vector<unsigned char> bytes(length);
    in_.seekg(static_cast<std::streamoff>(offset));
    in_.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(length));
    if (!in_) throw_input_error(source_, "zip " + what + ": cannot read it");
    return bytes;
  }

  uint32_t crc_of(uint64_t offset, uint64_t length, const std::string& what) {
    require_inside(offset, length, what);
    in_.seekg(static_cast<std::streamoff>(offset));
    std::vector<unsigned char> chunk(1 << 20);
    uint32_t crc = 0;
    for (uint64_t left = length; left > 0;) {
      const auto n = static_cast<size_t>(std::min<uint64_t>(left, chunk.size()));
      in_.read(reinterpret_cast<char*>(chunk.data()), static_cast<std::streamsize>(n));
      if (!in_) throw_input_error(source_, "zip " + what + ": cannot read it");
      crc = crc32_update(crc, chunk.data(), n);
      left -= n;
    }
    return crc;
  }

 private:
  void require_inside(uint64_t offset, uint64_t length, const std::string& what) const {
    if (offset > size_ || length > size_ - offset) {
      throw_input_error(source_, "zip " + what + ": expected it inside the file's " + std::to_string(size_) +
                                     " bytes, got bytes " + std::to_string(offset) + "+" + std::to_string(length));
    }
  }

  std::istream& in_;
  std::string source_;
  uint64_t size_ = 0;
};

constexpr uint32_t kEndOfCentralDirectory = 0x06054b50, kZip64Locator = 0x07064b50, kZip64End = 0x06064b50,
                   kCentralEntry = 0x02014b50, kLocalHeader = 0x04034b50;

}  // namespace

void verify_zip_checksums(std::istream& in, const std::string& source) {
  Archive zip(in, source);
  // The end record is the last 22 bytes plus a comment of at most 65535.
  const uint64_t tail_size = std::min<uint64_t>(zip.size(), 22 + 65535);
  if (tail_size < 22) return;
  const auto tail = zip.read(zip.size() - tail_size, tail_size, "end record");
  int64_t end = -1;
  for (int64_t i = static_cast<int64_t>(tail_size) - 22; i >= 0; --i) {
    if (little_endian(&tail[i], 4) == kEndOfCentralDirectory) {
      end = i;
      break;
    }
  }
  if (end < 0) return;  // not a zip archive: the caller's reader says what it is
  const uint64_t end_offset = zip.size() - tail_size + static_cast<uint64_t>(end);
  uint64_t entries = little_endian(&tail[end + 10], 2);
  uint64_t directory_size = little_endian(&tail[end + 12], 4);
  uint64_t directory_offset = little_endian(&tail[end + 16], 4);
  if (entries == 0xFFFF || directory_size == 0xFFFFFFFF || directory_offset == 0xFFFFFFFF) {
    if (end_offset < 20) throw_input_error(source, "zip64 locator: expected it before the end record, got none");
    const auto locator = zip.read(end_offset - 20, 20, "zip64 locator");
    if (little_endian(&locator[0], 4) != kZip64Locator) {
      throw_input_error(source, "zip64 locator: expected its signature before the end record, got none");
    }
    const auto record = zip.read(little_endian(&locator[8], 8), 56, "zip64 end record");
    if (little_endian(&record[0], 4) != kZip64End) throw_input_error(source, "zip64 end record: expected its signature");
    entries = little_endian(&record[32], 8);
    directory_size = little_endian(&record[40], 8);
    directory_offset = little_endian(&record[48], 8);
  }
  const auto directory = zip.read(directory_offset, directory_size, "central directory");
  size_t at = 0;
  for (uint64_t e = 0; e < entries; ++e) {
    if (at + 46 > directory.size() || little_endian(&directory[at], 4) != kCentralEntry) {
      throw_input_error(source, "zip central directory: expected " + std::to_string(entries) + " entries, got " +
                                    std::to_string(e) + " readable ones");
    }
    const unsigned char* h = &directory[at];
    const auto method = little_endian(h + 10, 2);
    const auto crc = static_cast<uint32_t>(little_endian(h + 16, 4));
    uint64_t compressed = little_endian(h + 20, 4), uncompressed = little_endian(h + 24, 4);
    const auto name_length = little_endian(h + 28, 2), extra_length = little_endian(h + 30, 2),
               comment_length = little_endian(h + 32, 2);
    uint64_t local_offset = little_endian(h + 42, 4);
    if (at + 46 + name_length + extra_length + comment_length > directory.size()) {
      throw_input_error(source, "zip central directory: entry " + std::to_string(e) + " runs past its end");
    }
    const std::string name(reinterpret_cast<const char*>(h + 46), name_length);
    // zip64: the sizes and offset that overflowed 32 bits are in extra field 0x0001, in this order.
    for (size_t x = 46 + name_length; x + 4 <= 46 + name_length + extra_length;) {
      const auto id = little_endian(h + x, 2), length = little_endian(h + x + 2, 2);
      if (x + 4 + length > 46 + name_length + extra_length) break;
      if (id == 0x0001) {
        size_t field = x + 4;
        for (uint64_t* value : {&uncompressed, &compressed, &local_offset}) {
          if (*value != 0xFFFFFFFF) continue;
          if (field + 8 > x + 4 + length) throw_input_error(source, name + ": zip64 extra field too short");
          *value = little_endian(h + field, 8);
          field += 8;
        }
      }
      x += 4 + length;
    }
    at += 46 + name_length + extra_length + comment_length;
    if (method != 0) continue;  // deflated: TorchScript's debug pickles only
    if (compressed != uncompressed) {
      throw_input_error(source, name + ": expected a stored zip entry of " + std::to_string(uncompressed) +
                                    " bytes, got " + std::to_string(compressed));
    }
    const auto local = zip.read(local_offset, 30, name + " (local header)");
    if (little_endian(&local[0], 4) != kLocalHeader) throw_input_error(source, name + ": expected a zip local header");
    const uint64_t data_offset = local_offset + 30 + little_endian(&local[26], 2) + little_endian(&local[28], 2);
    const uint32_t actual = zip.crc_of(data_offset, compressed, name);
    if (actual != crc) {
      std::ostringstream message;
      message << name << ": expected CRC-32 " << std::hex << std::setfill('0') << std::setw(8) << crc << ", got "
              << std::setw(8) << actual
              << " (a damaged file: its bytes changed after it was written)";
      throw_input_error(source, message.str());
    }
  }
}

uint32_t zip_crc32(const std::string& bytes) {
  return crc32_update(0, reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size());
}

void verify_zip_file_checksums(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return;
  verify_zip_checksums(in, path);
}

}  // namespace sfvo
