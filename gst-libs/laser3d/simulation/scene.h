// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* gst-laser3d: synthetic laser scenes and their exact ground truth.
 *
 * laserscenesrc renders with this model, and the tests of every other element call the same
 * API with the same parameters (or with the parameters carried by the element's per-frame
 * `laserscene-truth` message / Laser3dSceneTruthMeta, see gst/scene_structure.h) to get the
 * exact stripe curve of a frame.
 *
 * Units: millimetres, degrees in parameters (radians only in the theta/fan fields of
 * StripePoint), pixels with OpenCV's convention (the centre of pixel (c, r) is at (c, r)),
 * image levels in DN of an 8-bit image (GRAY16_LE output is 257 x that scale).
 *
 * Scenes and frames
 * -----------------
 * pipe (002): camera frame = OpenCV axes (x right, y down, z along the optical axis). The cone
 *   laser is a ConeSensor (cone_model.h: apex(), axis(), generator(theta), eq. 3-5). The pipe
 *   frame: axis direction a = R_y(tilt_y) R_x(tilt_x) e_z through the camera-frame point
 *   (offset_x, offset_y, 0); x_p = R e_x, y_p = R e_y. A wall point has pipe angle
 *   phi = atan2(y_p, x_p) (from x_p toward y_p: clockwise on screen, like the image) and axial
 *   coordinate s = a . X_c + speed * t: s = 0 is the camera centre at t = 0, and the sensor
 *   moves toward +s (forward, into the pipe) at `speed`. Wall radius at (phi, s):
 *     r_wall = r_ellipse(phi - ovality_angle) - dent(phi, s)
 *   r_ellipse: semi-axes R (1 + ovality/2) (along ovality_angle) and R (1 - ovality/2), so
 *   (D_max - D_min) / (2 R) = ovality. dent = depth * g(arc) * h(s): raised cosines
 *   g = (1 + cos(2 pi arc / width)) / 2 for arc = R |phi - dent_angle| < width / 2 (0 outside),
 *   h likewise over `length` around `position` (h = 1 when length = 0). The lit curve is the
 *   first intersection of every cone generator with that wall (bracketed Newton; the dented or
 *   oval wall is not a quadric). The camera sees the whole wall (no occlusion inside a pipe);
 *   cone angles theta in the occluded sector (the camera wiring of 002 Fig. 7) are dark.
 *
 * conveyor (000): world frame x across the belt (along the laser line), y along the motion,
 *   z up from the belt (z = 0). Objects (boxes, slabs, bottles with buds) stand on the belt at
 *   (x, y + speed * t). The line laser is a light sheet from `origin`: the plane through it
 *   with normal R_x(tilt) e_y (tilt 0: the vertical plane y = origin.y); fan rays in that
 *   plane take the first hit (laser shadowing). A lit point is visible only when the segment
 *   from it to the camera centre meets no object (camera occlusion; this includes faces turned
 *   away). Camera pose: position, yaw about z (0: looking toward +y), pitch = depression below
 *   the horizontal, roll about the optical axis; yaw = roll = 0 is a camera pitched about the
 *   x axis only, for which 000's model Z = f(x_offset), Y = ratio(x_offset) y_offset (eq. 1-3)
 *   is exact after undistortion.
 *
 * plane: a flat target whose pose is given in the camera frame (centre at
 *   (offset_x, offset_y, distance), rotated R_y(tilt_y) R_x(tilt_x); board x/y along camera
 *   x/y when untilted), optionally a checkerboard, lit by the cone (rings, 002 III.C), by the
 *   conveyor rig's line laser (the sheet expressed in the camera frame through the conveyor
 *   camera pose) or unlit. A list of poses is cycled frame by frame.
 *
 * Image model (all scenes): every stripe curve is a dense polyline of exactly projected 3D
 * points; a pixel's laser level is peak * albedo * the Gaussian (sigma px) of its perpendicular
 * distance to the polyline, averaged exactly over the pixel square (erf), with Gaussian
 * fall-off past the ends of an open curve. Then: speckle (multiplicative on the laser light,
 * correlated over ~1 px), ambient light * surface albedo (area-integrated exactly over each
 * pixel) with a linear gradient, blurred by the lens (Gaussian `blur_px`), the
 * undiffracted 0th-order spot of the cone (a Gaussian where the cone axis meets the wall or
 * target, 002 I-C.2/III.A) with a stray-light glow around it, sensor noise, clipping at the
 * saturation level. Random fields are a counter-based hash of (seed, frame index, pixel): the
 * same seed gives bit-identical frames whatever was rendered before.
 */
