#include "trajectory/reference.hpp"

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "math/number_text.hpp"
#include "trajectory/waypoints.hpp"

namespace quadtrack {

namespace {

using Eigen::Vector3d;
constexpr double kHalfPi = std::numbers::pi / 2.0;

ReferenceSample constant_yaw(double yaw) {
  ReferenceSample r;
  for (int d = 0; d < 5; ++d) {
    r.position[d].setZero();
    r.yaw[d] = 0.0;
  }
  r.yaw[0] = yaw;
  return r;
}

// d^k/dt^k cos(ωt + φ) = ω^k cos(ωt + φ + kπ/2), and likewise for sin. Given (cos a, sin a), returns
// (cos(a + kπ/2), sin(a + kπ/2)) exactly, without more trigonometry.
Eigen::Vector2d rotate_quarter(double c, double s, int k) {
  switch (k % 4) {
    case 0: return {c, s};
    case 1: return {-s, c};
    case 2: return {-c, -s};
    default: return {s, -c};
  }
}

class Helix final : public Reference {
 public:
  explicit Helix(const ReferenceParams& p) : p_(p) {}
  ReferenceSample sample(double t) const override {
    ReferenceSample r = constant_yaw(p_.yaw_rad);
    const double a = p_.angular_rate_radps * t + p_.phase_rad;
    const double c = std::cos(a), s = std::sin(a);
    double wk = p_.radius_m;
    for (int k = 0; k < 5; ++k) {
      const Eigen::Vector2d cs = rotate_quarter(c, s, k);
      r.position[k].x() = wk * cs[0];
      r.position[k].y() = wk * cs[1];
      wk *= p_.angular_rate_radps;
    }
    r.position[0].x() += p_.center_m.x();
    r.position[0].y() += p_.center_m.y();
    r.position[0].z() = p_.z0_m + p_.climb_rate_mps * t;
    r.position[1].z() = p_.climb_rate_mps;
    return r;
  }

 private:
  ReferenceParams p_;
};

class Circle3d final : public Reference {
 public:
  explicit Circle3d(const ReferenceParams& p) : p_(p) {}
  ReferenceSample sample(double t) const override {
    ReferenceSample r = constant_yaw(p_.yaw_rad);
    const double w = p_.angular_rate_radps, a = w * t;
    const double c = std::cos(a), s = std::sin(a);
    double wk = 1.0;
    for (int k = 0; k < 5; ++k) {
      const Eigen::Vector2d cs = rotate_quarter(c, s, k);
      r.position[k].x() = p_.radius_m * wk * cs[0];
      r.position[k].y() = p_.radius_m * wk * cs[1];
      r.position[k].z() = -p_.z_amplitude_m * wk * cs[0];
      wk *= w;
    }
    r.position[0] += Vector3d(p_.center_m.x(), p_.center_m.y(), p_.z0_m);
    return r;
  }

 private:
  ReferenceParams p_;
};

class Lemniscate final : public Reference {
 public:
  explicit Lemniscate(const ReferenceParams& p) : p_(p) {}
  ReferenceSample sample(double t) const override {
    ReferenceSample r = constant_yaw(p_.yaw_rad);
    const double w = p_.angular_rate_radps;
    for (int k = 0; k < 5; ++k) {
      r.position[k].x() = p_.amplitude_m.x() * std::pow(w, k) * std::sin(w * t + k * kHalfPi);
      r.position[k].y() = p_.amplitude_m.y() * std::pow(2.0 * w, k) * std::sin(2.0 * w * t + k * kHalfPi);
    }
    r.position[0] += p_.center3_m;
    return r;
  }

 private:
  ReferenceParams p_;
};

class Hover final : public Reference {
 public:
  explicit Hover(const ReferenceParams& p) : p_(p) {}
  ReferenceSample sample(double) const override {
    ReferenceSample r = constant_yaw(p_.yaw_rad);
    r.position[0] = p_.position_m;
    return r;
  }

 private:
  ReferenceParams p_;
};

// Any reference with ψ_d(t) += A sin(ω_ψ t) and its derivatives d^k/dt^k = A ω_ψ^k sin(ω_ψ t + kπ/2).
class YawSwing final : public Reference {
 public:
  YawSwing(std::shared_ptr<const Reference> base, double amplitude_rad, double rate_radps)
      : base_(std::move(base)), a_(amplitude_rad), w_(rate_radps) {}
  ReferenceSample sample(double t) const override {
    ReferenceSample r = base_->sample(t);
    const double c = std::cos(w_ * t), s = std::sin(w_ * t);
    double wk = a_;
    for (int k = 0; k < 5; ++k) {
      r.yaw[k] += wk * rotate_quarter(c, s, k)[1];  // the sine's k-th derivative
      wk *= w_;
    }
    return r;
  }

