// The only translation unit that includes CGAL (it is slow to compile): convex hull and 3D alpha shape volumes.
#include "demoseg/change/hull_volume.hpp"

#include <cmath>
#include <string>

#include <algorithm>
#include <numeric>
#include <utility>

#include <Eigen/Geometry>

#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Triangulation_cell_base_with_info_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>
#include <CGAL/Cartesian_converter.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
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
using Vb = CGAL::Triangulation_vertex_base_with_info_3<std::size_t, K>;
using Cb = CGAL::Triangulation_cell_base_with_info_3<std::size_t, K>;
using Tds = CGAL::Triangulation_data_structure_3<Vb, Cb>;
using Delaunay = CGAL::Delaunay_triangulation_3<K, Tds>;

// A cell's alpha: the squared radius of its circumsphere. Delaunay cells are never flat (the orientation
// predicate is exact), but a sliver between two sheets of lattice points can be so thin that the
// determinant rounds to exactly zero in doubles. Epick's squared_radius then asserts (debug builds) or
// returns inf/NaN, and a NaN breaks the sort below. Those few cells are redone in exact arithmetic.
double squaredCircumradius(const Point& p, const Point& q, const Point& r, const Point& s) {
  const Eigen::Vector3d P(p.x(), p.y(), p.z());
  const Eigen::Vector3d a = Eigen::Vector3d(q.x(), q.y(), q.z()) - P, b = Eigen::Vector3d(r.x(), r.y(), r.z()) - P,
                        c = Eigen::Vector3d(s.x(), s.y(), s.z()) - P;
  const double den = a.dot(b.cross(c));
  if (den != 0.0) {
    const Eigen::Vector3d num = a.squaredNorm() * b.cross(c) + b.squaredNorm() * c.cross(a) + c.squaredNorm() * a.cross(b);
    const double r2 = num.squaredNorm() / (4.0 * den * den);
    if (std::isfinite(r2)) return r2;
  }
  using EK = CGAL::Exact_predicates_exact_constructions_kernel;
  const CGAL::Cartesian_converter<K, EK> to_exact;
  return CGAL::to_double(CGAL::squared_radius(to_exact(p), to_exact(q), to_exact(r), to_exact(s)));
}

// Union-find over Delaunay cells (path halving), for the optimal alpha.
struct Components {
  std::vector<std::size_t> parent;
  std::size_t count = 0;
  explicit Components(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  std::size_t find(std::size_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  }
  void unite(std::size_t a, std::size_t b) {
    a = find(a), b = find(b);
    if (a != b) parent[a] = b, --count;
  }
};

// Coordinates are shifted to the centroid first: a crater a metre from the camera has millimetre features,
// and tetrahedron volumes from differences of nearby large coordinates would lose digits.
Eigen::Vector3d centroidOf(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : points) c += p;
  return c / static_cast<double>(points.size());
}

std::vector<Point> centred(const std::vector<Eigen::Vector3d>& points) {
  const Eigen::Vector3d c = centroidOf(points);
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
                                  double min_alpha_m2, const std::function<bool(const Eigen::Vector3d&)>& inside) {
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
  // The alpha complex of a REGULARIZED 3D alpha shape is the set of Delaunay cells whose circumscribing
  // sphere has a squared radius <= alpha (a cell's alpha value is its squared circumradius), so its volume
  // needs only the Delaunay triangulation: CGAL::Alpha_shape_3 also computes the alpha of every facet,
  // edge and vertex (the full spectrum), which cost ~40 ms of the 50 ms here on 3000 points.
  std::vector<std::pair<Point, std::size_t>> indexed;
  indexed.reserve(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) indexed.emplace_back(pts[i], i);
  Delaunay dt(indexed.begin(), indexed.end());
  std::vector<Delaunay::Cell_handle> cells;
  for (auto c = dt.finite_cells_begin(); c != dt.finite_cells_end(); ++c) {
    c->info() = cells.size();
    cells.push_back(c);
  }
  r.finite_cells = cells.size();
  std::vector<double> r2(cells.size()), vol(cells.size());
  for (std::size_t k = 0; k < cells.size(); ++k) {
    const auto& c = cells[k];
    const Point &p0 = c->vertex(0)->point(), &p1 = c->vertex(1)->point(), &p2 = c->vertex(2)->point(), &p3 = c->vertex(3)->point();
    r2[k] = squaredCircumradius(p0, p1, p2, p3);
    vol[k] = std::abs(CGAL::to_double(CGAL::volume(p0, p1, p2, p3)));
  }
  // Optimal alpha (automatic mode): the smallest alpha whose cells form one facet-connected solid that
  // touches every input point, found by adding cells in order of their alpha (Kruskal). This is CGAL's
  // find_optimal_alpha(1) except that a point may not hang on by a lone edge or facet, so it is never smaller.
  std::vector<std::size_t> order(cells.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return r2[a] < r2[b] || (r2[a] == r2[b] && a < b); });
  Components comp(cells.size());
  std::vector<char> added(cells.size(), 0), covered(pts.size(), 0);
  std::size_t n_covered = 0;
  const std::size_t n_vertices = dt.number_of_vertices();
  r.optimal_alpha_m2 = order.empty() ? 0.0 : r2[order.back()];
  for (const std::size_t k : order) {
    added[k] = 1;
    ++comp.count;
    for (int f = 0; f < 4; ++f) {
      const auto n = cells[k]->neighbor(f);
      if (!dt.is_infinite(n) && added[n->info()]) comp.unite(k, n->info());
      const std::size_t v = cells[k]->vertex(f)->info();
      if (!covered[v]) covered[v] = 1, ++n_covered;
    }
    if (comp.count == 1 && n_covered == n_vertices) {
      r.optimal_alpha_m2 = r2[k];
      break;
    }
  }
  r.alpha_m2 = alpha_m2 ? *alpha_m2 : std::max(r.optimal_alpha_m2, min_alpha_m2);
  double volume = 0.0;
  const Eigen::Vector3d shift = centroidOf(points);
  for (std::size_t k = 0; k < cells.size(); ++k) {
    if (r2[k] > r.alpha_m2) continue;
    if (inside) {
      Eigen::Vector3d m = shift;
      for (int i = 0; i < 4; ++i) {
        const Point& q = cells[k]->vertex(i)->point();
        m += 0.25 * Eigen::Vector3d(q.x(), q.y(), q.z());
      }
      if (!inside(m)) continue;
    }
    volume += vol[k];
    ++r.interior_cells;
  }
  r.volume_m3 = volume;
  return r;
}

}  // namespace demoseg::change