#pragma once

#include <laser3d/geometry/camera_model.h>
#include <laser3d/geometry/cone_model.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace laser3d {

enum class SceneKind { Pipe, Conveyor, Plane };
const char *to_string(SceneKind kind);
std::optional<SceneKind> scene_kind_from_string(const std::string &name);

/* ---------------------------------------------------------------------------------------------
 * Parameters */

/* Image formation. Levels are DN of an 8-bit image. */
struct ImageModel {
  double stripe_sigma_px = 1.5;  /* Gaussian cross-section of the stripe, perpendicular, px */
  double peak_level = 200;       /* stripe centre level on albedo 1, before clipping, DN */
  double saturation = 255;       /* clip level (full scale), DN; peak > saturation = flat top */
  double ambient = 4;            /* ambient light on albedo 1 at the image centre, DN */
  double ambient_gradient_x = 0; /* ambient change from the left to the right edge, DN */
  double ambient_gradient_y = 0; /* ambient change from the top to the bottom edge, DN */
  double blur_px = 1.0;          /* lens blur (Gaussian sigma, px) of the lit surfaces; the
                                    stripe's own sigma already includes the optics */
  double speckle = 0.1;          /* relative standard deviation of the laser speckle */
  double noise_sigma = 1.0;      /* sensor noise standard deviation, DN */
  double spot_level = 0;         /* peak of the cone's undiffracted spot, DN (0: none) */
  double spot_sigma_px = 2.5;    /* its Gaussian radius, px */
  double glow_level = 0;         /* stray-light glow around the spot, DN at its centre */
  double glow_radius_px = 80;    /* half-level radius of the glow, px: glow / (1 + (r/R)^2) */
  uint32_t seed = 0;             /* random generator seed */
};

/* Cone angles blocked inside the sensor (002 Fig. 7: the camera wiring). theta in the
 * projector frame (eq. 4), sector [start, start + width), degrees; width 0: none. */
struct ConeOcclusion {
  double start_deg = 0;
  double width_deg = 0;
  bool blocks(double theta_rad) const;
};

struct PipeDent {
  double depth_mm = 0;    /* inward depth at the centre; 0: no dent */
  double angle_deg = 90;  /* centre angle phi around the pipe axis (pipe frame) */
  double width_mm = 20;   /* full width along the wall (arc length) */
  double length_mm = 0;   /* full axial length; 0: the dent runs along the whole pipe */
  double position_mm = 0; /* axial centre s (only used when length > 0) */
};

/* A stretch of the pipe [start, end) along s where the ovality and its direction replace the
 * pipe's own (a deformed length of an otherwise round pipe). With taper 0 the step is abrupt at
 * both ends (a step in the wall of up to ovality x R / 2); otherwise the ovality goes from the
 * pipe's own to the stretch's over `taper` inside each end, as a raised cosine (a smooth
 * deformation, as a real one is; the direction is the stretch's throughout). */
struct OvalStretch {
  double ovality = 0;     /* (D_max - D_min) / D_nominal inside the stretch, [0, 0.5] */
  double angle_deg = 0;   /* direction phi of D_max inside the stretch */
  double start_mm = 0;    /* axial start s (inclusive) */
  double end_mm = 0;      /* axial end s (exclusive), > start */
  double taper_mm = 0;    /* length of each end's transition, [0, (end - start) / 2] */
};

struct PipeParams {
  double radius_mm = 59;                /* nominal inner radius (002's 118 mm test pipe) */
  double offset_x_mm = 0, offset_y_mm = 0; /* pipe axis through (offset_x, offset_y, 0) */
  double tilt_x_deg = 0, tilt_y_deg = 0;   /* pipe axis = R_y(tilt_y) R_x(tilt_x) e_z */
  double ovality = 0;                   /* (D_max - D_min) / D_nominal, [0, 0.5] */
  double ovality_angle_deg = 0;         /* direction phi of D_max */
  PipeDent dent;                        /* the dent of the element's dent-* properties */
  double albedo = 0.8;                  /* wall reflectance (stripe level and ambient) */
};

/* A run along the pipe (the scene file's `dents` and `oval-stretches` lists): more dents, each
 * added to the wall like PipeParams::dent, and stretches of other ovality at known positions. */
struct PipeRun {
  std::vector<PipeDent> dents;
  std::vector<OvalStretch> oval_stretches;
};

