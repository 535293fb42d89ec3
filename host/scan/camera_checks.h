#pragma once
// The ranges a scan's cameras must lie within, checked where a scan is
// read, so that fusion never sees a frame it cannot fuse correctly: rigid
// poses and extrinsics, intrinsics that fit their image, image sizes within
// the pixel budget, a plausible depth shift. Each bound sits well outside
// what any RGB-D sensor records and is listed in docs/formats.md ("Ranges
// semfuse checks"). A pose that fails is not an error (tracking is lost
// now and then): its frame is skipped and counted as an invalid pose. The
// rest describe the whole scan and are a ScanError naming the file.

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "engine/camera/pinhole.h"

namespace semfuse::host {

// A rigid transform [R t; 0 0 0 1] within this: every entry of R^T R - I
// and of the last row - (0 0 0 1) within it, and det R > 0 (not mirrored).
// Poses written with six significant digits are off by about 1e-6.
inline constexpr double kRigidTolerance = 1e-3;
// A camera pose's distance from the world origin, in metres: past this no
// block of the volume can be reached (it spans 2^20 blocks of at most 0.8 m
// each way from the origin, 839 km).
inline constexpr double kMaxPoseTranslation = 1e6;
// The distance between the cameras of one rig (an extrinsic): centimetres
// on any RGB-D sensor.
inline constexpr double kMaxExtrinsicTranslation = 10.0;
// Every pixel's ray within this of the optical axis: a 150 degree field of
// view, twice what RGB-D sensors have. Fusion walks a ray's truncation band
// over at most 32 blocks, which rays within 75 degrees never exceed.
inline constexpr double kMaxRayAngleDegrees = 75.0;
// The focal length at most this many times the image's larger side (a
// field of view of 0.6 degrees).
inline constexpr double kMaxFocalPerPixel = 100.0;
// Depth and colour images: at most 2^28 pixels (16384 x 16384).
inline constexpr uint64_t kMaxImagePixels = uint64_t(1) << 28;
// Depth units per metre: 1 (a unit is a metre) to 100000 (10 micrometres);
// ScanNet's is 1000, TUM's 5000.
inline constexpr double kMinDepthShift = 1.0, kMaxDepthShift = 1e5;

// Empty when m is a rigid transform within kRigidTolerance whose
// translation is at most `max_translation` metres, else what is wrong
// ("holds inf or NaN", "is mirrored (det R = -1)", ...).
std::string why_not_rigid(const Eigen::Matrix4d& m, double max_translation);

// Whether a camera-to-world pose can be fused: rigid, within
// kMaxPoseTranslation. A frame whose pose is not is skipped and counted
// with the invalid poses (ScanInfo::invalid_pose_count).
bool is_usable_pose(const Eigen::Matrix4d& camera_to_world);

// Throws ScanError("<context>: not a rigid 4x4 transform: ...") unless m is
// rigid within kMaxExtrinsicTranslation (a camera-to-rig extrinsic).
void check_rigid_transform(const Eigen::Matrix4d& m, const std::string& context);

// Throws ScanError("<context>: ...") unless the intrinsics fit a width x
// height image: principal point inside it (-0.5 .. width - 0.5), every
// pixel's ray within kMaxRayAngleDegrees of the axis, focal lengths at most
// kMaxFocalPerPixel times the larger side.
void check_intrinsics_fit(const engine::PinholeIntrinsics& k, uint32_t width, uint32_t height,
                          const std::string& context);

// Throws ScanError("<file>: <what> size WxH ...") for an empty image or one
// past kMaxImagePixels.
void check_image_size(uint32_t width, uint32_t height, const std::string& what, const std::string& file);

// Throws ScanError("<file>: depth shift ...") outside kMinDepthShift ..
// kMaxDepthShift (a shift of 1e30 or 1e-30 left every depth outside any
// depth range: 0 vertices, exit 0).
void check_depth_shift(double depth_shift, const std::string& file);

}  // namespace semfuse::host
