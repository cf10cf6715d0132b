// SPDX-License-Identifier: LGPL-2.1-or-later
/* gst-laser3d: the synthetic five-camera rig of 001 and its exact ground truth.
 *
 * GStreamer-free (Eigen, OpenCV for the texture synthesis). `RigScene::render(camera, time_ns)`
 * gives one camera's image of one common scene at a time on the shared clock, plus the exact
 * depth of every pixel; the stereo tests, the benchmarks and (issue 10) laserscenesrc
 * scene=rig rig-camera=N all use it.
 *
 * The rig (synthetic_plus_rig()): 001's '+' of five pinhole cameras, camera 0 in the centre
 * (the reference), 1 left (-x), 2 right (+x), 3 top (-y: up, OpenCV's y points down), 4 bottom
 * (+y), 75 mm from the centre, each toed in towards the subject by `toe_in_deg` and with the
 * small mounting errors 001 measured (a few mm along z, tenths of a degree of roll). Every
 * camera has its own intrinsics (f ~ 700 px at 640x480) and barrel distortion in the OpenCV
 * model of camera_model.h. The rig is the truth that the calibration tool must recover and
 * the multiviewstereo element is given as its rig file.
 *
 * Face mode. The subject frame S has its origin between the eyes on the face's base surface,
 * axes parallel to the reference camera's at t = 0 (x right, y down, z away from the rig); it
 * sits at (offset_x, offset_y, distance) in the reference frame and moves with `velocity`:
 *   origin(t) = (offset_x, offset_y, distance) + velocity * t.
 * The face is the height field z_S = D(x_S, y_S) (mm, positive = away from the cameras) over
 * the oval (x/78)^2 + (y/110)^2 <= 1.15^2 (times face_scale): a head curvature (radii 80 mm
 * across, 150 mm along), eye sockets 11 mm deep, brow ridge, cheeks, lips with a mouth groove,
 * chin, and a nose 21 mm high whose steep sides and underside (slopes up to ~7) hide the skin
 * next to it from the outer cameras (self-occlusion). The oval's edge is a cliff down to the
 * background wall (a plane z = background_mm in the reference frame, static): behind the
 * silhouette the outer cameras see wall that the reference does not, and vice versa.
 *   Albedo: face albedo * (1 + texture_contrast * T), T a band-limited random texture (unit
 *   variance, difference of Gaussians peaking at the wavelength texture_scale_mm, fixed to the
 *   skin, so it moves with the subject), except the untextured patch on the forehead (an
 *   ellipse of patch_width x patch_height mm around (0, -60) mm, constant albedo, edges blended
 *   over 1 mm). Wall: background_albedo * (1 + background_contrast * T_wall).
 *   Shading: Lambert from a point light at `light_mm` (reference frame), plus `ambient`.
 *   Face region of interest (scored by the tests): the oval (x/78)^2 + (y/110)^2 <= 1.
 *
 * Checkerboard mode (rig calibration views): a board of 9 x 7 squares (8 x 6 inner corners) of
 * 20 mm with a white margin, at `board_poses` (reference frame) in front of the wall; the view
 * shown at time t is board_poses[(t / view_interval_ns) mod count].
 *
 * Image formation, per camera i (all exact, nothing comes from the stereo code under test):
 *   every pixel is the mean of samples x samples exact rays (stratified, camera_model.h's
 *   distortion inverted by Newton on a grid of pixel corners and interpolated inside the
 *   pixel, < 1e-4 px), where the samples disagree (surface, depth step > 2 mm, a checker edge)
 *   edge_samples x edge_samples rays; each ray is intersected with the scene (ray-plane in
 *   closed form; the height field by sphere tracing with a local Lipschitz bound of D, then a
 *   bracketed root, |z error| < 1e-4 mm; the first hit along the ray, so occlusion is exact).
 *   Radiance L = illumination * albedo * shading; recorded value
 *     DN = gain_i * vignetting(r) * L + offset_i + noise,   vignetting = 1 - v (r / r_corner)^2,
 *     noise ~ N(0, read_noise^2 + shot_noise * DN), a counter-based hash of (seed, camera,
 *     time, pixel): the same arguments give bit-identical images.
 *   Clipped to [0, 255] DN (8-bit scale; GRAY16 is 257 x that, scene.h quantize_luma).
 *
 * Truth: depth_mm of a pixel = z, in that camera's frame, of the first surface point on the ray
 * through the pixel centre (double precision). truth() gives the same for any pinhole grid at a
 * camera's pose (the undistorted reference grid the stereo works in), with the surface label
 * and the set of other cameras that see that point (unoccluded and inside their images).
 *
 * Parameters (RigSceneParams; docs/rig.md has the same table)
 * | name | unit | range | default |
 * |---|---|---|---|
 * | mode | - | face, checkerboard | face |
 * | width, height | px | 16..4096 | 640, 480 (the rig's intrinsics are scaled to it) |
 * | baseline_mm | mm | 10..500 | 75 |
 * | toe_in_deg | deg | 0..30 | 6 (001 measured 5.9) |
 * | distance_mm | mm | 150..2000 | 405 (nose tip at ~384 mm, face edge ~455 mm) |
 * | offset_x_mm, offset_y_mm | mm | -500..500 | 0, 0 |
 * | velocity_mm_s | mm/s | any 3-vector | 0, 0, 0 |
 * | face_scale | - | 0.5..2 | 1 |
 * | texture_scale_mm | mm | 0.3..50 | 3 (~5 px at 0.4 m) |
 * | texture_contrast | - | 0..1 | 0.25 (relative std of the albedo) |
 * | face_albedo | - | 0..1 | 0.55 |
 * | patch_width_mm, patch_height_mm | mm | 0..100 | 32, 20 (0: no patch) |
 * | background_mm | mm | > distance + 100 | 800 |
 * | background_albedo, background_contrast | - | 0..1 | 0.3, 0.1 |
 * | illumination | DN | 0..1000 | 250 (albedo 1 facing the light) |
 * | ambient | - | 0..1 | 0.35 (share of the illumination without shading) |
 * | light_mm | mm | 3-vector | 0, -150, 0 |
 * | gains | - | 0.1..10 per camera | 1, 0.9, 1.1, 0.95, 1.06 |
 * | offsets | DN | -50..50 per camera | 0, 3, -2, 1, -3 |
 * | vignetting | - | 0..0.9 | 0.15 |
 * | read_noise | DN | 0..50 | 1.0 |
 * | shot_noise | DN^2/DN | 0..1 | 0.02 |
 * | samples | per axis | 1..8 | 2 |
 * | edge_samples | per axis | 1..16 | 6 |
 * | seed | - | uint32 | 1 |
 * | board_poses | mm, deg | list | the 001 protocol, see default_board_poses() |
 * | view_interval_ns | ns | > 0 | 1e9 |
 * | threads | - | 0..64 | 0 (= hardware threads) |
 */
