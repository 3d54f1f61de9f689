#pragma once

#include <cstdint>
#include <string>

namespace sfvo::pipeline {

/// The format version of exported SFVO TorchScript models that this build reads.
constexpr int64_t kSfvoFormatVersion = 1;

/// Opens a TorchScript file and checks that it is an SFVO model of a version this build reads
/// (the integer attribute `sfvo_format_version`); returns that version.
/// Throws InputError naming the file when it is missing, not a TorchScript archive, has no
/// sfvo_format_version attribute (not an SFVO model), or has another version.
int64_t check_sfvo_model(const std::string& path);

}  // namespace sfvo::pipeline
