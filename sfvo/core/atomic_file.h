#pragma once

#include <functional>
#include <ostream>
#include <string>

namespace sfvo {

/// Writes a file so that readers see either the old content or the complete new content, never a
/// partial file: the writer fills "<path>.tmp.<pid>", which is flushed, synced and renamed over path.
/// Throws InputError naming the path when the file cannot be written; the temporary is removed.
void write_file_atomically(const std::string& path, const std::function<void(std::ostream&)>& writer);

}  // namespace sfvo