enum class ObjectType { Box, Slab, Bottle };
const char *to_string(ObjectType type);
std::optional<ObjectType> object_type_from_string(const std::string &name);

/* A bud on a bottle top (000's mushroom buds): the upper half of an ellipsoid with horizontal
 * semi-axes radius and vertical semi-axis height, centred on the bottle's top surface at
 * (dx, dy) from the bottle axis. Its top is at bottle height + height. */
struct Bud {
  double dx_mm = 0, dy_mm = 0;
  double radius_mm = 12;
  double height_mm = 15;
};

struct ConveyorObject {
  ObjectType type = ObjectType::Box;
  double x_mm = 0, y_mm = 0;     /* centre on the belt at t = 0 (world frame) */
  double length_mm = 60;         /* box/slab: along y (before yaw) */
  double width_mm = 40;          /* box/slab: along x (before yaw) */
  double height_mm = 30;         /* top above the belt (bottle: its flat top, buds excluded) */
  double yaw_deg = 0;            /* box/slab: rotation about z */
  double radius_mm = 35;         /* bottle */
  std::vector<Bud> buds;         /* bottle */
  double albedo = 0.9;
  /* Highest surface point above world (x, y) when the object has moved by dy_mm along y
   * (dy = speed * t); nullopt when (x, y) is not under it. */
  std::optional<double> height_at(double x_mm, double y_mm, double dy_mm) const;
};

struct LineLaser {
  Eigen::Vector3d origin_mm{0, 0, 400}; /* fan origin, world */
  double tilt_deg = 0;                  /* sheet normal R_x(tilt) e_y */
  double fan_half_angle_deg = 45;       /* fan rays within +-this of the sheet's downward line */
  Eigen::Vector3d normal() const;       /* unit sheet normal, world */
  Eigen::Vector3d ray(double fan_rad) const; /* unit fan ray direction, world */
};

struct CameraPose {
  Eigen::Vector3d position_mm{0, -220, 350};
  double yaw_deg = 0, pitch_deg = 0, roll_deg = 0;
  /* The conveyor presets: `left` upstream of the sheet (y < 0) looking toward +y, `right`
   * downstream (y > 0) looking back, both pitched about x only at the line near z = 40 mm. */
  static CameraPose conveyor_left();
  static CameraPose conveyor_right();
  /* `oblique`: upstream and 200 mm to the side (x = 200), turned toward the belt's centre line,
   * so that it looks across the objects' x faces: those facing +x toward it, those facing -x
   * away (the part edges of issue 14: camera shadows, two stripes in one line). */
  static CameraPose conveyor_oblique();
  Eigen::Isometry3d camera_to_world() const;
  Eigen::Isometry3d world_to_camera() const { return camera_to_world().inverse(); }
  /* "x,y,z,yaw,pitch,roll" (mm, deg); nullopt if malformed */
  static std::optional<CameraPose> parse(const std::string &text);
  std::string to_text() const;
};

enum class ConveyorPreset { Mixed, Blocks, Bottle, Slabs, Empty, Edges };
const char *to_string(ConveyorPreset preset);

struct ConveyorParams {
  std::vector<ConveyorObject> objects;
  LineLaser laser;
  CameraPose camera = CameraPose::conveyor_left();
  double belt_albedo = 0.5;
  static std::vector<ConveyorObject> preset(ConveyorPreset preset);
};

enum class PlaneLaser { None, Cone, Line };
const char *to_string(PlaneLaser laser);
std::optional<PlaneLaser> plane_laser_from_string(const std::string &name);

struct PlanePose {
  double distance_mm = 300;              /* target centre z in the camera frame */
  double tilt_x_deg = 0, tilt_y_deg = 0; /* R_y(tilt_y) R_x(tilt_x) */
  double offset_x_mm = 0, offset_y_mm = 0;
  Eigen::Isometry3d board_to_camera() const;
  /* "distance,tilt_x,tilt_y[,offset_x,offset_y]" poses separated by ';' */
  static std::optional<std::vector<PlanePose>> parse_list(const std::string &text);
  static std::string to_text(const std::vector<PlanePose> &poses);
};

/* A checkerboard of cols x rows inner corners ((cols + 1) x (rows + 1) squares), centred on
 * the target, with a white margin; outside the board the target is dark (background albedo). */
