/* gst-laser3d: writing point clouds as PLY, XYZ and CSV text.
 *
 * PLY (http://paulbourke.net/dataformats/ply/) as read by CloudCompare, MeshLab and Open3D:
 *   element vertex N: float x, y, z (mm); float strength; [double timestamp (s)];
 *   [uint frame; uint index] -- binary_little_endian 1.0 by default, or ascii 1.0.
 */
#pragma once

#include "records.h"

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace laser3d {

struct StampedPoint {
  float x, y, z, strength;
  double timestamp_s; /* buffer PTS in seconds (NaN if the buffer had none) */
  uint32_t frame;     /* buffer counter since start */
  uint32_t index;     /* sample index inside its buffer */
  uint32_t flags;
};

struct PlyOptions {
  bool binary = true;
  bool timestamps = false;
  bool indices = false;
  std::vector<std::string> comments;
};

/* Writes a whole PLY file to f; false on a write error. */
bool write_ply(FILE *f, const std::vector<StampedPoint> &points, const PlyOptions &options);

/* Text lines. XYZ: "x y z" per point (CloudCompare/MeshLab .xyz). CSV has a header line. */
enum class TextFormat { Xyz, Csv };
bool write_cloud_text_header(FILE *f, TextFormat format);
bool write_cloud_text(FILE *f, TextFormat format, const StampedPoint &p);
bool write_profile_csv_header(FILE *f);
bool write_profile_csv(FILE *f, uint32_t frame, double timestamp_s, uint32_t index,
                       const ProfileSample &s);

}  // namespace laser3d
