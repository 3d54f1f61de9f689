#include "sfvo/dataset/synthetic/scene.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "sfvo/dataset/synthetic/random_draw.h"
#include "sfvo/dataset/synthetic/trajectory.h"

namespace sfvo::dataset::synthetic {
namespace {

constexpr double kMinT = 1e-6;

// Slab test in the box frame; returns the entry (outside) or exit (inside) parameter and face axis.
bool intersect_box(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& h, bool inside,
                   double* t_out, int* axis_out) {
  double t_near = -std::numeric_limits<double>::infinity();
  double t_far = std::numeric_limits<double>::infinity();
  int axis_near = 0, axis_far = 0;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-15) {
      if (o[a] < -h[a] || o[a] > h[a]) return false;
      continue;
    }
    double t0 = (-h[a] - o[a]) / d[a];
    double t1 = (h[a] - o[a]) / d[a];
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > t_near) {
      t_near = t0;
      axis_near = a;
    }
    if (t1 < t_far) {
      t_far = t1;
      axis_far = a;
    }
  }
  if (t_near > t_far) return false;
  if (inside) {
    if (t_far <= kMinT) return false;
    *t_out = t_far;
    *axis_out = axis_far;
    return true;
  }
  if (t_near <= kMinT) return false;
  *t_out = t_near;
  *axis_out = axis_near;
  return true;
}

}  // namespace

Eigen::Isometry3d Shape::pose_at(double time_s) const {
  if (!moving) return T_w_o;
  const double dt = time_s - motion.reference_time_s;
  Eigen::Isometry3d T = T_w_o;
  const double angle = motion.angular_velocity_radps.norm() * dt;
  if (angle != 0.0) {
    T.linear() = Eigen::AngleAxisd(angle, motion.angular_velocity_radps.normalized()).toRotationMatrix() * T_w_o.linear();
  }
  T.translation() = T_w_o.translation() + motion.velocity_mps * dt;
  return T;
}

double Shape::bounding_radius() const {
  switch (kind) {
    case Kind::kPlane: return std::numeric_limits<double>::infinity();
    case Kind::kBox: return inside ? std::numeric_limits<double>::infinity() : half_extents_m.norm();
    case Kind::kSphere: return half_extents_m.x();
  }
  return std::numeric_limits<double>::infinity();
}

int Scene::add(const Shape& shape) {
  shapes_.push_back(shape);
  shapes_.back().texture = std::clamp(shape.texture, 0, std::max(0, textures_->size() - 1));
  return static_cast<int>(shapes_.size()) - 1;
}

std::vector<int> Scene::visible_candidates(const Eigen::Vector3d& origin_w, const Eigen::Vector3d& forward_w,
                                           double time_s, double max_range_m, double half_fov_rad) const {
  std::vector<int> out;
  const Eigen::Vector3d f = forward_w.normalized();
  for (size_t i = 0; i < shapes_.size(); ++i) {
    const Shape& s = shapes_[i];
    const double r = s.bounding_radius();
    if (!std::isfinite(r)) {
      out.push_back(static_cast<int>(i));
      continue;
    }
    const Eigen::Vector3d c = s.pose_at(time_s).translation() - origin_w;
    const double dist = c.norm();
    if (dist - r > max_range_m) continue;
    if (c.dot(f) < -r) continue;
    // Outside the view cone: the angle to the centre exceeds the half field of view plus the
    // sphere's angular radius.
    if (dist > r && half_fov_rad < 1.5) {
      const double angle = std::acos(std::clamp(c.dot(f) / dist, -1.0, 1.0));
      if (angle - std::asin(r / dist) > half_fov_rad) continue;
    }
    out.push_back(static_cast<int>(i));
  }
  return out;
}

Hit Scene::cast(const Eigen::Vector3d& origin_w, const Eigen::Vector3d& direction_w, double time_s,
                const std::vector<int>& candidates) const {
  return RayCaster(*this, origin_w, time_s, candidates).cast(direction_w);
}

RayCaster::RayCaster(const Scene& scene, const Eigen::Vector3d& origin_w, double time_s, const std::vector<int>& candidates) {
  for (const int index : candidates) {
    const Shape& s = scene.shapes()[static_cast<size_t>(index)];
    const Eigen::Isometry3d T_w_o = s.pose_at(time_s);
    const Eigen::Matrix3d R_o_w = T_w_o.linear().transpose();
    shapes_.push_back({index, &s, R_o_w, R_o_w * (origin_w - T_w_o.translation())});
  }
}