struct Checkerboard {
  int cols = 0, rows = 0; /* inner corners; 0: a plain target (infinite plane) */
  double square_mm = 20;
  double margin_mm = 15;
  double white_albedo = 0.85, black_albedo = 0.12;
  bool enabled() const { return cols > 0 && rows > 0; }
  double width_mm() const { return (cols + 1) * square_mm + 2 * margin_mm; }
  double height_mm() const { return (rows + 1) * square_mm + 2 * margin_mm; }
  /* Inner corner (i, j), i < cols, j < rows, in board coordinates (z = 0). */
  Eigen::Vector2d corner(int i, int j) const;
};

struct PlaneParams {
  std::vector<PlanePose> poses{PlanePose{}};
  PlaneLaser laser = PlaneLaser::Cone;
  Checkerboard board;
  double albedo = 0.8;            /* plain target */
  double background_albedo = 0.03; /* beyond a finite (checkerboard) target */
};

/* Everything that defines a scene. `camera` is given at its calibrated size and scaled to
 * the rendered size with CameraModel::scaled_to. Every scalar member has one row (key, unit,
 * range, default) in scene_parameters.h: add a row with a new member. */
struct SceneParams {
  SceneKind kind = SceneKind::Pipe;
  CameraModel camera;     /* defaults(): pirate_camera() or conveyor_camera() */
  ConeSensor cone = ConeSensor::pirate_aligned();
  ConeOcclusion occlusion;
  PipeParams pipe;
  PipeRun pipe_run;
  ConveyorParams conveyor;
  PlaneParams plane;
  ImageModel image;
  double speed_mm_s = 0;  /* pipe: sensor along the pipe; conveyor: objects along +y */

  /* The element's defaults for a scene kind: conveyor with the Mixed preset at 50 mm/s; plane
   * with one pose at 300 mm lit by the cone; ambient pipe 4, conveyor 12, plane 12 (the
   * element's ambient=-1 gives 160 when a checkerboard is enabled; set image.ambient here). */
  static SceneParams defaults(SceneKind kind);
  /* Whether the scene's camera is the conveyor rig's (conveyor, plane lit by the line). */
  bool uses_conveyor_rig() const;

  /* Merges a scene file (cv::FileStorage YAML/XML, see docs/elements/laserscenesrc.md):
   * keys present replace the current values, absent keys keep them. Throws CalibrationError
   * naming the file and the key. */
  void load_scene_file(const std::string &path);
  /* Checks consistency (apex inside the pipe, positive sizes, ...); throws
   * std::invalid_argument with a one-line reason. */
  void validate() const;

  /* Pipe: pipe.dent (when deeper than 0) followed by pipe_run.dents. */
  std::vector<PipeDent> pipe_dents() const;
  /* Pipe: the ovality and its direction (deg) in effect at axial position s: the oval stretch
   * holding s, else the pipe's own. */
  double pipe_ovality_at(double s_mm, double *angle_deg = nullptr) const;
  /* Pipe: total inward dent depth at (phi, s), mm (>= 0): the sum of every dent's raised cosines. */
  double pipe_dent_depth_at(double phi_rad, double s_mm) const;
};

/* The default cameras, equal to pipelines/calib/pirate-camera-640x480.yaml and
 * pipelines/calib/conveyor-camera-640x480.yaml: 002 Table I (f = 375.5 px at 640x480) with a
 * realistic barrel distortion; the conveyor webcam (f = 560 px at 640x480). */
CameraModel pirate_camera();
CameraModel conveyor_camera();

/* ---------------------------------------------------------------------------------------------
 * Ground truth */

struct StripePoint {
  Eigen::Vector2d pixel;        /* distorted image position, px (what the camera records) */
  Eigen::Vector2d ideal_pixel;  /* the same point in the ideal pinhole image, px */
  Eigen::Vector3d camera_point; /* mm, camera frame */
  Eigen::Vector3d scene_point;  /* mm: pipe frame (x_p, y_p, s) / world / board frame */
  double theta_rad = 0;         /* cone angle of eq. 4 (pipe, plane-cone) or fan angle (line) */
  double wall_angle_rad = 0;    /* pipe: phi of the wall point */
  double wall_radius_mm = 0;    /* pipe: distance from the pipe axis (ovality and dent incl.) */
  double deviation_mm = 0;      /* pipe: wall_radius - nominal radius (negative inward) */
  double height_mm = 0;         /* conveyor: z above the belt */
  int object = -1;              /* conveyor: object index, -1 = belt */
  int face = 0;                 /* conveyor: face of the object (internal id) */
  double level = 0;             /* stripe peak here before clipping: peak_level * albedo, DN */
};