 private:
  std::shared_ptr<const Reference> base_;
  double a_, w_;
};

std::shared_ptr<const Reference> with_yaw_swing(std::shared_ptr<const Reference> base, const ReferenceParams& p) {
  if (p.yaw_swing_rad == 0.0) return base;  // the paper's references: the type's own object, untouched
  return std::make_shared<YawSwing>(std::move(base), p.yaw_swing_rad, p.yaw_swing_rate_radps);
}

[[noreturn]] void bad(const std::string& key, double v, const char* expected) {
  std::ostringstream os;
  os << "reference." << key << " = " << exact_number(v) << ": expected " << expected;
  throw std::invalid_argument(os.str());
}

}  // namespace

double reference_period_s(const ReferenceParams& p) {
  switch (p.type) {
    case ReferenceType::helix:
    case ReferenceType::circle3d:
    case ReferenceType::lemniscate:
      return p.angular_rate_radps != 0 ? 2.0 * std::numbers::pi / std::abs(p.angular_rate_radps) : 0.0;
    case ReferenceType::hover:
    case ReferenceType::waypoints: return 0.0;
  }
  return 0.0;
}

void ReferenceParams::validate() const {
  if (!std::isfinite(yaw_rad)) bad("yaw_rad", yaw_rad, "a finite angle");
  if (!std::isfinite(yaw_swing_rad)) bad("yaw_swing_rad", yaw_swing_rad, "a finite angle");
  if (!std::isfinite(yaw_swing_rate_radps)) bad("yaw_swing_rate_radps", yaw_swing_rate_radps, "a finite rate");
  // An amplitude at rate zero is no swing (A sin 0): refused rather than flown as if it were one. A rate
  // with amplitude zero is the documented "no swing" (yaw_swing_rad: 0, none).
  if (yaw_swing_rad != 0.0 && yaw_swing_rate_radps == 0.0)
    bad("yaw_swing_rate_radps", yaw_swing_rate_radps, "a non-zero rate with yaw_swing_rad set (yaw_swing_rad 0: no swing)");
  switch (type) {
    case ReferenceType::helix:
    case ReferenceType::circle3d:
      if (!center_m.allFinite()) bad("center_m", center_m.norm(), "finite values");
      if (!std::isfinite(radius_m) || radius_m < 0) bad("radius_m", radius_m, "a finite radius >= 0");
      if (!std::isfinite(angular_rate_radps)) bad("angular_rate_radps", angular_rate_radps, "a finite rate");
      if (!std::isfinite(phase_rad)) bad("phase_rad", phase_rad, "a finite angle");
      if (!std::isfinite(z0_m)) bad("z0_m", z0_m, "a finite height");
      if (!std::isfinite(climb_rate_mps)) bad("climb_rate_mps", climb_rate_mps, "a finite rate");
      if (!std::isfinite(z_amplitude_m)) bad("z_amplitude_m", z_amplitude_m, "a finite amplitude");
      break;
    case ReferenceType::lemniscate:
      if (!center3_m.allFinite()) bad("center_m", center3_m.norm(), "finite values");
      if (!amplitude_m.allFinite()) bad("amplitude_m", amplitude_m.norm(), "finite values");
      if (!std::isfinite(angular_rate_radps)) bad("angular_rate_radps", angular_rate_radps, "a finite rate");
      break;
    case ReferenceType::hover:
      if (!position_m.allFinite()) bad("position_m", position_m.norm(), "finite values");
      break;
    case ReferenceType::waypoints:
      if (points.empty()) throw std::invalid_argument("reference.points: expected at least one waypoint");
      for (std::size_t i = 0; i < points.size(); ++i) {
        const std::string key = "points[" + std::to_string(i) + "]";
        if (!std::isfinite(points[i].t_s)) bad(key + ".t_s", points[i].t_s, "a finite time");
        if (!points[i].position_m.allFinite()) bad(key + ".position_m", 0.0, "finite values");
        if (!std::isfinite(points[i].yaw_rad)) bad(key + ".yaw_rad", points[i].yaw_rad, "a finite yaw");
        if (i > 0 && !(points[i].t_s > points[i - 1].t_s))
          bad(key + ".t_s", points[i].t_s, "times strictly increasing");
      }
      break;
  }
}

std::shared_ptr<const Reference> make_reference(const ReferenceParams& p) {
  p.validate();
  if (p.type == ReferenceType::waypoints) {
    const auto same = [&] {
      if (!p.built_spline || p.built_yaw_rad != p.yaw_rad || p.built_order != p.spline ||
          p.built_points.size() != p.points.size())
        return false;
      for (std::size_t i = 0; i < p.points.size(); ++i)
        if (p.points[i].t_s != p.built_points[i].t_s || p.points[i].position_m != p.built_points[i].position_m ||
            p.points[i].yaw_rad != p.built_points[i].yaw_rad)
          return false;
      return true;
    };
    if (!same()) {
      p.built_spline = std::make_shared<WaypointSpline>(p.points, p.yaw_rad, p.spline);
      p.built_points = p.points;
      p.built_yaw_rad = p.yaw_rad;
      p.built_order = p.spline;
    }
    return with_yaw_swing(p.built_spline, p);
  }
  switch (p.type) {
    case ReferenceType::helix: return with_yaw_swing(std::make_unique<Helix>(p), p);
    case ReferenceType::circle3d: return with_yaw_swing(std::make_unique<Circle3d>(p), p);
    case ReferenceType::lemniscate: return with_yaw_swing(std::make_unique<Lemniscate>(p), p);
    case ReferenceType::hover: return with_yaw_swing(std::make_unique<Hover>(p), p);
    case ReferenceType::waypoints: break;  // above
  }
  throw std::invalid_argument("unknown reference type");
}

std::string to_string(ReferenceType t) {
  switch (t) {
    case ReferenceType::helix: return "helix";
    case ReferenceType::circle3d: return "circle3d";
    case ReferenceType::lemniscate: return "lemniscate";
    case ReferenceType::hover: return "hover";
    case ReferenceType::waypoints: return "waypoints";
  }
  return "?";
}

}  // namespace quadtrack
