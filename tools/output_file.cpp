// Checked output files (output_file.hpp).
#include "output_file.hpp"

#include <stb_image_write.h>

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace cullkit::cli {

void write_output_file(const std::string& file, std::string_view bytes) {
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) throw OutputError(file + ": cannot create: " + std::strerror(errno));
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ::ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int e = n < 0 ? errno : EIO;
      (void)::close(fd);
      throw OutputError(file + ": write failed after " + std::to_string(done) + " of " +
                        std::to_string(bytes.size()) + " bytes: " + std::strerror(e));
    }
    done += static_cast<std::size_t>(n);
  }
  // close() reports deferred write errors (NFS, quotas): it is part of writing the file.
  if (::close(fd) != 0) throw OutputError(file + ": close failed: " + std::strerror(errno));
}

std::string encode_png(const Framebuffer& fb, const std::string& file) {
  if (!fb.has_color()) throw OutputError(file + ": no colour plane to write");
  std::string out;
  const auto append = [](void* context, void* data, int size) {
    static_cast<std::string*>(context)->append(static_cast<const char*>(data),
                                               static_cast<std::size_t>(size));
  };
  if (stbi_write_png_to_func(append, &out, fb.width(), fb.height(), 4, fb.color().data(), fb.width() * 4) ==
      0) {
    throw OutputError(file + ": PNG encoding failed");
  }
  return out;
}

void write_png_file(const Framebuffer& fb, const std::string& file) {
  write_output_file(file, encode_png(fb, file));
}

}  // namespace cullkit::cli
