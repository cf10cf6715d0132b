#include "atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <sstream>

namespace laser3d {

namespace {

std::string base_of(const std::string &path) {
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

}  // namespace

bool fsync_path(const std::string &path, int flags) {
  const int fd = ::open(path.c_str(), flags);
  if (fd < 0) return false;
  const bool ok = ::fsync(fd) == 0 || errno == EINVAL; /* directories on some fs: EINVAL */
  ::close(fd);
  return ok;
}

std::string directory_of(const std::string &path) {
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? std::string(".") : path.substr(0, slash == 0 ? 1 : slash);
}

/* A unique name beside `path`: same directory so rename() is atomic (same file system). */
std::string temporary_path_beside(const std::string &path) {
  static std::atomic<unsigned> counter{0};
  std::ostringstream name;
  name << directory_of(path) << "/." << base_of(path) << ".tmp-" << getpid() << "-"
       << counter.fetch_add(1);
  return name.str();
}

bool commit_temporary_file(const std::string &temp, const std::string &path) {
  if (!fsync_path(temp, O_RDONLY) || ::rename(temp.c_str(), path.c_str()) != 0) {
    const int saved_errno = errno;
    ::unlink(temp.c_str());
    errno = saved_errno;
    return false;
  }
  fsync_path(directory_of(path), O_RDONLY | O_DIRECTORY);
  return true;
}

bool write_file_atomically(const std::string &path, const std::function<bool(FILE *)> &write,
                           std::string *error) {
  const std::string temp = temporary_path_beside(path);
  FILE *f = std::fopen(temp.c_str(), "wb");
  if (!f) {
    if (error) *error = "cannot create " + temp + ": " + std::strerror(errno);
    return false;
  }
  bool ok = write(f);
  ok = ok && std::fflush(f) == 0 && ::fsync(fileno(f)) == 0;
  const int saved_errno = errno;
  ok = (std::fclose(f) == 0) && ok;
  if (ok && ::rename(temp.c_str(), path.c_str()) == 0) {
    fsync_path(directory_of(path), O_RDONLY | O_DIRECTORY);
    return true;
  }
  if (error) *error = "cannot write " + path + ": " + std::strerror(saved_errno ? saved_errno : errno);
  ::unlink(temp.c_str());
  return false;
}

}  // namespace laser3d