#pragma once

#include <laser3d/geometry/rig_model.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace laser3d {

enum class RigSceneMode { Face, Checkerboard };
const char *to_string(RigSceneMode mode);

/* What a ray hits, per pixel. */
enum RigSurface : uint8_t {
  kRigNothing = 0,    /* no hit (the ray misses everything: does not happen with the wall) */
  kRigBackground = 1, /* the wall */
  kRigHead = 2,       /* the face outside the scored region of interest */
  kRigFace = 3,       /* the face inside the region of interest, textured */
  kRigPatch = 4,      /* the untextured patch (inside the region of interest) */
  kRigBoard = 5,      /* the checkerboard (its margin included) */
};

/* A board pose in the reference frame: centre at (x, y, z) mm, turned by R_y(pan) R_x(tilt)
 * (board x/y along the reference camera's x/y when both are 0), facing the rig. */
struct RigBoardPose {
  double x_mm = 0, y_mm = 0, z_mm = 500;
  double tilt_deg = 0, pan_deg = 0;
  Eigen::Isometry3d board_to_reference() const;
};

struct RigSceneParams {
  RigSceneMode mode = RigSceneMode::Face;
  int width = 640, height = 480;
  /* the true rig at its calibrated size (640x480); synthetic_plus_rig(baseline, toe-in) */
  Rig rig;
  double baseline_mm = 75, toe_in_deg = 6; /* used by defaults() to build `rig` */

  double distance_mm = 405, offset_x_mm = 0, offset_y_mm = 0;
  Eigen::Vector3d velocity_mm_s = Eigen::Vector3d::Zero();
  double face_scale = 1;
  double texture_scale_mm = 3, texture_contrast = 0.25, face_albedo = 0.55;
  double patch_width_mm = 32, patch_height_mm = 20;
  double background_mm = 800, background_albedo = 0.3, background_contrast = 0.1;
  double illumination = 250, ambient = 0.35;
  Eigen::Vector3d light_mm{0, -150, 0};

  std::vector<double> gains{1.0, 0.9, 1.1, 0.95, 1.06};
  std::vector<double> offsets{0, 3, -2, 1, -3};
  double vignetting = 0.15, read_noise = 1.0, shot_noise = 0.02;
  int samples = 2, edge_samples = 6;
  uint32_t seed = 1;

  /* checkerboard mode: inner corners 8 x 6 = 9 x 7 squares of 20 mm (001 section 3.1) */
  int board_cols = 8, board_rows = 6;
  double board_square_mm = 20, board_margin_mm = 12;
  double board_white = 0.85, board_black = 0.1;
  std::vector<RigBoardPose> board_poses;
  int64_t view_interval_ns = 1000000000;

  int threads = 0;

  /* The defaults above with `rig` = synthetic_plus_rig(baseline_mm, toe_in_deg) and, in
   * checkerboard mode, board_poses = default_board_poses(). */
  static RigSceneParams defaults(RigSceneMode mode = RigSceneMode::Face);
  /* Throws std::invalid_argument naming the parameter and its range. */
  void validate() const;
};