Hit RayCaster::cast(const Eigen::Vector3d& direction_w) const {
  Hit best;
  const Prepared* best_shape = nullptr;
  Eigen::Vector3d best_normal_o = Eigen::Vector3d::Zero(), best_d = Eigen::Vector3d::Zero();
  for (const Prepared& p : shapes_) {
    const Shape& s = *p.shape;
    const Eigen::Vector3d& o = p.origin_o;
    const Eigen::Vector3d d = p.R_o_w * direction_w;
    double t = 0.0;
    Eigen::Vector3d normal_o = Eigen::Vector3d::Zero();
    switch (s.kind) {
      case Shape::Kind::kPlane: {
        if (std::abs(d.y()) < 1e-15) continue;
        t = -o.y() / d.y();
        if (t <= kMinT || t >= best.t) continue;
        normal_o = Eigen::Vector3d(0.0, -1.0, 0.0);
        break;
      }
      case Shape::Kind::kBox: {
        int axis = 0;
        if (!intersect_box(o, d, s.half_extents_m, s.inside, &t, &axis) || t >= best.t) continue;
        normal_o = Eigen::Vector3d::Zero();
        normal_o[axis] = (o[axis] + t * d[axis]) > 0.0 ? 1.0 : -1.0;
        break;
      }
      case Shape::Kind::kSphere: {
        const double r = s.half_extents_m.x();
        const double a = d.squaredNorm();
        const double b = o.dot(d);
        const double c = o.squaredNorm() - r * r;
        const double disc = b * b - a * c;
        if (disc < 0.0) continue;
        t = (-b - std::sqrt(disc)) / a;
        if (t <= kMinT || t >= best.t) continue;
        normal_o = (o + t * d) / r;
        break;
      }
    }
    best.t = t;
    best_shape = &p;
    best_normal_o = normal_o;
    best_d = d;
  }
  if (!best_shape) return best;
  // Surface attributes only for the winner.
  const Shape& s = *best_shape->shape;
  best.shape = best_shape->index;
  best.point_o = best_shape->origin_o + best.t * best_d;
  Eigen::Vector3d n = best_shape->R_o_w.transpose() * best_normal_o;
  if (n.dot(direction_w) > 0.0) n = -n;
  best.normal_w = n;
  const Eigen::Vector3d& p = best.point_o;
  switch (s.kind) {
    case Shape::Kind::kPlane: best.uv_m = Eigen::Vector2d(p.x(), p.z()); break;
    case Shape::Kind::kBox: {
      int axis = 0;
      best_normal_o.cwiseAbs().maxCoeff(&axis);
      const int a0 = axis == 0 ? 2 : 0;
      const int a1 = axis == 1 ? 2 : 1;
      // Offset by the half extents so each face starts at a texture corner, and shift faces apart.
      best.uv_m = Eigen::Vector2d(p[a0] + s.half_extents_m[a0] + 7.0 * axis, p[a1] + s.half_extents_m[a1]);
      break;
    }
    case Shape::Kind::kSphere: {
      const double r = s.half_extents_m.x();
      best.uv_m = Eigen::Vector2d(r * std::atan2(p.z(), p.x()), r * std::acos(std::clamp(p.y() / r, -1.0, 1.0)));
      break;
    }
  }
  return best;
}

cv::Vec3f Scene::shade(const Hit& hit, const Eigen::Vector3d& direction_w, double pixel_angle_rad) const {
  const Shape& s = shapes_[static_cast<size_t>(hit.shape)];
  const double length = direction_w.norm();
  const double cos_view = std::max(0.2, std::abs(hit.normal_w.dot(direction_w)) / length);
  const double footprint_m = hit.t * length * pixel_angle_rad / cos_view;
  const cv::Vec3f albedo =
      textures_->at(s.texture).sample(hit.uv_m.x() / s.texel_m, hit.uv_m.y() / s.texel_m, footprint_m / s.texel_m);
  const double light = lighting.ambient + lighting.diffuse * std::max(0.0, hit.normal_w.dot(lighting.to_sun_w));
  return albedo * static_cast<float>(light * s.albedo);
}

