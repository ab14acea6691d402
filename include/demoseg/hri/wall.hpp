#pragma once
// Where the wall is, for the gesture grammar (docs/hri.md): the plane the way-points lie on and whether a
// point of a designated primitive is on the wall at all. `DepthWall` answers both from one registered depth
// image of the (static) scene: the plane is the consensus of local planes fitted around the way-points, and
// a point is on the wall if the camera's reading along its ray lies on that plane (or in front of it, on an
// obstacle fixed to the wall); a reading far behind the plane is a hole or the room beyond the wall's edge.
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "demoseg/core/image.hpp"
#include "demoseg/core/types.hpp"

namespace demoseg::hri {

enum class WallCheck { On, Off, Unknown };

class WallSupport {
 public:
  virtual ~WallSupport() = default;
  /// The wall plane through `points` (camera frame), normal toward the camera; nullopt if they do not lie on
  /// one plane within the support's tolerance.
  virtual std::optional<Plane> planeThrough(const std::vector<Eigen::Vector3d>& points) const = 0;
  /// Whether `p` (on `plane`, camera frame) is on the wall.
  virtual WallCheck check(const Eigen::Vector3d& p, const Plane& plane) const = 0;
};

struct DepthWallParams {
  double patch_radius_m = 0.05;   ///< local plane patch around each way-point
  double plane_tolerance_m = 0.02;  ///< a way-point farther than this from the consensus plane is off it
  double behind_tolerance_m = 0.02; ///< a reading this far behind the plane is not the wall (hole, edge)
  double front_tolerance_m = 0.08;  ///< readings up to this in front are obstacles on the wall
  void validate() const;
};

class DepthWall : public WallSupport {
 public:
  /// Keeps a reference to `depth`, which must outlive it.
  DepthWall(const DepthImage& depth, const CameraIntrinsics& camera, const DepthWallParams& params = {});
  std::optional<Plane> planeThrough(const std::vector<Eigen::Vector3d>& points) const override;
  WallCheck check(const Eigen::Vector3d& p, const Plane& plane) const override;

 private:
  std::optional<Eigen::Vector3d> reading(int u, int v) const;
  std::vector<Eigen::Vector3d> patch(const Eigen::Vector3d& centre) const;
  const DepthImage* depth_;
  CameraIntrinsics camera_;
  DepthWallParams params_;
};

/// A plane fitted to points by least squares (the smallest eigenvector of their scatter), normal toward the
/// origin (the camera). nullopt for fewer than 3 points or a degenerate set.
std::optional<Plane> fitPlane(const std::vector<Eigen::Vector3d>& points, double* rms_m = nullptr);

}  // namespace demoseg::hri
