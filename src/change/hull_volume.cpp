// The only translation unit that includes CGAL (it is slow to compile): convex hull and 3D alpha shape volumes.
#include "demoseg/change/hull_volume.hpp"

#include <cmath>
#include <string>

#include <CGAL/Alpha_shape_3.h>
#include <CGAL/Alpha_shape_cell_base_3.h>
#include <CGAL/Alpha_shape_vertex_base_3.h>
#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/convex_hull_3.h>

#include "demoseg/core/error.hpp"

namespace demoseg::change {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;
using Vb = CGAL::Alpha_shape_vertex_base_3<K>;
using Cb = CGAL::Alpha_shape_cell_base_3<K>;
using Tds = CGAL::Triangulation_data_structure_3<Vb, Cb>;
using Delaunay = CGAL::Delaunay_triangulation_3<K, Tds, CGAL::Fast_location>;
using AlphaShape = CGAL::Alpha_shape_3<Delaunay>;

// Coordinates are shifted to the centroid first: a crater a metre from the camera has millimetre features,
// and tetrahedron volumes from differences of nearby large coordinates would lose digits.
std::vector<Point> centred(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : points) c += p;
  c /= static_cast<double>(points.size());
  std::vector<Point> out;
  out.reserve(points.size());
  for (const auto& p : points) out.emplace_back(p.x() - c.x(), p.y() - c.y(), p.z() - c.z());
  return out;
}

bool coplanarOrLess(const std::vector<Point>& pts) {
  if (pts.size() < 4) return true;
  // Find three non-collinear points, then any point off their plane (exact predicates).
  std::size_t i = 1;
  while (i < pts.size() && pts[i] == pts[0]) ++i;
  if (i == pts.size()) return true;
  std::size_t j = i + 1;
  while (j < pts.size() && CGAL::collinear(pts[0], pts[i], pts[j])) ++j;
  if (j == pts.size()) return true;
  for (std::size_t k = j + 1; k < pts.size(); ++k)
    if (!CGAL::coplanar(pts[0], pts[i], pts[j], pts[k])) return false;
  return true;
}

}  // namespace

ConvexHullResult convexHullVolume(const std::vector<Eigen::Vector3d>& points) {
  ConvexHullResult r;
  if (points.size() < 4) {
    r.degenerate = true;
    return r;
  }
  const auto pts = centred(points);
  if (coplanarOrLess(pts)) {
    r.degenerate = true;
    return r;
  }
  Mesh hull;
  CGAL::convex_hull_3(pts.begin(), pts.end(), hull);
  r.hull_vertices = hull.number_of_vertices();
  r.volume_m3 = std::abs(CGAL::to_double(CGAL::Polygon_mesh_processing::volume(hull)));
  return r;
}

AlphaShapeResult alphaShapeVolume(const std::vector<Eigen::Vector3d>& points, std::optional<double> alpha_m2,
                                  double min_alpha_m2) {
  if (alpha_m2 && !(std::isfinite(*alpha_m2) && *alpha_m2 > 0.0)) {
    throw ParameterError("alphaShapeVolume: alpha_m2 = " + std::to_string(*alpha_m2) +
                         " is out of range: alpha is a squared radius and must be > 0 (or automatic)");
  }
  AlphaShapeResult r;
  const auto pts = centred(points.empty() ? std::vector<Eigen::Vector3d>{Eigen::Vector3d::Zero()} : points);
  if (points.size() < 4 || coplanarOrLess(pts)) {
    r.degenerate = true;
    r.alpha_m2 = alpha_m2.value_or(0.0);
    return r;
  }
  AlphaShape as(pts.begin(), pts.end(), 0, AlphaShape::REGULARIZED);
  const auto opt = as.find_optimal_alpha(1);
  // find_optimal_alpha returns alpha_end() when no alpha in the spectrum qualifies (cannot happen for a
  // non-coplanar set, whose largest alpha gives the convex hull); fall back to the largest then.
  r.optimal_alpha_m2 = opt != as.alpha_end() ? CGAL::to_double(*opt) : CGAL::to_double(*std::prev(as.alpha_end()));
  r.alpha_m2 = alpha_m2 ? *alpha_m2 : std::max(r.optimal_alpha_m2, min_alpha_m2);
  as.set_alpha(r.alpha_m2);
  double volume = 0.0;
  for (auto c = as.finite_cells_begin(); c != as.finite_cells_end(); ++c) {
    ++r.finite_cells;
    if (as.classify(c) != AlphaShape::INTERIOR) continue;
    ++r.interior_cells;
    volume += std::abs(CGAL::volume(c->vertex(0)->point(), c->vertex(1)->point(), c->vertex(2)->point(),
                                    c->vertex(3)->point()));
  }
  r.volume_m3 = volume;
  return r;
}

}  // namespace demoseg::change