Scene build_street_scene(const Trajectory& trajectory, const SceneOptions& options,
                         std::shared_ptr<const TextureBank> textures) {
  Scene scene(std::move(textures));
  std::mt19937_64 rng(options.seed * 6364136223846793005u + 1442695040888963407u);
  const int n_tex = scene.textures().size();
  auto random_texture = [&]() { return std::uniform_int_distribution<int>(0, n_tex - 1)(rng); };

  // The path, extended on both ends by how far the camera sees.
  const double margin_s = 6.0;
  const auto path = sample_positions(trajectory, options.start_time_s - 1.0, options.end_time_s + margin_s, 0.05);
  Eigen::Vector3d lo = path.front(), hi = path.front();
  for (const auto& p : path) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  auto clearance = [&](const Eigen::Vector3d& c) {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& p : path) best = std::min(best, std::hypot(p.x() - c.x(), p.z() - c.z()));
    return best;
  };

  Shape ground;
  ground.kind = Shape::Kind::kPlane;
  ground.texture = random_texture();
  ground.texel_m = 0.012;
  scene.add(ground);

  Shape backdrop;
  backdrop.kind = Shape::Kind::kBox;
  backdrop.inside = true;
  backdrop.T_w_o.translation() = Eigen::Vector3d(0.5 * (lo.x() + hi.x()), -30.0, 0.5 * (lo.z() + hi.z()));
  backdrop.half_extents_m = Eigen::Vector3d(0.5 * (hi.x() - lo.x()) + 120.0, 31.0, 0.5 * (hi.z() - lo.z()) + 120.0);
  backdrop.texture = random_texture();
  backdrop.texel_m = 0.35;
  backdrop.albedo = 0.9f;
  scene.add(backdrop);

  // Building blocks and parked boxes at arc-length steps along the path, both sides.
  double next_s = 0.0, arc = 0.0;
  for (size_t i = 1; i < path.size(); ++i) {
    arc += (path[i] - path[i - 1]).norm();
    if (arc < next_s) continue;
    next_s = arc + uniform(rng, 5.0, 11.0);
    const Eigen::Vector3d dir = (path[i] - path[i - 1]).normalized();
    const Eigen::Vector3d side(dir.z(), 0.0, -dir.x());
    const double heading = std::atan2(dir.x(), dir.z());
    for (const double sign : {-1.0, 1.0}) {
      Shape block;
      block.kind = Shape::Kind::kBox;
      const double height = uniform(rng, 4.0, 16.0);
      block.half_extents_m = Eigen::Vector3d(uniform(rng, 2.0, 5.0), 0.5 * height, uniform(rng, 2.0, 5.5));
      const double offset = uniform(rng, 7.0, 12.0) + block.half_extents_m.x();
      Eigen::Vector3d c = path[i] + sign * offset * side;
      c.y() = -0.5 * height;
      block.T_w_o.linear() =
          Eigen::AngleAxisd(heading + uniform(rng, -0.25, 0.25), Eigen::Vector3d::UnitY()).toRotationMatrix();
      block.T_w_o.translation() = c;
      block.texture = random_texture();
      block.texel_m = uniform(rng, 0.015, 0.03);
      block.albedo = static_cast<float>(uniform(rng, 0.75, 1.15));
      if (clearance(c) > std::hypot(block.half_extents_m.x(), block.half_extents_m.z()) + 2.5) scene.add(block);
      if (uniform(rng, 0.0, 1.0) < 0.45) {
        Shape parked;
        parked.kind = Shape::Kind::kBox;
        parked.half_extents_m = Eigen::Vector3d(0.9, 0.75, 2.1);
        Eigen::Vector3d pc = path[i] + sign * uniform(rng, 3.6, 4.6) * side;
        pc.y() = -0.75;
        parked.T_w_o.linear() = Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitY()).toRotationMatrix();
        parked.T_w_o.translation() = pc;
        parked.texture = random_texture();
        parked.texel_m = 0.008;
        if (clearance(pc) > 2.6) scene.add(parked);
      }
    }
  }

  // Moving cars in the neighbouring lanes, each crossing the view at a random time.
  for (int k = 0; k < options.dynamic_objects; ++k) {
    const double t_k = uniform(rng, options.start_time_s, options.end_time_s);
    const Eigen::Isometry3d T = trajectory.T_w_c0(t_k + uniform(rng, 0.8, 2.0));
    Eigen::Vector3d dir = T.linear().col(2);
    dir.y() = 0.0;
    dir.normalize();
    const Eigen::Vector3d side(dir.z(), 0.0, -dir.x());
    Shape car;
    car.kind = Shape::Kind::kBox;
    car.half_extents_m = Eigen::Vector3d(0.9, 0.75, 2.1);
    Eigen::Vector3d c = T.translation() + (k % 2 == 0 ? 1.0 : -1.0) * uniform(rng, 2.6, 3.4) * side;
    c.y() = -0.75;
    car.T_w_o.linear() = Eigen::AngleAxisd(std::atan2(dir.x(), dir.z()), Eigen::Vector3d::UnitY()).toRotationMatrix();
    car.T_w_o.translation() = c;
    car.moving = true;
    car.motion.reference_time_s = t_k;
    car.motion.velocity_mps = dir * uniform(rng, -6.0, 6.0);
    car.motion.angular_velocity_radps = Eigen::Vector3d(0.0, uniform(rng, -0.1, 0.1), 0.0);
    car.texture = random_texture();
    car.texel_m = 0.006;
    scene.add(car);
  }
  return scene;
}

