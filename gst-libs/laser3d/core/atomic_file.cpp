// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "atomic_file.h"

#include <fcntl.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>

namespace laser3d {

namespace {

std::string base_of(const std::string &path) {
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

const char *kind_of(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

/* 12 characters of [A-Za-z0-9_-] from the kernel's random source (mkostemp draws 6). */
std::string random_suffix() {
  static const char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-";
  unsigned char bytes[12];
  size_t got = 0;
  while (got < sizeof bytes) {
    const ssize_t n = getrandom(bytes + got, sizeof bytes - got, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    got += size_t(n);
  }
  std::string out;
  for (size_t i = 0; i < sizeof bytes; ++i)
    out += kAlphabet[(i < got ? bytes[i] : unsigned(std::rand())) & 63];
  return out;
}

}  // namespace

bool fsync_path(const std::string &path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) return false;
  const bool ok = ::fsync(fd) == 0 || errno == EINVAL; /* directories on some fs: EINVAL */
  ::close(fd);
  return ok;
}

std::string directory_of(const std::string &path) {
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? std::string(".") : path.substr(0, slash == 0 ? 1 : slash);
}

bool resolve_write_target(const std::string &path, std::string *target, std::string *error) {
  auto fail = [&](const std::string &why) {
    if (error) *error = path + ": " + why;
    return false;
  };
  if (path.empty()) return fail("empty file name");
  std::string current = path;
  for (int hops = 0;; ++hops) {
    struct stat st;
    if (::lstat(current.c_str(), &st) != 0) {
      if (errno != ENOENT) return fail(std::strerror(errno));
      /* a new file: its directory must exist (and be one) */
      struct stat dir;
      const std::string parent = directory_of(current);
      if (::stat(parent.c_str(), &dir) != 0)
        return fail("cannot create it: " + parent + ": " + std::strerror(errno));
      if (!S_ISDIR(dir.st_mode)) return fail("cannot create it: " + parent + " is not a directory");
      break;
    }
    if (S_ISREG(st.st_mode)) break;
    if (!S_ISLNK(st.st_mode)) {
      const std::string via = current == path ? "" : " (via symlink to " + current + ")";
      return fail(std::string("is ") + kind_of(st.st_mode) + via +
                  ", not a regular file: refused (files are replaced atomically)");
    }
    if (hops >= 40) return fail(std::strerror(ELOOP));
    char link[PATH_MAX];
    const ssize_t n = ::readlink(current.c_str(), link, sizeof link - 1);
    if (n < 0) return fail(std::strerror(errno));
    link[n] = '\0';
    current = link[0] == '/' ? std::string(link) : directory_of(current) + "/" + link;
  }
  *target = current;
  return true;
}

TemporaryFile::~TemporaryFile() {
  if (fd_ >= 0) ::close(fd_);
  if (!temp_.empty() && !committed_) ::unlink(temp_.c_str());
}

bool TemporaryFile::open(std::string *error) {
  if (!resolve_write_target(path_, &target_, error)) return false;
  struct stat old;
  const bool replacing = ::stat(target_.c_str(), &old) == 0;
  const std::string stem = directory_of(target_) + "/." + base_of(target_) + ".";
  for (int attempt = 0; attempt < 100; ++attempt) {
    temp_ = stem + (suffixes_ ? suffixes_() : random_suffix());
    fd_ = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
    if (fd_ >= 0 || errno != EEXIST) break;
  }
  if (fd_ < 0) {
    const int saved = errno;
    temp_.clear();
    if (error)
      *error = path_ + ": cannot create a file in " + directory_of(target_) + ": " +
               std::strerror(saved);
    return false;
  }
  if (replacing) {
    /* the new file takes the old one's place: its owner where allowed, its permission bits */
    if (::fchown(fd_, old.st_uid, old.st_gid) != 0) { /* not ours to give: keep ours */ }
    if (::fchmod(fd_, old.st_mode & 07777) != 0) {
      if (error) *error = path_ + ": cannot keep its permissions: " + std::strerror(errno);
      return false;
    }
  }
  return true;
}

int TemporaryFile::close_fd() {
  const int result = fd_ >= 0 ? ::close(fd_) : 0;
  fd_ = -1;
  return result;
}

bool TemporaryFile::commit(std::string *error) {
  if (fd_ < 0) {
    if (error) *error = path_ + ": not open";
    return false;
  }
  if (::fsync(fd_) != 0 || ::rename(temp_.c_str(), target_.c_str()) != 0) {
    if (error) *error = "cannot write " + path_ + ": " + std::strerror(errno);
    return false;
  }
  committed_ = true;
  fsync_path(directory_of(target_), O_RDONLY | O_DIRECTORY);
  return true;
}

bool write_file_atomically(const std::string &path, const std::function<bool(FILE *)> &write,
                           std::string *error) {
  TemporaryFile temp(path);
  if (!temp.open(error)) return false;
  const int fd = ::dup(temp.fd());
  FILE *f = fd >= 0 ? ::fdopen(fd, "wb") : nullptr;
  if (!f) {
    if (fd >= 0) ::close(fd);
    if (error) *error = "cannot write " + path + ": " + std::strerror(errno);
    return false;
  }
  errno = 0;
  bool ok = write(f);
  ok = ok && std::fflush(f) == 0;
  const int saved_errno = errno;
  ok = (std::fclose(f) == 0) && ok;
  if (!ok) {
    if (error)
      *error = "cannot write " + path + ": " +
               (saved_errno ? std::strerror(saved_errno) : "the writer failed");
    return false;
  }
  return temp.commit(error);
}

}  // namespace laser3d
