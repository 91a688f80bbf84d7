#include "calib/edge_alignment.h"

#include <ceres/ceres.h>
#include <ceres/cubic_interpolation.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "calib/error.h"
#include "calib/option_checks.h"
#include "calib/solver_options.h"

namespace hdc::calib {
namespace {

using DistanceGrid = ceres::Grid2D<float, 1>;
using DistanceInterpolator = ceres::BiCubicInterpolator<DistanceGrid>;

// Distance from a moving edge pixel, mapped by the offset model, to the nearest RGB edge.
struct EdgeDistanceResidual {
  EdgeDistanceResidual(const DistanceInterpolator& field, double x, double y, double cx, double cy)
      : field_(field), x_(x), y_(y), cx_(cx), cy_(cy) {}

  template <typename T>
  bool operator()(const T* offset, const T* scale_minus_one, T* residual) const {
    const T s = T(1.0) + scale_minus_one[0];
    const T u = T(cx_) + s * T(x_ - cx_) + offset[0];
    const T v = T(cy_) + s * T(y_ - cy_) + offset[1];
    field_.Evaluate(v, u, residual);
    return true;
  }

  const DistanceInterpolator& field_;
  double x_, y_, cx_, cy_;
};

double rms_distance(const cv::Mat& field, const std::vector<cv::Point2d>& points, double dx,
                    double dy, double scale, double cx, double cy, double match_px,
                    double* matched_share) {
  const DistanceGrid grid(field.ptr<float>(0), 0, field.rows, 0, field.cols);
  const DistanceInterpolator interp(grid);
  double sum = 0.0;
  int matched = 0;
  for (const auto& p : points) {
    double d;
    interp.Evaluate(cy + scale * (p.y - cy) + dy, cx + scale * (p.x - cx) + dx, &d);
    sum += d * d;
    if (std::abs(d) <= match_px) ++matched;
  }
  if (matched_share) *matched_share = points.empty() ? 0.0 : double(matched) / points.size();
  return points.empty() ? 0.0 : std::sqrt(sum / points.size());
}

// Distance from every pixel to the nearest reference edge, as the distance to a short segment
// (along the edge) through that edge's sub-pixel point; capped at `truncation`.
cv::Mat distance_field(const cv::Size& size, const std::vector<EdgePoint>& points,
                       double truncation) {
  cv::Mat not_edge(size, CV_8UC1, cv::Scalar(255));
  for (const auto& p : points) not_edge.at<unsigned char>(p.py, p.px) = 0;
  // Label of the nearest edge pixel for every pixel (each edge pixel has its own label).
  cv::Mat approx, labels;
  cv::distanceTransform(not_edge, approx, labels, cv::DIST_L2, cv::DIST_MASK_5,
                        cv::DIST_LABEL_PIXEL);
  double max_label = 0.0;
  cv::minMaxLoc(labels, nullptr, &max_label);
  std::vector<int> point_of_label(static_cast<std::size_t>(max_label) + 1, -1);
  for (std::size_t i = 0; i < points.size(); ++i) {
    point_of_label[labels.at<int>(points[i].py, points[i].px)] = static_cast<int>(i);
  }
  constexpr double kHalfSegment = 0.75;  // edge pixels stand for short pieces of the edge line
  cv::Mat field(size, CV_32FC1);
  for (int y = 0; y < size.height; ++y) {
    const int* label = labels.ptr<int>(y);
    float* out = field.ptr<float>(y);
    for (int x = 0; x < size.width; ++x) {
      const int i = point_of_label[label[x]];
      if (i < 0) {
        out[x] = static_cast<float>(truncation);
        continue;
      }
      const EdgePoint& p = points[i];
      const double rx = x - p.x, ry = y - p.y;
      const double across = rx * p.nx + ry * p.ny;
      const double along = std::max(0.0, std::abs(-rx * p.ny + ry * p.nx) - kHalfSegment);
      out[x] = static_cast<float>(std::min(truncation, std::hypot(across, along)));
    }
  }
  return field;
}

// Sum of the squared truncated distances of the points moved by an integer offset;
// a point moved off the field costs the truncation.
double grid_cost(const cv::Mat& field, const std::vector<cv::Point2d>& points, int dx, int dy,
                 double truncation) {
  double cost = 0.0;
  for (const auto& p : points) {
    const int x = static_cast<int>(std::lround(p.x)) + dx;
    const int y = static_cast<int>(std::lround(p.y)) + dy;
    const double d = x >= 0 && y >= 0 && x < field.cols && y < field.rows
                         ? static_cast<double>(field.at<float>(y, x))
                         : truncation;
    cost += d * d;
  }
  return cost;
}

struct GridSearch {
  int dx = 0, dy = 0;        // the best integer offset
  bool bracketed = false;    // the best lies inside the searched region, not on its border
  int limit = 0;             // the cost map covers [-limit, limit]^2 ...
  std::vector<double> cost;  // ... row-major, NaN where not searched
  double at(int x, int y) const {
    return cost[static_cast<std::size_t>(y + limit) * (2 * limit + 1) + (x + limit)];
  }
};

// Integer grid search over [-r, r]^2; where the best lies on the window's border, the window is
// re-centred on it and searched again, out to max_search_radius_px (a minimum on the border is
// no minimum: the cost may fall further outside).
GridSearch grid_search(const cv::Mat& field, const std::vector<cv::Point2d>& points,
                       const EdgeAlignmentOptions& options) {
  const int r = options.search_radius_px;
  GridSearch g;
  g.limit = options.max_search_radius_px;
  const int limit = g.limit;
  const int side = 2 * limit + 1;
  g.cost.assign(static_cast<std::size_t>(side) * side, std::numeric_limits<double>::quiet_NaN());
  auto at = [&](int dx, int dy) -> double& {
    return g.cost[static_cast<std::size_t>(dy + limit) * side + (dx + limit)];
  };
  int cx = 0, cy = 0;
  for (;;) {
    for (int dy = std::max(cy - r, -limit); dy <= std::min(cy + r, limit); ++dy) {
      for (int dx = std::max(cx - r, -limit); dx <= std::min(cx + r, limit); ++dx) {
        double& c = at(dx, dy);
        if (std::isnan(c)) c = grid_cost(field, points, dx, dy, options.truncation_px);
      }
    }
    // Best over everything searched so far (ties: the offset nearest zero).
    double best = std::numeric_limits<double>::infinity();
    int best_dx = 0, best_dy = 0;
    for (int dy = -limit; dy <= limit; ++dy) {
      for (int dx = -limit; dx <= limit; ++dx) {
        const double c = at(dx, dy);
        if (std::isnan(c)) continue;
        if (c < best - 1e-9 || (std::abs(c - best) <= 1e-9 &&
                                dx * dx + dy * dy < best_dx * best_dx + best_dy * best_dy)) {
          best = c;
          best_dx = dx;
          best_dy = dy;
        }
      }
    }
    g.dx = best_dx;
    g.dy = best_dy;
    // Bracketed: all eight neighbours searched (and inside the range).
    bool inside = std::abs(best_dx) < limit && std::abs(best_dy) < limit;
    for (int ny = best_dy - 1; inside && ny <= best_dy + 1; ++ny) {
      for (int nx = best_dx - 1; inside && nx <= best_dx + 1; ++nx) {
        inside = !std::isnan(at(nx, ny));
      }
    }
    if (inside) {
      g.bracketed = true;
      break;
    }
    if (std::abs(best_dx) >= limit || std::abs(best_dy) >= limit) break;
    cx = best_dx;
    cy = best_dy;
  }
  return g;
}

// Where the offset along some direction is fixed by the matched points of one straight line
// alone. Such a line fits any parallel texture edge as well as its own (a table's checker lines),
// and where the colour image does not show the boundary itself it fits the texture: the other
// matched edges (a box's sides) slide along themselves and do not object. For each straight line
// through the matched points, the matched points off it must still hold a share of the
// information sum(n n^T) along every direction. The normals here are the contour's own (a line
// fitted through the neighbouring edge points): the gradient directions of a depth step are
// those of its pixel staircase, up to 45 deg off.
struct LineSupport {
  bool single = false;            // some direction is fixed by one line's points only
  double share = 1.0;             // min over lines of lambda_min(rest) / lambda_max(all)
  cv::Point2d observed{1, 0};     // where single: the direction the rest fixes ...
  cv::Point2d line_normal{0, 1};  // ... and the normal of the line that alone fixes the other
  int line_points = 0;
  // The distinct straight lines through the matched points (indices into the points), largest
  // first, each holding at least kMinLineShare of the matched points.
  std::vector<std::vector<std::size_t>> lines;
};

// Eigenvalues of [[a, b], [b, c]], ascending; v: the unit eigenvector of the smaller.
void eigen_2x2(double a, double b, double c, double* lo, double* hi, cv::Point2d* v) {
  const double mean = 0.5 * (a + c), radius = std::hypot(0.5 * (a - c), b);
  *lo = mean - radius;
  *hi = mean + radius;
  const cv::Point2d e = std::abs(b) > 1e-12 ? cv::Point2d(b, *lo - a)
                                            : (a <= c ? cv::Point2d(1, 0) : cv::Point2d(0, 1));
  const double len = std::hypot(e.x, e.y);
  *v = len > 0.0 ? e / len : cv::Point2d(1, 0);
}

LineSupport line_support(const std::vector<cv::Point2d>& points, const cv::Size& size,
                         const cv::Mat& field, double dx, double dy, double scale, double cx,
                         double cy, double match_px, double min_share) {
  constexpr int kNeighbourhood = 5;      // px: the contour's direction from the points this close
  constexpr double kLineDistance = 1.5;  // px from the line
  const double cos_limit = std::cos(20.0 * CV_PI / 180.0);
  const DistanceGrid grid(field.ptr<float>(0), 0, field.rows, 0, field.cols);
  const DistanceInterpolator interp(grid);
  cv::Mat index(size, CV_32SC1, cv::Scalar(-1));
  for (std::size_t i = 0; i < points.size(); ++i) {
    const int x = std::clamp(static_cast<int>(std::lround(points[i].x)), 0, size.width - 1);
    const int y = std::clamp(static_cast<int>(std::lround(points[i].y)), 0, size.height - 1);
    index.at<int>(y, x) = static_cast<int>(i);
  }
  std::vector<std::size_t> matched;
  std::vector<cv::Point2d> normal;  // of the matched points, from their neighbourhood
  for (std::size_t i = 0; i < points.size(); ++i) {
    double d;
    interp.Evaluate(cy + scale * (points[i].y - cy) + dy, cx + scale * (points[i].x - cx) + dx, &d);
    if (std::abs(d) > match_px) continue;
    const int x0 = static_cast<int>(std::lround(points[i].x));
    const int y0 = static_cast<int>(std::lround(points[i].y));
    double sxx = 0, sxy = 0, syy = 0;
    int n = 0;
    for (int y = std::max(y0 - kNeighbourhood, 0);
         y <= std::min(y0 + kNeighbourhood, size.height - 1); ++y) {
      for (int x = std::max(x0 - kNeighbourhood, 0);
           x <= std::min(x0 + kNeighbourhood, size.width - 1); ++x) {
        const int j = index.at<int>(y, x);
        if (j < 0) continue;
        const cv::Point2d r = points[static_cast<std::size_t>(j)] - points[i];
        if (r.dot(r) > kNeighbourhood * kNeighbourhood) continue;
        sxx += r.x * r.x;
        sxy += r.x * r.y;
        syy += r.y * r.y;
        ++n;
      }
    }
    if (n < 3) continue;  // an isolated point says nothing about a direction
    double lo, hi;
    cv::Point2d v;
    eigen_2x2(sxx, sxy, syy, &lo, &hi, &v);  // v: across the contour
    matched.push_back(i);
    normal.push_back(v);
  }
  LineSupport out;
  if (matched.size() < 3) return out;
  double a = 0, b = 0, c = 0;
  for (const auto& n : normal) {
    a += n.x * n.x;
    b += n.x * n.y;
    c += n.y * n.y;
  }
  double lo, hi;
  cv::Point2d weak;
  eigen_2x2(a, b, c, &lo, &hi, &weak);
  if (!(hi > 0.0)) return out;
  // Candidate lines through a spread of the matched points (a few hundred suffice).
  constexpr double kMinLineShare = 0.05;
  std::vector<std::pair<std::size_t, std::vector<std::size_t>>> candidates;  // (size, points)
  const std::size_t step = std::max<std::size_t>(1, matched.size() / 300);
  for (std::size_t k = 0; k < matched.size(); k += step) {
    const cv::Point2d& p0 = points[matched[k]];
    const cv::Point2d& n0 = normal[k];
    double ra = a, rb = b, rc = c;
    int count = 0;
    std::vector<std::size_t> on_line;
    for (std::size_t m = 0; m < matched.size(); ++m) {
      const cv::Point2d& n = normal[m];
      if (std::abs(n.dot(n0)) >= cos_limit &&
          std::abs((points[matched[m]] - p0).dot(n0)) <= kLineDistance) {
        ra -= n.x * n.x;
        rb -= n.x * n.y;
        rc -= n.y * n.y;
        ++count;
        on_line.push_back(matched[m]);
      }
    }
    if (count >= kMinLineShare * static_cast<double>(matched.size())) {
      candidates.emplace_back(on_line.size(), std::move(on_line));
    }
    double rest_lo, rest_hi;
    cv::Point2d rest_weak;
    eigen_2x2(ra, rb, rc, &rest_lo, &rest_hi, &rest_weak);
    const double share = std::max(rest_lo, 0.0) / hi;
    if (share < out.share) {
      out.share = share;
      out.observed = cv::Point2d(-rest_weak.y, rest_weak.x);
      out.line_normal = n0;
      out.line_points = count;
    }
  }
  out.single = out.share < min_share;
  // Distinct lines, largest first: a candidate sharing most of its points with a larger one is
  // the same line seen from another seed.
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const auto& x, const auto& y) { return x.first > y.first; });
  std::vector<char> taken(points.size(), 0);
  for (auto& [size, members] : candidates) {
    std::size_t already = 0;
    for (std::size_t i : members) already += taken[i];
    if (2 * already > size) continue;
    for (std::size_t i : members) taken[i] = 1;
    out.lines.push_back(std::move(members));
  }
  return out;
}