Scene build_room_scene(const Trajectory& trajectory, const SceneOptions& options,
                       std::shared_ptr<const TextureBank> textures) {
  Scene scene(std::move(textures));
  std::mt19937_64 rng(options.seed * 2862933555777941757u + 3037000493u);
  const int n_tex = scene.textures().size();
  auto random_texture = [&]() { return std::uniform_int_distribution<int>(0, n_tex - 1)(rng); };
  const auto path = sample_positions(trajectory, options.start_time_s - 1.0, options.end_time_s + 1.0, 0.05);
  Eigen::Vector3d lo = path.front(), hi = path.front();
  for (const auto& p : path) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  const Eigen::Vector3d half = 0.5 * (hi - lo) + Eigen::Vector3d(3.0, 1.2, 3.0);
  auto clearance = [&](const Eigen::Vector3d& c) {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& p : path) best = std::min(best, (p - c).norm());
    return best;
  };

  // The room: six inward faces as one box per wall pair would share a texture, so each wall is a
  // thin box of its own, posed just outside an enclosing inside box that catches any gap.
  Shape room;
  room.kind = Shape::Kind::kBox;
  room.inside = true;
  room.T_w_o.translation() = centre;
  room.half_extents_m = half + Eigen::Vector3d::Constant(0.05);
  room.texture = random_texture();
  room.texel_m = 0.012;
  scene.add(room);
  for (int axis = 0; axis < 3; ++axis) {
    for (const double sign : {-1.0, 1.0}) {
      Shape wall;
      wall.kind = Shape::Kind::kBox;
      wall.half_extents_m = half;
      wall.half_extents_m[axis] = 0.02;
      wall.T_w_o.translation() = centre;
      wall.T_w_o.translation()[axis] += sign * (half[axis] - 0.02);
      wall.texture = random_texture();
      wall.texel_m = uniform(rng, 0.006, 0.012);
      wall.albedo = static_cast<float>(uniform(rng, 0.8, 1.1));
      scene.add(wall);
    }
  }
  const double floor_y = centre.y() + half.y();
  for (int i = 0; i < 40; ++i) {
    Shape s;
    const bool sphere = i % 4 == 3;
    s.kind = sphere ? Shape::Kind::kSphere : Shape::Kind::kBox;
    s.half_extents_m = sphere ? Eigen::Vector3d::Constant(uniform(rng, 0.2, 0.5))
                              : Eigen::Vector3d(uniform(rng, 0.2, 0.7), uniform(rng, 0.2, 0.9), uniform(rng, 0.2, 0.7));
    Eigen::Vector3d c(uniform(rng, centre.x() - half.x(), centre.x() + half.x()), 0.0,
                      uniform(rng, centre.z() - half.z(), centre.z() + half.z()));
    c.y() = sphere ? uniform(rng, centre.y() - half.y() * 0.7, floor_y - s.half_extents_m.x()) : floor_y - s.half_extents_m.y();
    s.T_w_o.linear() = Eigen::AngleAxisd(uniform(rng, 0.0, 3.14), Eigen::Vector3d::UnitY()).toRotationMatrix();
    s.T_w_o.translation() = c;
    s.texture = random_texture();
    s.texel_m = uniform(rng, 0.002, 0.005);
    if (clearance(c) > s.bounding_radius() + 0.6) scene.add(s);
  }
  for (int k = 0; k < options.dynamic_objects; ++k) {
    Shape s;
    s.kind = Shape::Kind::kBox;
    s.half_extents_m = Eigen::Vector3d::Constant(uniform(rng, 0.15, 0.3));
    const double t_k = uniform(rng, options.start_time_s, options.end_time_s);
    const Eigen::Isometry3d T = trajectory.T_w_c0(t_k);
    s.T_w_o.translation() = T * Eigen::Vector3d(uniform(rng, -0.8, 0.8), uniform(rng, -0.4, 0.4), uniform(rng, 1.5, 2.5));
    s.moving = true;
    s.motion.reference_time_s = t_k;
    s.motion.velocity_mps = Eigen::Vector3d(uniform(rng, -0.5, 0.5), uniform(rng, -0.2, 0.2), uniform(rng, -0.5, 0.5));
    s.motion.angular_velocity_radps = Eigen::Vector3d(uniform(rng, -0.5, 0.5), uniform(rng, -0.5, 0.5), 0.0);
    s.texture = random_texture();
    s.texel_m = 0.002;
    scene.add(s);
  }
  return scene;
}

}  // namespace sfvo::dataset::synthetic
