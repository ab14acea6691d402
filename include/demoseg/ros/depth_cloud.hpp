#pragma once
// A depth image (and its registered RGB) as the organized sensor_msgs/PointCloud2 a Kinect driver publishes
// (depth_registered/points: x, y, z float32, packed rgb, NaN where there is no reading), and back. The round
// trip is exact: depth in raw units d becomes z = d / depth_scale in float32, and rounding z * depth_scale
// gives d again for every d below 2^16 (float32 keeps 24 bits). Part of demoseg::ros.
#include <string>

#include <sensor_msgs/PointCloud2.h>

#include "demoseg/core/image.hpp"
#include "demoseg/core/types.hpp"

namespace demoseg::ros1 {

/// An organized cloud of `width` x `height` points with float32 x, y, z (no padding) and, if asked, a packed
/// float32 `rgb` (the openni convention), zero-filled.
sensor_msgs::PointCloud2 organizedCloud(int width, int height, bool with_rgb);
/// `rgb` may be empty (then no rgb field).
sensor_msgs::PointCloud2 depthCloud(const DepthImage& depth, const RgbImage& rgb, const CameraIntrinsics& camera);
/// The cloud's z as raw depth (0 where z is NaN, not positive or out of the raw range) and its rgb field, if
/// any, into `rgb`. Throws DataError with checkCloud()'s reason when the cloud does not fit the camera.
DepthImage cloudDepth(const sensor_msgs::PointCloud2& cloud, const CameraIntrinsics& camera, RgbImage* rgb = nullptr);

}  // namespace demoseg::ros1