/* 001's rig (see the top of this file), at 640x480. */
Rig synthetic_plus_rig(double baseline_mm = 75, double toe_in_deg = 6);
/* 001 section 3.6: 3 depths x 3 horizontal x 3 vertical positions, the board turned towards
 * the middle camera by 20-35 deg; the positions where every corner is seen by every camera of
 * `rig` (10 px from the image edges) at the given size. */
std::vector<RigBoardPose> default_board_poses(const Rig &rig, int width, int height,
                                              int cols = 8, int rows = 6, double square_mm = 20,
                                              double margin_mm = 12);

/* One rendered camera image. */
struct RigView {
  int camera = 0, width = 0, height = 0;
  int64_t time_ns = 0;
  int board_view = -1;           /* checkerboard mode: index into board_poses */
  std::vector<float> luma;       /* DN (8-bit scale), noise included, clipped to [0, 255] */
  std::vector<float> depth_mm;   /* z in this camera's frame at every pixel centre; NaN: none */
  std::vector<uint8_t> surface;  /* RigSurface at every pixel centre */
  std::vector<uint8_t> gray8() const;   /* round(luma) */
  std::vector<uint16_t> gray16() const; /* round(257 luma) */
};

/* Truth on a pinhole grid placed at camera `camera`'s pose (same centre and orientation). */
struct RigTruth {
  int width = 0, height = 0;
  std::vector<float> depth_mm;   /* z in the camera's frame; NaN: no hit */
  std::vector<uint8_t> surface;  /* RigSurface */
  std::vector<uint16_t> seen_by; /* bit j: the point is seen by camera j (unoccluded, inside
                                    its image with `margin_px`); the camera itself included */
};

/* A checkerboard corner's truth in one camera. */
struct RigCorner {
  int i = 0, j = 0;              /* column, row of the inner corner (OpenCV's order: row-major) */
  Eigen::Vector3d board_mm;      /* board frame, z = 0 */
  Eigen::Vector2d pixel;         /* distorted pixel in the camera */
};

/* A depth map scored against the truth on the same grid (what the tests and benchmarks report):
 * every figure per pixel, errors in mm (estimate - truth). The region of interest is the face
 * oval (kRigFace and kRigPatch pixels). A pixel is "occluded" when fewer than `min_views`
 * cameras (the reference included) see its surface point. */
struct DepthScore {
  size_t roi = 0, roi_valid = 0;        /* region-of-interest pixels, and those with a depth */
  size_t within_05 = 0, within_1 = 0, within_3 = 0, gross = 0; /* of roi_valid; gross > 10 mm */
  double rms_rest_mm = 0;               /* RMS error of the roi_valid pixels that are not gross */
  double mean_rest_mm = 0;              /* their mean error (bias) */
  size_t valid_total = 0, gross_total = 0; /* every pixel with a depth, and the gross ones */
  size_t patch = 0, patch_valid = 0, patch_wrong = 0;          /* untextured patch; wrong > 3 mm */
  size_t occluded = 0, occluded_valid = 0, occluded_wrong = 0; /* in the region of interest */
  size_t background = 0, background_valid = 0;                 /* wall pixels given a depth */

  double coverage() const { return roi ? double(roi_valid) / double(roi) : 0; }
  double share(size_t n) const { return roi_valid ? double(n) / double(roi_valid) : 0; }
};
/* depth_mm: width x height (the truth's grid), NaN or <= 0 = no depth. */
DepthScore score_depth_map(const float *depth_mm, const RigTruth &truth, int min_views = 3);

class RigScene {
 public:
  /* Throws std::invalid_argument (RigSceneParams::validate). */
  explicit RigScene(const RigSceneParams &params);
  ~RigScene();
  RigScene(const RigScene &) = delete;
  RigScene &operator=(const RigScene &) = delete;

  const RigSceneParams &params() const;
  /* The true rig scaled to the rendered size (what a perfect calibration would give). */
  const Rig &rig() const;
  int camera_count() const;

  /* Camera `camera`'s image at time_ns on the shared clock (plus the exact depth per pixel). */
  RigView render(int camera, int64_t time_ns) const;
  /* The exact scene along the pixel centres of `grid` (any CameraModel, e.g. the undistorted
   * reference: CameraModel::ideal) placed at camera `camera`'s pose. */
  RigTruth truth(int camera, int64_t time_ns, const CameraModel &grid, double margin_px = 0) const;

  /* Checkerboard mode. */
  int board_view_at(int64_t time_ns) const;
  Eigen::Isometry3d board_to_reference(int view) const;
  std::vector<RigCorner> corners(int camera, int view) const;

  /* Face mode: the subject's origin at time t (reference frame, mm), D(x, y) of the subject
   * frame (NaN outside the oval), and whether (x, y) is in the scored region of interest. */
  Eigen::Vector3d subject_origin(int64_t time_ns) const;
  double face_depth(double x_mm, double y_mm) const;
  bool in_region_of_interest(double x_mm, double y_mm) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace laser3d
