/* gst-laser3d: files that are never half-written.
 *
 * Content goes to a temporary file in the target's directory (so rename() is atomic: same file
 * system), which is flushed, fsync()ed and renamed over the target; the directory is fsync()ed
 * after the rename. A failure leaves any previous file untouched. POSIX only, no other
 * dependency: the PLY/CSV writers, the calibration-file writer (calibration/calib_file.h) and
 * the reports share it.
 */
#pragma once

#include <cstdio>
#include <functional>
#include <string>

namespace laser3d {

/* write(FILE*) fills a temporary file beside `path`, which then replaces `path`. Returns false
 * and sets *error on failure, leaving any previous `path` untouched. */
bool write_file_atomically(const std::string &path, const std::function<bool(FILE *)> &write,
                           std::string *error);

/* The two halves, for writers that fill the temporary file themselves (cv::FileStorage):
 * a unique temporary name in the directory of `path`, and the commit that fsyncs `temp`,
 * renames it over `path` and fsyncs the directory (false, errno kept, temp removed, on
 * failure). */
std::string temporary_path_beside(const std::string &path);
bool commit_temporary_file(const std::string &temp, const std::string &path);

/* "dir" of "dir/name" ("." without a slash). */
std::string directory_of(const std::string &path);

/* fsync() of a path opened with `flags` (O_RDONLY | O_DIRECTORY: a directory after a rename);
 * EINVAL (directories on some file systems) counts as done. */
bool fsync_path(const std::string &path, int flags);

}  // namespace laser3d
