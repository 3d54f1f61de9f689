#pragma once

#include <cstdint>
#include <istream>
#include <string>

namespace sfvo {

/// Checks each stored (uncompressed) entry of a zip archive against the CRC-32 its central
/// directory records. LibTorch's reader does not, so without this a damaged torch.save or
/// TorchScript file loads altered weights, or sends its unpickler into an endless loop.
/// What is not a zip archive (no end-of-central-directory record) is left to the caller's reader.
/// Deflated entries (TorchScript's debug pickles) are not checked. Handles zip64.
/// Throws InputError naming `source` and the entry on a mismatch, or on a central directory that
/// points outside the data.
void verify_zip_checksums(std::istream& archive, const std::string& source);

/// The CRC-32 of `bytes` as zip records it (IEEE 802.3).
uint32_t zip_crc32(const std::string& bytes);

/// verify_zip_checksums on a file; a file that cannot be opened is left to the caller's reader.
void verify_zip_file_checksums(const std::string& path);

}  // namespace sfvo
