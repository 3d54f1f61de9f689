#include "sfvo/core/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>

#include "sfvo/core/error.h"

namespace sfvo {

void write_file_atomically(const std::string& path, const std::function<void(std::ostream&)>& writer) {
  const std::string temporary = path + ".tmp." + std::to_string(::getpid());
  try {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw_input_error(temporary, "cannot open for writing");
    writer(out);
    out.flush();
    if (!out) throw_input_error(temporary, "write failed (disk full?)");
    out.close();
    // fsync before rename: otherwise a crash can leave the renamed file empty on some filesystems.
    const int fd = ::open(temporary.c_str(), O_RDONLY);
    if (fd >= 0) {
      ::fsync(fd);
      ::close(fd);
    }
    if (std::rename(temporary.c_str(), path.c_str()) != 0) {
      throw_input_error(path, "cannot rename " + temporary + " into place");
    }
  } catch (...) {
    std::remove(temporary.c_str());
    throw;
  }
}

}  // namespace sfvo