struct StripeCurve {
  std::vector<StripePoint> points; /* image spacing <= 0.75 px, in parameter order */
  bool closed = false;             /* the last point joins the first (a full ring) */
};

struct CheckerCorner {
  int i = 0, j = 0;
  Eigen::Vector3d board_point;  /* mm, z = 0 */
  Eigen::Vector3d camera_point; /* mm */
  Eigen::Vector2d pixel;        /* distorted, px */
};

/* Pipe: the truth of the lit ring of a frame (the `ring-*` fields of laserscenesrc's truth). */
struct RingTruth {
  bool lit = false;              /* the frame has a visible ring */
  double position_mm = 0;        /* mean axial coordinate s of the lit wall points (chainage) */
  double ovality = 0;            /* PipeParams::ovality_at(position) */
  double ovality_angle_deg = 0;
  double deepest_dent_mm = 0;    /* largest dent depth over the lit points (>= 0) */
  double deepest_dent_angle_deg = 0; /* pipe angle phi of that point, deg in [0, 360) */
};

struct FrameTruth {
  uint64_t frame = 0;
  double time_s = 0;
  int pose_index = 0;                 /* plane: index into PlaneParams::poses */
  std::vector<StripeCurve> curves;    /* what the camera sees */
  std::vector<StripeCurve> hidden;    /* conveyor: lit but occluded from this camera */
  std::optional<Eigen::Vector2d> spot_pixel; /* cone: the undiffracted spot, px */
  std::optional<Eigen::Vector3d> spot_point; /* cone: where it hits (camera frame); none: far */
  std::vector<ConveyorObject> objects;       /* conveyor: objects at time_s (y moved) */
  std::vector<CheckerCorner> corners;        /* plane with a checkerboard */
  RingTruth ring;                            /* pipe */
  Eigen::Isometry3d world_to_camera = Eigen::Isometry3d::Identity(); /* conveyor rig */
  Eigen::Isometry3d board_to_camera = Eigen::Isometry3d::Identity(); /* plane */
  size_t point_count() const;
};

/* Output formats of laserscenesrc. */
enum class SceneFormat { Gray8, Gray16, Yuy2 };

/* A scene bound to an output size. Immutable after construction and safe to share between
 * threads. */
class Scene {
 public:
  /* Throws std::invalid_argument (SceneParams::validate). */
  Scene(const SceneParams &params, int width, int height);
  ~Scene();
  Scene(const Scene &) = delete;
  Scene &operator=(const Scene &) = delete;

  const SceneParams &params() const;
  const CameraModel &camera() const; /* scaled to width x height */
  int width() const;
  int height() const;

  /* Exact stripe curves and scene state of a frame shown at scene time t. */
  FrameTruth truth(uint64_t frame, double time_s) const;

  /* Renders the frame into `luma` (width x height floats, `stride` floats per row), DN,
   * clipped to [0, saturation]. Fills *truth when given (the curves it rendered). */
  void render(uint64_t frame, double time_s, float *luma, size_t stride,
              FrameTruth *truth = nullptr) const;

  /* --- point queries for other elements' tests --- */
  /* Pipe: the wall radius at pipe angle phi (rad) and axial coordinate s (mm). */
  double pipe_wall_radius(double phi_rad, double s_mm) const;
  /* Pipe: where the cone generator theta meets the wall at time t (nullopt: it never does,
   * or the point cannot be projected). Ignores the occluded sector. */
  std::optional<StripePoint> pipe_point(double theta_rad, double time_s) const;
  /* Pipe: camera-frame pose of the pipe frame at time t (x_p, y_p, s - speed t). */
  Eigen::Isometry3d pipe_to_camera(double time_s) const;
  /* Conveyor: top surface height at world (x, y) at time t (0: bare belt). */
  double conveyor_height_at(double x_mm, double y_mm, double time_s) const;
  /* Projection with the scaled camera (nullopt behind the camera or outside the range where
   * the distortion model is one-to-one). */
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d &camera_point) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/* Converts rendered luma (DN floats) to an output frame: GRAY8 = round(L), GRAY16_LE =
 * round(257 L) (full 16-bit precision of the same luma), YUY2 = Y round(L) with U = V = 128.
 * `dst_stride` in bytes. Values are clamped to the format's range. */
void quantize_luma(const float *luma, size_t luma_stride, int width, int height,
                   SceneFormat format, uint8_t *dst, size_t dst_stride);

}  // namespace laser3d
