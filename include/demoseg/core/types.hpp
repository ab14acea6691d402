#pragma once
// Geometric value types shared by every module. Units: metres and radians. Camera frame: x right, y down,
// z forward (OpenCV/TUM). A pose is a camera-to-world transform (DESIGN.md, Contracts).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>

namespace demoseg {

using Pose = Eigen::Isometry3d;

/// Pinhole intrinsics of a depth camera plus the scale of its 16-bit depth images.
struct CameraIntrinsics {
  int width = 640;
  int height = 480;
  double fx = 580.0;
  double fy = 580.0;
  double cx = 319.5;
  double cy = 239.5;
  double depth_scale = 5000.0;  ///< raw depth units per metre (TUM convention: 5000)

  /// Throws ParameterError naming `where` (a file, a caller) if a value is out of its domain.
  void validate(const std::string& where) const;
};

/// A plane a*x + b*y + c*z + d = 0 with a unit normal (a, b, c). By the library's convention the normal
/// points toward the camera side, so obstacles in front of the wall have a positive signed distance.
struct Plane {
  Eigen::Vector4d coeffs{0.0, 0.0, -1.0, 0.0};

  Plane() = default;
  explicit Plane(const Eigen::Vector4d& c);
  Plane(const Eigen::Vector3d& normal, double d);

  Eigen::Vector3d normal() const { return coeffs.head<3>(); }
  double d() const { return coeffs[3]; }
  double signedDistance(const Eigen::Vector3d& p) const { return coeffs.head<3>().dot(p) + coeffs[3]; }

  /// The plane expressed in frame B, given T_B_A (maps points of frame A, where this plane lives, into B).
  Plane transformed(const Pose& T_B_A) const;
  /// Flips the plane if needed so that `viewpoint` has a positive signed distance.
  Plane orientedToward(const Eigen::Vector3d& viewpoint) const;
  /// Foot of the perpendicular from p.
  Eigen::Vector3d project(const Eigen::Vector3d& p) const { return p - signedDistance(p) * normal(); }
};

/// Angle between two planes' normals, in radians, ignoring orientation (0 .. pi/2).
double planeAngle(const Plane& a, const Plane& b);

/// A finite cylinder: `point` on the axis at the middle of the extent, unit `direction`, `length` along it.
struct Cylinder {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitY();
  double radius = 0.0;
  double length = 0.0;

  Cylinder transformed(const Pose& T_B_A) const;
};

/// TUM order [tx ty tz qx qy qz qw].
std::array<double, 7> poseToTum(const Pose& T);
/// Builds a pose from TUM order; the quaternion must be finite with a norm within `norm_tolerance` of 1
/// (it is then normalized). Throws ParameterError with `where` otherwise.
Pose poseFromTum(const std::array<double, 7>& v, const std::string& where, double norm_tolerance = 1e-2);

}  // namespace demoseg
