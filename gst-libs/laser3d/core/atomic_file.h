// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* gst-laser3d: files that are never half-written.
 *
 * Content goes to a temporary file in the target's directory (so rename() is atomic: same file
 * system), which is flushed, fsync()ed and renamed over the target; the directory is fsync()ed
 * after the rename. A failure leaves any previous file untouched. POSIX only, no other
 * dependency: the PLY/CSV writers (core/ply.h), the calibration-file writer
 * (calibration/calib_file.h), the model files and the tools' reports share it.
 *
 * The one rule of every atomic writer (docs/formats.md "Files written"):
 * - the target is the path the user gave with its symlinks followed: a symlink at the location
 *   stays a symlink, the file it names is replaced (a dangling one: created);
 * - a target that exists must be a regular file: a directory, device node, FIFO or socket is
 *   refused with an error naming the path the user gave ("is a directory", "is a character
 *   device, not a regular file"...). Atomic replacement only means something for regular
 *   files; nothing here writes through into a device (use filesink for that);
 * - the temporary name is random (`.<name>.XXXXXXXXXXXX`, 12 characters from getrandom()) and
 *   created with O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, so a symlink or FIFO planted at a
 *   guessed name is never opened or written through (a clash just draws another name);
 * - the replaced file keeps its permission bits (and owner, where allowed); a new file gets
 *   0666 minus the umask, like any other program's output.
 */
#pragma once

#include <cstdio>
#include <functional>
#include <string>

namespace laser3d {

/* write(FILE*) fills a temporary file beside `path`, which then replaces `path`. Returns false
 * and sets *error (naming `path`) on failure, leaving any previous `path` untouched. */
bool write_file_atomically(const std::string &path, const std::function<bool(FILE *)> &write,
                           std::string *error);

/* The halves, for writers that fill the temporary file themselves (a recording that grows):
 * open() checks the target, creates the temporary file and returns its descriptor; commit()
 * fsyncs it, renames it over the target and fsyncs the directory. The destructor closes the
 * descriptor and removes an uncommitted temporary file. */
class TemporaryFile {
 public:
  /* `suffixes` draws the temporary names' suffixes (tests plant files at them); default:
   * 12 random characters. */
  explicit TemporaryFile(std::string path, std::function<std::string()> suffixes = {})
      : path_(std::move(path)), suffixes_(std::move(suffixes)) {}
  ~TemporaryFile();
  TemporaryFile(const TemporaryFile &) = delete;
  TemporaryFile &operator=(const TemporaryFile &) = delete;

  bool open(std::string *error);
  int fd() const { return fd_; }
  bool commit(std::string *error); /* fd() stays open (a recording keeps appending) */
  int close_fd();                  /* ::close()'s result; fd() is -1 afterwards */
  const std::string &path() const { return path_; }     /* as the user gave it */
  const std::string &target() const { return target_; } /* symlinks resolved */
  const std::string &temp() const { return temp_; }
  bool committed() const { return committed_; }

 private:
  std::string path_, target_, temp_;
  std::function<std::string()> suffixes_;
  int fd_ = -1;
  bool committed_ = false;
};

/* The file a write to `path` replaces: `path` with its symlinks followed (at most 40). *error
 * names `path` and why when that is not a regular file or a new name in an existing directory. */
bool resolve_write_target(const std::string &path, std::string *target, std::string *error);

/* "dir" of "dir/name" ("." without a slash). */
std::string directory_of(const std::string &path);

/* fsync() of a path opened with `flags` (O_RDONLY | O_DIRECTORY: a directory after a rename);
 * EINVAL (directories on some file systems) counts as done. */
bool fsync_path(const std::string &path, int flags);

}  // namespace laser3d
