/* conetriangulate's per-frame kernel: polar profile samples -> camera-frame points on the cone.
 *
 * For one caps + sensor configuration the per-column tables are built once (ConeTables::build):
 * the camera-frame viewing ray of sample j at image radius r is d_j(r) = b_j + r s_j
 * (laser3d::PolarRays, rectification undone) and its direction in the projector frame is
 * a_j(r) = R d_j(r) = pb_j + r ps_j (R = R_c^p of 002 eq. 3). Per frame:
 *
 *  - exact: the ray X = u d meets the cone X_p^2 + Y_p^2 = tan^2(alpha) Z_p^2 (eq. 5) with
 *    X_p = u a + t: A u^2 + 2 B u + C = 0, A = a_x^2 + a_y^2 - k a_z^2,
 *    B = a_x t_x + a_y t_y - k a_z t_z, C = t_x^2 + t_y^2 - k t_z^2, k = tan^2(alpha).
 *    The camera centre is inside the cone (C < 0, checked when the sensor is loaded), so for a
 *    ray leaving the cone (A > 0) the roots have opposite signs and the physical one is the
 *    positive root, computed without cancellation as -C / (B + sqrt(B^2 - AC)) when B >= 0 and
 *    (-B + sqrt(B^2 - AC)) / A otherwise. Anything else (A <= 0: a ray that cannot leave the
 *    forward nappe, or a crossing behind the projector) goes to the general scalar solver
 *    laser3d::ConeIntersector, which handles every root configuration.
 *  - aligned: 002 eq. 10 (laser3d::aligned_depth_normalized) in the projector-oriented frame:
 *    rho = |(a_x, a_y)| / a_z, Z' = tan(alpha) t_z / (rho - tan(alpha)), X = (Z' / a_z) d. With
 *    R = I and no rectification this is literally R_c = Z_c r_c / f_c, Z_c = r_p t_z / d_r;
 *    it is exact whenever t_x = t_y = 0 (a tilt alone is a rotation of the rays) and ignores
 *    t_x, t_y otherwise.
 *
 * The arithmetic loop works on structure-of-arrays doubles and is vectorised by the compiler
 * (-O3, -fno-math-errno: sqrt only ever sees non-negative arguments); see
 * docs/elements/conetriangulate.md for how that was checked.
 */
#pragma once

#include <laser3d/core/profile_geometry.h>
#include <laser3d/core/records.h>
#include <laser3d/geometry/cone_model.h>

#include <cstdint>
#include <vector>

namespace triangulate {

enum class ConeModelKind { Aligned, Exact };

struct ConeTables {
  int columns = 0;
  double radius_start = 0, radius_step = 1;
  std::vector<double> bx, by, bz, sx, sy, sz;       /* camera-frame ray d(r) = b + r s */
  std::vector<double> pbx, pby, pbz, psx, psy, psz; /* projector-frame a(r) = R d(r) */
  double tx = 0, ty = 0, tz = 0;                    /* t_c^p */
  double k = 0, tan_alpha = 0;                      /* tan^2(alpha), tan(alpha) */
  laser3d::ConeSensor sensor;

  static ConeTables build(const laser3d::PolarRays &rays, const laser3d::ConeSensor &sensor);
};

/* Reusable per-frame buffers (no allocation per frame once sized). */
struct Scratch {
  std::vector<double> radius, x, y, z;
};

/* Triangulates `columns` samples into `out` (CloudPoint in mm; NaN point, strength 0, flags
 * copied where there is none). Returns the number of finite points. */
int triangulate_profile(const ConeTables &tables, ConeModelKind model,
                        const laser3d::ProfileSample *in, laser3d::CloudPoint *out,
                        Scratch &scratch);

/* The same for profiles whose positions are pixels of a distorted image (polarmap without a
 * camera file): `rays` holds the camera-frame ray of every sample, already undistorted by the
 * caller; exact intersection only. */
int triangulate_rays(const laser3d::ConeSensor &sensor, const std::vector<Eigen::Vector3d> &rays,
                     const laser3d::ProfileSample *in, laser3d::CloudPoint *out);

}  // namespace triangulate
