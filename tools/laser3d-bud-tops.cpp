// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* laser3d-bud-tops: the tops of the mushroom buds on a bottle (000's application: the thinning
 * robot needs their positions and heights) from a height map of heightmap.
 *
 *   laser3d-bud-tops --map scan.png --grid scan.yaml --picture tops.png --csv tops.csv
 *
 * The map is heightmap's 16-bit range image (PNG) with its sidecar YAML (z = z_offset +
 * value x z_scale mm, 0 = no data). A top is a cell that is the highest within --radius mm and
 * stands at least --prominence mm above everything in the ring between --radius and twice it
 * (so the flat bottle top and its rim are not tops); only cells at least --min-height mm high
 * count. Its position and height are refined by a least-squares paraboloid over the cells
 * within --fit-radius mm. The tops are printed highest first (x, y, z in the scan frame, mm),
 * optionally as CSV, and drawn on a picture of the map: false colour with a height bar in mm
 * (heightmap's preview-location layout), x and y axes in mm, the tops circled with their number
 * outside the circle and listed in a legend below. Files are written atomically. Exit status 1 on errors, 3 when no top is found.
 */
#include <laser3d/calibration/calib_file.h>
#include <laser3d/calibration/false_colour.h>
#include <laser3d/calibration/model_files.h>
#include <laser3d/geometry/line_models.h>

#include "tool_args.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

using namespace laser3d;

namespace {

void usage(FILE *out) {
  std::fprintf(out,
               "usage: laser3d-bud-tops --map MAP.png --grid MAP.yaml [options]\n"
               "  --radius MM        a top is the highest point within this distance (5)\n"
               "  --prominence MM    ...and this much above the ring out to twice the radius (1.5)\n"
               "  --min-height MM    ignore lower cells (20)\n"
               "  --fit-radius MM    paraboloid fit around each top (2)\n"
               "  --picture FILE     PNG of the map with the tops marked\n"
               "  --csv FILE         the tops as CSV (index,x_mm,y_mm,z_mm,prominence_mm)\n");
}

struct Top {
  double x, y, z, prominence;
  double column, row;
};

struct Options {
  std::string map_file, grid_file, picture, csv;
  double radius = 5, prominence = 1.5, min_height = 20, fit_radius = 2;
};

/* The map as heights in mm (NaN: no data), checked against its grid. */
cv::Mat read_heights(const std::string &map_file, const std::string &grid_file,
                     const HeightMapGrid &grid) {
  std::string error;
  const cv::Mat raw = read_image_file(map_file, cv::IMREAD_UNCHANGED, &error);
  if (raw.empty()) throw std::runtime_error(error);
  if (raw.type() != CV_16UC1)
    throw std::runtime_error(map_file + ": expected a 16-bit gray height map (heightmap ! pngenc)");
  if (raw.cols != grid.width || raw.rows != grid.height)
    throw std::runtime_error(map_file + " is " + std::to_string(raw.cols) + "x" +
                             std::to_string(raw.rows) + ", " + grid_file + " says " +
                             std::to_string(grid.width) + "x" + std::to_string(grid.height));
  cv::Mat z(raw.size(), CV_64F);
  for (int r = 0; r < raw.rows; ++r)
    for (int c = 0; c < raw.cols; ++c) {
      const uint16_t v = raw.at<uint16_t>(r, c);
      z.at<double>(r, c) = v ? grid.z_of_value(v) : std::nan("");
    }
  return z;
}

/* Whether cell (r, c) of height h is the highest within `rad` cells (ties go to the first cell
 * in scan order); *ring is the highest cell between rad and 2 rad (-inf: none). */
bool local_maximum(const cv::Mat &z, int r, int c, int rad, double *ring) {
  const double h = z.at<double>(r, c);
  *ring = -HUGE_VAL;
  for (int dr = -2 * rad; dr <= 2 * rad; ++dr)
    for (int dc = -2 * rad; dc <= 2 * rad; ++dc) {
      const int rr = r + dr, cc = c + dc;
      if (rr < 0 || cc < 0 || rr >= z.rows || cc >= z.cols) continue;
      const double d2 = double(dr * dr + dc * dc);
      if (d2 > 4.0 * rad * rad) continue;
      const double v = z.at<double>(rr, cc);
      if (!std::isfinite(v)) continue;
      if (d2 <= double(rad * rad)) {
        if (v > h || (v == h && (dr < 0 || (dr == 0 && dc < 0)))) return false;
      } else {
        *ring = std::max(*ring, v);
      }
    }
  return true;
}

/* The top refined by a least-squares paraboloid z = a + b u + c v + d u^2 + e u v + f v^2 over
 * the cells within `fit` cells (u, v in mm): kept when it is a maximum whose vertex lies within
 * the fit disc. */
void refine_top(const cv::Mat &z, const HeightMapGrid &grid, int r, int c, int fit, Top *t) {
  std::vector<Eigen::Matrix<double, 6, 1>> rows;
  std::vector<double> values;
  for (int dr = -fit; dr <= fit; ++dr)
    for (int dc = -fit; dc <= fit; ++dc) {
      const int rr = r + dr, cc = c + dc;
      if (rr < 0 || cc < 0 || rr >= z.rows || cc >= z.cols || dr * dr + dc * dc > fit * fit) continue;
      const double v = z.at<double>(rr, cc);
      if (!std::isfinite(v)) continue;
      const double u = dc * grid.pixel_mm, w = -dr * grid.pixel_mm; /* x right, y up */
      Eigen::Matrix<double, 6, 1> m;
      m << 1, u, w, u * u, u * w, w * w;
      rows.push_back(m);
      values.push_back(v);
    }
  if (rows.size() < 10) return;
  Eigen::MatrixXd a(rows.size(), 6);
  Eigen::VectorXd b(rows.size());
  for (size_t k = 0; k < rows.size(); ++k) {
    a.row(long(k)) = rows[k].transpose();
    b(long(k)) = values[k];
  }
  const Eigen::VectorXd p = a.colPivHouseholderQr().solve(b);
  Eigen::Matrix2d hess;
  hess << 2 * p(3), p(4), p(4), 2 * p(5);
  const Eigen::Vector2d grad(p(1), p(2));
  /* a maximum: negative definite; the vertex must stay within the fit disc */
  if (hess.determinant() > 0 && hess(0, 0) < 0) {
    const Eigen::Vector2d vertex = -hess.inverse() * grad;
    if (vertex.norm() <= fit * grid.pixel_mm) {
      t->x += vertex.x();
      t->y += vertex.y();
      t->z = p(0) + grad.dot(vertex) + 0.5 * vertex.dot(hess * vertex);
      t->column += vertex.x() / grid.pixel_mm;
      t->row -= vertex.y() / grid.pixel_mm;
    }
  }
}

/* Every top (header comment), highest first. */
std::vector<Top> find_tops(const cv::Mat &z, const HeightMapGrid &grid, const Options &o) {
  const int rad = std::max(1, int(std::lround(o.radius / grid.pixel_mm)));
  const int fit = std::max(1, int(std::lround(o.fit_radius / grid.pixel_mm)));
  std::vector<Top> tops;
  for (int r = 0; r < z.rows; ++r)
    for (int c = 0; c < z.cols; ++c) {
      const double h = z.at<double>(r, c);
      if (!(h >= o.min_height)) continue;
      double ring;
      if (!local_maximum(z, r, c, rad, &ring) || !std::isfinite(ring) || h - ring < o.prominence)
        continue;
      Top t{grid.x_of_column(c), grid.y_of_row(r), h, h - ring, double(c), double(r)};
      refine_top(z, grid, r, c, fit, &t);
      tops.push_back(t);
    }
  std::sort(tops.begin(), tops.end(), [](const Top &a, const Top &b) { return a.z > b.z; });
  return tops;
}

void write_csv(const std::string &csv, const std::vector<Top> &tops) {
  std::string error;
  const bool ok = write_file_atomically(
      csv,
      [&](FILE *f) {
        bool good = std::fprintf(f, "index,x_mm,y_mm,z_mm,prominence_mm\n") > 0;
        for (size_t i = 0; i < tops.size() && good; ++i)
          good = std::fprintf(f, "%zu,%.3f,%.3f,%.3f,%.3f\n", i + 1, tops[i].x, tops[i].y, tops[i].z,
                              tops[i].prominence) > 0;
        return good;
      },
      &error);
  if (!ok) throw std::runtime_error(error);
}

/* Round steps (1, 2, 5 x 10^k) giving about `count` ticks over the span. */
double axis_step(double span, int count) {
  const double raw = span / count, p = std::pow(10.0, std::floor(std::log10(raw)));
  return raw / p < 2 ? p : raw / p < 5 ? 2 * p : 5 * p;
}

/* The map in false colour with its height bar in mm (false_colour.h, as heightmap's preview),
 * x and y axes in mm of the scan frame, each top circled and numbered with the number outside
 * the circle, and a legend below listing every top (no label over the map's markers). */
void write_picture(const std::string &picture, const cv::Mat &z, const HeightMapGrid &grid,
                   const std::vector<Top> &tops, int rad) {
  const int scale = std::max(1, 600 / std::max(z.cols, z.rows));
  double lo = HUGE_VAL, hi = -HUGE_VAL;
  for (int r = 0; r < z.rows; ++r)
    for (int c = 0; c < z.cols; ++c)
      if (std::isfinite(z.at<double>(r, c))) {
        lo = std::min(lo, z.at<double>(r, c));
        hi = std::max(hi, z.at<double>(r, c));
      }
  if (!(hi > lo)) hi = lo + 1;
  /* heights as counts of 1/60000 of the range (0 = no data), enlarged by `scale` */
  const double step = (hi - lo) / 60000.0;
  cv::Mat counts(z.rows * scale, z.cols * scale, CV_16UC1, cv::Scalar(0));
  for (int r = 0; r < counts.rows; ++r)
    for (int c = 0; c < counts.cols; ++c) {
      const double h = z.at<double>(r / scale, c / scale);
      if (std::isfinite(h)) counts.at<uint16_t>(r, c) = uint16_t(1 + std::lround((h - lo) / step));
    }
  const FalseColourPicture map = false_colour_picture(counts, lo - step, step, lo, hi, "height, mm");
  const int left = 60, top = 10, below = 40, line = 18;
  const int legend = 24 + line * int(std::max<size_t>(tops.size(), 1));
  cv::Mat canvas(top + map.bgr.rows + below + legend, left + map.bgr.cols, CV_8UC3, cv::Scalar(0, 0, 0));
  map.bgr.copyTo(canvas(cv::Rect(left, top, map.bgr.cols, map.bgr.rows)));
  const cv::Scalar white(255, 255, 255);
  const auto text = [&](const std::string &t, cv::Point at, double size = 0.4) {
    cv::putText(canvas, t, at, cv::FONT_HERSHEY_SIMPLEX, size, white, 1, cv::LINE_AA);
  };
  /* axes: x along the bottom of the map, y along its left side, ticks at round mm */
  const int x0 = left, y0 = top, w = counts.cols, h = counts.rows;
  cv::line(canvas, {x0, y0 + h}, {x0 + w, y0 + h}, white, 1);
  cv::line(canvas, {x0 - 1, y0}, {x0 - 1, y0 + h}, white, 1);
  const double x_first = grid.x_of_column(-0.5), x_last = grid.x_of_column(z.cols - 0.5);
  const double xs = axis_step(x_last - x_first, 6);
  for (double v = std::ceil(x_first / xs) * xs; v <= x_last; v += xs) {
    const int px = x0 + int(std::lround((grid.column_of_x(v) + 0.5) * scale));
    cv::line(canvas, {px, y0 + h}, {px, y0 + h + 5}, white, 1);
    char label[32];
    std::snprintf(label, sizeof label, "%g", std::abs(v) < 1e-9 ? 0.0 : v);
    text(label, {px - 10, y0 + h + 18});
  }
  text("x, mm", {x0 + w - 40, y0 + h + 34});
  const double y_top = grid.y_of_row(-0.5), y_bottom = grid.y_of_row(z.rows - 0.5);
  const double ys = axis_step(y_top - y_bottom, 6);
  for (double v = std::ceil(y_bottom / ys) * ys; v <= y_top; v += ys) {
    const int py = y0 + int(std::lround((grid.row_of_y(v) + 0.5) * scale));
    cv::line(canvas, {x0 - 6, py}, {x0 - 1, py}, white, 1);
    char label[32];
    std::snprintf(label, sizeof label, "%g", std::abs(v) < 1e-9 ? 0.0 : v);
    text(label, {4, py + 4});
  }
  text("y, mm", {4, y0 + h + 34});
  /* the tops: a white circle of the search radius and its number outside it */
  const int radius_px = std::max(6, rad * scale);
  for (size_t i = 0; i < tops.size(); ++i) {
    const cv::Point centre(x0 + int(std::lround((tops[i].column + 0.5) * scale)),
                           y0 + int(std::lround((tops[i].row + 0.5) * scale)));
    cv::circle(canvas, centre, radius_px, white, 2, cv::LINE_AA);
    cv::circle(canvas, centre, 2, white, cv::FILLED);
    text(std::to_string(i + 1), centre + cv::Point(int(radius_px * 0.75) + 3, -int(radius_px * 0.75) - 3), 0.5);
  }
  /* the legend */
  int ly = top + map.bgr.rows + below + 14;
  const cv::Point mark(x0 + 8, ly - 4);
  cv::circle(canvas, mark, 6, white, 2, cv::LINE_AA);
  text("bud top (search radius), numbered:", {x0 + 20, ly});
  if (tops.empty()) text("none found", {x0 + 20, ly + line});
  for (size_t i = 0; i < tops.size(); ++i) {
    char row[128];
    std::snprintf(row, sizeof row, "%zu: x %.1f mm, y %.1f mm, height %.1f mm (%.1f above its surroundings)",
                  i + 1, tops[i].x, tops[i].y, tops[i].z, tops[i].prominence);
    text(row, {x0 + 20, ly + line * int(i + 1)});
  }
  save_png_atomically(canvas, picture);
}

}  // namespace

int main(int argc, char **argv) {
  Options o;
  tools::ArgParser args("laser3d-bud-tops", usage);
  args.text("--map", &o.map_file)
      .text("--grid", &o.grid_file)
      .number("--radius", &o.radius)
      .number("--prominence", &o.prominence)
      .number("--min-height", &o.min_height)
      .number("--fit-radius", &o.fit_radius)
      .text("--picture", &o.picture)
      .text("--csv", &o.csv);
  if (const auto status = args.parse(argc, argv)) return *status;
  if (o.map_file.empty() || o.grid_file.empty() || !(o.radius > 0) || !(o.fit_radius > 0))
    return args.usage_error("need --map and --grid, and a positive --radius and --fit-radius");
  try {
    const HeightMapGrid grid = load_height_map_grid(o.grid_file);
    const cv::Mat z = read_heights(o.map_file, o.grid_file, grid);
    const std::vector<Top> tops = find_tops(z, grid, o);
    std::printf("%zu bud top(s) (scan frame, mm):\n", tops.size());
    for (size_t i = 0; i < tops.size(); ++i)
      std::printf("  top %zu: x %8.2f  y %8.2f  height %7.2f  (%.1f above its surroundings)\n", i + 1,
                  tops[i].x, tops[i].y, tops[i].z, tops[i].prominence);
    if (!o.csv.empty()) write_csv(o.csv, tops);
    if (!o.picture.empty())
      write_picture(o.picture, z, grid, tops, std::max(1, int(std::lround(o.radius / grid.pixel_mm))));
    if (tops.empty()) return 3;
  } catch (const std::exception &e) {
    std::fprintf(stderr, "laser3d-bud-tops: %s\n", e.what());
    return 1;
  }
  return 0;
}
