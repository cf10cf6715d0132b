#include "profile_geometry.h"

#include <cstring>

namespace laser3d {

const char *to_string(ProfileGeometry g) {
  switch (g) {
    case ProfileGeometry::Polar: return "polar";
    case ProfileGeometry::Rows: return "rows";
    case ProfileGeometry::Columns: return "columns";
  }
  return "columns";
}

std::optional<ProfileGeometry> profile_geometry_from_string(const char *s) {
  if (!s) return std::nullopt;
  if (!std::strcmp(s, "polar")) return ProfileGeometry::Polar;
  if (!std::strcmp(s, "rows")) return ProfileGeometry::Rows;
  if (!std::strcmp(s, "columns")) return ProfileGeometry::Columns;
  return std::nullopt;
}

}  // namespace laser3d