std::string two_decimals(double v) {
  std::ostringstream s;
  s.precision(2);
  s << std::fixed << v;
  return s.str();
}

}  // namespace

std::string EdgeAlignmentOptions::invalid_reason() const {
  return first_reason(
      {at_least("search_radius_px", search_radius_px, 1, "one pixel at least"),
       at_least("max_search_radius_px", max_search_radius_px, search_radius_px, "search_radius_px"),
       at_least("min_points", min_points, 3, "the fewest an offset is fitted with"),
       at_least("max_points", max_points, min_points, "min_points"),
       positive("truncation_px", truncation_px)});
}

EdgeAlignment align_edge_maps(const EdgeMap& reference, const EdgeMap& moving,
                              const EdgeAlignmentOptions& options) {
  if (const std::string reason = options.invalid_reason(); !reason.empty())
    throw CalibError("edge alignment options: " + reason);
  if (reference.edges.type() != CV_8UC1 || moving.edges.type() != CV_8UC1 ||
      reference.edges.size() != moving.edges.size() || reference.edges.empty()) {
    throw CalibError("edge alignment: edge maps must be non-empty CV_8UC1 images of one size");
  }
  EdgeAlignment result;
  const int margin = options.search_radius_px + 3;
  const std::vector<EdgePoint> reference_points = edge_points(reference, 2);
  const std::vector<EdgePoint> all = edge_points(moving, margin);
  result.reference_edges = static_cast<int>(reference_points.size());
  result.moving_edges = static_cast<int>(all.size());
  const int min_points = options.min_points;
  if (result.reference_edges < min_points || result.moving_edges < min_points) {
    result.reason = "too few edges: " + std::to_string(result.reference_edges) + " RGB, " +
                    std::to_string(result.moving_edges) + " depth/mask edge points";
    return result;
  }
  const std::size_t count =
      std::min<std::size_t>(all.size(), static_cast<std::size_t>(options.max_points));
  std::vector<cv::Point2d> points;
  points.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const EdgePoint& e = all[(i * all.size()) / count];
    points.emplace_back(e.x, e.y);
  }
  result.points = static_cast<int>(points.size());

  const cv::Mat field =
      distance_field(reference.edges.size(), reference_points, options.truncation_px);
  const double cx = 0.5 * (field.cols - 1);
  const double cy = 0.5 * (field.rows - 1);

  // Integer grid search for the basin (chamfer cost has local minima at texture edges).
  const GridSearch search = grid_search(field, points, options);
  if (!search.bracketed) {
    result.status = CheckStatus::insufficient;
    result.reason = "the edge cost still falls at the edge of the +-" +
                    std::to_string(search.limit) + " px search (best (" +
                    std::to_string(search.dx) + ", " + std::to_string(search.dy) +
                    ") px): no offset within the range fits";
    return result;
  }
  const DistanceGrid grid(field.ptr<float>(0), 0, field.rows, 0, field.cols);
  const DistanceInterpolator interp(grid);
  struct Solution {
    double offset[2] = {0.0, 0.0};
    double scale_minus_one = 0.0;
    double cost = 0.0;  // sum of squared truncated distances, as the grid's
    bool converged = false;
    std::string message;
  };
  const double bound = search.limit + 1.0;
  auto refine_over = [&](const std::vector<cv::Point2d>& over, double start_dx, double start_dy,
                         double start_scale_minus_one, bool polish) {
    Solution sol;
    sol.offset[0] = start_dx;
    sol.offset[1] = start_dy;
    sol.scale_minus_one = start_scale_minus_one;
    ceres::Problem problem;
    ceres::LossFunction* loss =
        polish ? static_cast<ceres::LossFunction*>(new ceres::TukeyLoss(options.tukey_px))
               : new ceres::HuberLoss(options.huber_px);
    for (const auto& p : over) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<EdgeDistanceResidual, 1, 2, 1>(
                                   new EdgeDistanceResidual(interp, p.x, p.y, cx, cy)),
                               loss, sol.offset, &sol.scale_minus_one);
    }
    if (options.estimate_scale) {
      problem.SetParameterLowerBound(&sol.scale_minus_one, 0, -0.1);
      problem.SetParameterUpperBound(&sol.scale_minus_one, 0, 0.1);
    } else {
      problem.SetParameterBlockConstant(&sol.scale_minus_one);
    }
    for (int i = 0; i < 2; ++i) {
      problem.SetParameterLowerBound(sol.offset, i, -bound);
      problem.SetParameterUpperBound(sol.offset, i, bound);
    }
    ceres::Solver::Summary summary;
    ceres::Solve(small_dense_solver_options(options.solver_iterations), &problem, &summary);
    sol.converged = summary.termination_type == ceres::CONVERGENCE;
    sol.message = summary.message;
    const double rms = rms_distance(field, over, sol.offset[0], sol.offset[1],
                                    1.0 + sol.scale_minus_one, cx, cy, 1.5, nullptr);
    sol.cost = rms * rms * static_cast<double>(over.size());
    return sol;
  };
  auto refine = [&](double start_dx, double start_dy, double start_scale_minus_one, bool polish) {
    return refine_over(points, start_dx, start_dy, start_scale_minus_one, polish);
  };
  Solution best = refine(search.dx, search.dy, 0.0, false);

  // Uniqueness: the lowest grid offsets at least kRivalDistance from the solution are refined
  // too (a few, in order of cost); the first that stays apart is the rival basin. One that
  // slides back into the solution's basin is no rival.
  constexpr double kRivalDistance = 2.5;
  constexpr int kRivalTries = 3;
  const auto apart = [&](double x0, double y0, double x1, double y1) {
    return std::hypot(x0 - x1, y0 - y1) >= kRivalDistance;
  };
  std::vector<std::pair<double, std::pair<int, int>>> cells;
  for (int dy = -search.limit; dy <= search.limit; ++dy) {
    for (int dx = -search.limit; dx <= search.limit; ++dx) {
      const double c = search.at(dx, dy);
      if (!std::isnan(c) && apart(dx, dy, best.offset[0], best.offset[1])) {
        cells.push_back({c, {dx, dy}});
      }
    }
  }
  std::sort(cells.begin(), cells.end());
  std::vector<std::pair<int, int>> tried;
  std::optional<Solution> rival;
  for (const auto& [c, cell] : cells) {
    if (static_cast<int>(tried.size()) >= kRivalTries) break;
    bool near_tried = false;
    for (const auto& t : tried)
      near_tried = near_tried || !apart(cell.first, cell.second, t.first, t.second);
    if (near_tried) continue;
    tried.push_back(cell);
    Solution other = refine(cell.first, cell.second, 0.0, false);
    if (!apart(other.offset[0], other.offset[1], best.offset[0], best.offset[1])) continue;
    if (other.cost < best.cost) std::swap(other, best);
    rival = other;
    break;
  }
  // Against a floor of 0.05 px^2 per point, so that an exact match (cost ~0) with a rival at a
  // fraction of a pixel squared still counts as unique.
  const double floor = 0.05 * static_cast<double>(points.size());
  result.ambiguity = rival ? (rival->cost + floor) / (best.cost + floor) : 1e9;
  // The basin is settled: polish within it, without the pull of the edges that match nothing.
  // The basin-wide solve need not have converged for that: under the Huber loss the edges that
  // match nothing pull along the distance field's kinks, and it can creep in sub-pixel steps
  // until the iteration limit (seen with a camera looking nearly straight down); its point is
  // still in the basin, and the polish from there decides convergence.
  {
    const Solution polished = refine(best.offset[0], best.offset[1], best.scale_minus_one, true);
    if (polished.converged || !best.converged) best = polished;
  }

  result.dx_px = best.offset[0];
  result.dy_px = best.offset[1];
  result.scale = 1.0 + best.scale_minus_one;
  result.rms_before_px = rms_distance(field, points, 0.0, 0.0, 1.0, cx, cy, 1.5, nullptr);
  result.rms_after_px = rms_distance(field, points, result.dx_px, result.dy_px, result.scale, cx,
                                     cy, 1.5, &result.matched_share);
  const LineSupport line = line_support(points, field.size(), field, result.dx_px, result.dy_px,
                                        result.scale, cx, cy, 1.5, options.min_line_support);
  result.line_support = line.share;
  // Agreement: the offset without each straight line in turn (polished from the solution).
  // Edges that agree give the same offset without any one of them; where one line's placement
  // differs from the rest's and that line carries a direction, leaving it out moves the offset.
  std::size_t worst_line = 0;
  cv::Point2d worst_move(0, 0);
  double worst_distance = 0.0;
  double jack_sum = 0.0;
  int jack_count = 0;
  if (best.converged && line.lines.size() >= 2) {
    for (std::size_t l = 0; l < line.lines.size(); ++l) {
      std::vector<char> drop(points.size(), 0);
      for (std::size_t i : line.lines[l]) drop[i] = 1;
      std::vector<cv::Point2d> rest;
      rest.reserve(points.size());
      for (std::size_t i = 0; i < points.size(); ++i)
        if (!drop[i]) rest.push_back(points[i]);
      const Solution without =
          refine_over(rest, best.offset[0], best.offset[1], best.scale_minus_one, true);
      const cv::Point2d move(without.offset[0] - best.offset[0],
                             without.offset[1] - best.offset[1]);
      jack_sum += move.dot(move);
      ++jack_count;
      if (std::hypot(move.x, move.y) > worst_distance) {
        worst_distance = std::hypot(move.x, move.y);
        worst_line = line.lines[l].size();
        worst_move = move;
      }
    }
  }
  // Jackknife standard error, with the full solution standing in for the mean of the
  // leave-one-out solutions (each polished from it).
  result.offset_error_px =
      jack_count >= 2 ? std::sqrt((jack_count - 1.0) / jack_count * jack_sum) : 0.0;
  if (result.ambiguity < options.min_cost_ratio) {
    result.status = CheckStatus::insufficient;
    result.ambiguous = true;
    result.reason = "the edges do not fix the offset: (" + two_decimals(best.offset[0]) + ", " +
                    two_decimals(best.offset[1]) + ") and (" + two_decimals(rival->offset[0]) +
                    ", " + two_decimals(rival->offset[1]) +
                    ") px fit about equally well (cost ratio " + two_decimals(result.ambiguity) +
                    " < " + two_decimals(options.min_cost_ratio) +
                    "; the colour image shows too little of the depth/mask boundary)";
  } else if (line.single) {
    // The observable part: the offset along the direction the other matched edges fix.
    result.status = CheckStatus::insufficient;
    result.ambiguous = true;
    result.reason = "one straight edge (" + std::to_string(line.line_points) +
                    " matched points, normal (" + two_decimals(line.line_normal.x) + ", " +
                    two_decimals(line.line_normal.y) +
                    ")) alone fixes the offset along its normal; a straight edge fits any parallel "
                    "RGB edge (texture) as well as its own, so the offset is ambiguous along it "
                    "(the other edges fix it along (" +
                    two_decimals(line.observed.x) + ", " + two_decimals(line.observed.y) +
                    ") only; offset found (" + two_decimals(result.dx_px) + ", " +
                    two_decimals(result.dy_px) + ") px)";
  } else if (result.offset_error_px > options.max_offset_error_px) {
    result.status = CheckStatus::insufficient;
    result.ambiguous = true;
    result.reason = "the edges disagree: the offset (" + two_decimals(result.dx_px) + ", " +
                    two_decimals(result.dy_px) + ") px moves by up to (" +
                    two_decimals(worst_move.x) + ", " + two_decimals(worst_move.y) +
                    ") px without one straight edge (" + std::to_string(worst_line) +
                    " points), a standard error of " + two_decimals(result.offset_error_px) +
                    " px over " + std::to_string(jack_count) + " edges (> " +
                    two_decimals(options.max_offset_error_px) +
                    "; colour and depth edges of a rim seen at a grazing angle lie apart)";
  } else if (result.matched_share < options.min_matched_share) {
    result.status = CheckStatus::insufficient;
    result.reason = "only " + std::to_string(static_cast<int>(100.0 * result.matched_share)) +
                    " % of the depth/mask edges lie on an RGB edge at the best offset (the colour "
                    "image does not show this boundary)";
  } else if (best.converged) {
    result.status = CheckStatus::ok;
  } else {
    result.status = CheckStatus::not_converged;
    result.reason = "Ceres: " + best.message;
  }
  return result;
}

}  // namespace hdc::calib
