#pragma once

#include "sfvo/dataset/synthetic/texture.h"

#include <Eigen/Geometry>

#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

namespace sfvo::dataset::synthetic {

class Trajectory;

/// A rigid motion of an independently moving object: constant linear velocity and constant rotation
/// rate about a world axis through the object's centre. T_w_o(t) = [R(t)·R0, p0 + v·(t − t0)].
struct ObjectMotion {
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_velocity_radps = Eigen::Vector3d::Zero();  // world frame
  double reference_time_s = 0.0;
};

/// A primitive of the scene, posed in the world at the reference time.
/// Kinds: an infinite plane (the object's y = 0 plane, normal −y, i.e. up in the y-down world),
/// an oriented box (half extents), optionally seen from inside (a room or a backdrop), and a sphere.
struct Shape {
  enum class Kind { kPlane, kBox, kSphere };
  Kind kind = Kind::kBox;
  Eigen::Isometry3d T_w_o = Eigen::Isometry3d::Identity();
  Eigen::Vector3d half_extents_m = Eigen::Vector3d::Ones();  // box; sphere radius = x
  bool inside = false;                                        // box seen from within
  int texture = 0;
  double texel_m = 0.02;  // size of one level-0 texel on the surface
  float albedo = 1.0f;
  bool moving = false;
  ObjectMotion motion;

  /// Pose at time t (the reference pose for static shapes).
  Eigen::Isometry3d pose_at(double time_s) const;
  /// Radius of a sphere around the origin of the object containing the shape (infinite for planes).
  double bounding_radius() const;
};

/// The first surface a ray meets.
struct Hit {
  double t = std::numeric_limits<double>::infinity();  // ray parameter (= depth for z = 1 rays)
  int shape = -1;
  Eigen::Vector3d point_o = Eigen::Vector3d::Zero();   // hit in the shape's own frame
  Eigen::Vector3d normal_w = Eigen::Vector3d::Zero();  // unit, facing the ray origin
  Eigen::Vector2d uv_m = Eigen::Vector2d::Zero();      // surface coordinates in metres
  bool valid() const { return shape >= 0; }
};

/// Lighting: a directional sun and an ambient term; Lambertian, so the shade of a point is the same
/// from every viewpoint (brightness constancy holds exactly for static lights).
struct Lighting {
  Eigen::Vector3d to_sun_w = Eigen::Vector3d(0.35, -0.8, 0.45).normalized();
  double ambient = 0.45;
  double diffuse = 0.6;
};

/// Shapes, their textures and the light.
class Scene {
 public:
  explicit Scene(std::shared_ptr<const TextureBank> textures) : textures_(std::move(textures)) {}

  int add(const Shape& shape);
  const std::vector<Shape>& shapes() const { return shapes_; }
  const TextureBank& textures() const { return *textures_; }
  Lighting lighting;

  /// Indices of the shapes a camera at `origin_w` looking along `forward_w` can see within
  /// `max_range_m` at `time_s` within a view cone of half angle `half_fov_rad` around forward
  /// (a conservative cull: planes and inside boxes always pass; >= 1.5 rad disables the cone).
  std::vector<int> visible_candidates(const Eigen::Vector3d& origin_w, const Eigen::Vector3d& forward_w,
                                      double time_s, double max_range_m, double half_fov_rad = 4.0) const;

  /// First hit of the ray origin + t·direction (t > 1e-6) among `candidates` at `time_s`.
  Hit cast(const Eigen::Vector3d& origin_w, const Eigen::Vector3d& direction_w, double time_s,
           const std::vector<int>& candidates) const;

  /// Shaded linear colour (BGR 0..1) of a hit seen with `pixel_angle_rad` per pixel.
  cv::Vec3f shade(const Hit& hit, const Eigen::Vector3d& direction_w, double pixel_angle_rad) const;

 private:
  std::vector<Shape> shapes_;
  std::shared_ptr<const TextureBank> textures_;
};

/// Casts many rays from one origin at one time: the shapes' poses and the origin in each shape's
/// frame are computed once, which is what makes per-pixel casting cheap.
class RayCaster {
 public:
  RayCaster(const Scene& scene, const Eigen::Vector3d& origin_w, double time_s, const std::vector<int>& candidates);
  /// First hit of origin + t·direction (t > 1e-6).
  Hit cast(const Eigen::Vector3d& direction_w) const;

 private:
  struct Prepared {
    int index;
    const Shape* shape;
    Eigen::Matrix3d R_o_w;
    Eigen::Vector3d origin_o;
  };
  std::vector<Prepared> shapes_;
};

/// What to build around a trajectory.
struct SceneOptions {
  uint64_t seed = 0;
  int dynamic_objects = 0;
  double start_time_s = 0.0;
  double end_time_s = 10.0;
};

/// A street along a car trajectory: textured ground, building blocks and parked boxes on both
/// sides, a textured backdrop all around (so every ray hits a surface), and moving cars.
Scene build_street_scene(const Trajectory& trajectory, const SceneOptions& options,
                         std::shared_ptr<const TextureBank> textures);

/// A room around a hand-held or drone trajectory: textured floor, walls and ceiling, boxes and
/// spheres kept clear of the path, and moving boxes.
Scene build_room_scene(const Trajectory& trajectory, const SceneOptions& options,
                       std::shared_ptr<const TextureBank> textures);

}  // namespace sfvo::dataset::synthetic
