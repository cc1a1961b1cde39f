#include "server/atomic_file.h"

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <stdexcept>
#include <string>
#include <unistd.h>

namespace brainshift::server {
namespace {

std::string errno_text() { return std::strerror(errno); }

void fsync_path(const std::filesystem::path& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error("cannot open '" + path.string() + "' to sync it: " + errno_text());
  const int r = ::fsync(fd);
  const std::string why = r != 0 ? errno_text() : "";
  ::close(fd);
  if (r != 0) throw std::runtime_error("fsync of '" + path.string() + "' failed: " + why);
}

constexpr std::string_view kTmpMarker = ".tmp.";

}  // namespace

std::filesystem::path temporary_path_for(const std::filesystem::path& target) {
  static std::atomic<unsigned long long> counter{0};
  const std::string name = "." + target.filename().string() + std::string(kTmpMarker) +
                           std::to_string(::getpid()) + "-" + std::to_string(counter.fetch_add(1));
  return target.parent_path() / name;
}

bool is_temporary_name(std::string_view file_name) {
  return file_name.starts_with(".") && file_name.find(kTmpMarker) != std::string_view::npos;
}

void write_file_atomically(const std::filesystem::path& target,
                           const std::vector<std::span<const std::byte>>& pieces) {
  const std::filesystem::path tmp = temporary_path_for(target);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot create '" + tmp.string() + "': " + errno_text());
  for (const auto& piece : pieces) {
    std::size_t done = 0;
    while (done < piece.size()) {
      const ssize_t n = ::write(fd, piece.data() + done, piece.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        const std::string why = errno_text();
        ::close(fd);
        std::filesystem::remove(tmp);
        throw std::runtime_error("writing '" + tmp.string() + "' failed: " + why);
      }
      done += static_cast<std::size_t>(n);
    }
  }
  if (::fsync(fd) != 0) {
    const std::string why = errno_text();
    ::close(fd);
    std::filesystem::remove(tmp);
    throw std::runtime_error("fsync of '" + tmp.string() + "' failed: " + why);
  }
  ::close(fd);
  if (::rename(tmp.c_str(), target.c_str()) != 0) {
    const std::string why = errno_text();
    std::filesystem::remove(tmp);
    throw std::runtime_error("renaming '" + tmp.string() + "' to '" + target.string() + "' failed: " + why);
  }
  fsync_path(target.parent_path(), O_RDONLY | O_DIRECTORY);
}

void commit_file(const std::filesystem::path& temporary, const std::filesystem::path& target) {
  fsync_path(temporary, O_RDONLY);
  if (::rename(temporary.c_str(), target.c_str()) != 0) {
    throw std::runtime_error("renaming '" + temporary.string() + "' to '" + target.string() +
                             "' failed: " + errno_text());
  }
  fsync_path(target.parent_path(), O_RDONLY | O_DIRECTORY);
}

}  // namespace brainshift::server
