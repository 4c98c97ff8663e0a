#include "sim/l2gain.hpp"

#include <cmath>
#include <complex>
#include <functional>
#include <random>
#include <sstream>

#include "math/rotations.hpp"
#include "model/lagrangian.hpp"
#include "sim/simulator.hpp"

namespace quadtrack {

namespace {

using Vec12 = Eigen::Matrix<double, 12, 1>;
using Mat12 = Eigen::Matrix<double, 12, 12>;
using Mat12x4 = Eigen::Matrix<double, 12, 4>;
using Mat4x12 = Eigen::Matrix<double, 4, 12>;
using Mat16 = Eigen::Matrix<double, 16, 16>;
using Signal = std::function<Vector4d(double)>;

struct Loop {
  HinfDesign d;
  Mat4x12 P;    // Sᵀ + T
  Mat16 WtW;    // [[Q, S], [Sᵀ, R]]
  Matrix4d T1inv;

  Vector4d u(const Vec12& x) const { return -d.R_inverse * (P * x); }
  double zeta2(const Vec12& x) const {
    Eigen::Matrix<double, 16, 1> xu;
    xu << x, u(x);
    return xu.dot(WtW * xu);
  }
  // ẋ_a of eq. 18 for given I_aa, C_aa: T ẋ = I⁻¹(−C T x + u + d), x = [ė; e; ∫e].
  Vec12 rate(const Vec12& x, const Vector4d& dist, const Matrix4d& Iaa_inverse, const Matrix4d& Caa) const {
    const Vector4d edot = x.segment<4>(0), e = x.segment<4>(4), ie = x.segment<4>(8);
    const Vector4d Tx = d.T1 * edot + d.T2 * e + d.T3 * ie;
    const Vector4d rhs = Iaa_inverse * (-Caa * Tx + u(x) + dist);
    Vec12 dx;
    dx.segment<4>(0) = T1inv * (rhs - d.T2 * edot - d.T3 * e);
    dx.segment<4>(4) = edot;
    dx.segment<4>(8) = e;
    return dx;
  }
};

Loop make_loop(const InnerParams& inner) {
  Loop l;
  l.d = inner_design(inner);
  const HinfGeneralWeights w = inner.general ? *inner.general : eq28_weights(inner.weights);
  Mat4x12 T;
  T << l.d.T1, l.d.T2, l.d.T3;
  l.P = w.S.transpose() + T;
  l.WtW << w.Q, w.S, w.S.transpose(), w.R;
  l.T1inv = l.d.T1.inverse();
  return l;
}

// Energy ratio of one simulated response; `iaa_caa(t)` gives I_aa⁻¹, C_aa along the motion.
double simulate_ratio(const Loop& l, const Signal& d, double t_signal, double t_tail, double dt,
                      const std::function<std::pair<Matrix4d, Matrix4d>(double)>& iaa_caa) {
  Vec12 x = Vec12::Zero();
  double ez = 0.0, ed = 0.0;
  const long n = std::lround((t_signal + t_tail) / dt);
  double z_prev = 0.0, d_prev = d(0.0).squaredNorm();
  for (long k = 0; k < n; ++k) {
    const double t = k * dt;
    auto f = [&](double tau, const Vec12& xs) {
      const auto [I, C] = iaa_caa(tau);
      return l.rate(xs, tau < t_signal ? d(tau) : Vector4d::Zero(), I, C);
    };
    x = rk4_step(f, t, x, dt);
    const double z = l.zeta2(x);
    const double dd = (t + dt) < t_signal ? d(t + dt).squaredNorm() : 0.0;
    ez += 0.5 * dt * (z_prev + z);
    ed += 0.5 * dt * (d_prev + dd);
    z_prev = z;
    d_prev = dd;
  }
  return std::sqrt(ez / ed);
}

// Frequency response of the (a) system: ζ = Cz x, ẋ = A x + B d.
struct Lti {
  Mat12 A;
  Mat12x4 B;
  Eigen::Matrix<double, 16, 12> Cz;
};

Lti make_lti(const Loop& l, const Matrix4d& Iaa) {
  Lti s;
  const Matrix4d Iinv = Iaa.inverse();
  const Mat4x12 F = -Iinv * l.d.R_inverse * l.P;  // I⁻¹ u = F x
  s.A.setZero();
  s.A.block<4, 12>(0, 0) = l.T1inv * F;
  s.A.block<4, 4>(0, 0) -= l.T1inv * l.d.T2;
  s.A.block<4, 4>(0, 4) -= l.T1inv * l.d.T3;
  s.A.block<4, 4>(4, 0).setIdentity();
  s.A.block<4, 4>(8, 4).setIdentity();
  s.B.setZero();
  s.B.block<4, 4>(0, 0) = l.T1inv * Iinv;
  // ‖ζ‖² = xᵀ Mᵀ WtW M x with M = [1; −R⁻¹P]; Cz = L M with LᵀL = WtW (a square root).
  Eigen::Matrix<double, 16, 12> M;
  M << Mat12::Identity(), -l.d.R_inverse * l.P;
  const Eigen::SelfAdjointEigenSolver<Mat16> es(l.WtW);
  const Mat16 L = es.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal() * es.eigenvectors().transpose();
  s.Cz = L * M;
  return s;
}

struct Svd {
  double sigma;
  Eigen::Matrix<std::complex<double>, 4, 1> v;
};

Svd sigma_max(const Lti& s, double w) {
  using Cd = std::complex<double>;
  const Eigen::Matrix<Cd, 12, 12> jwA = Cd(0, w) * Eigen::Matrix<Cd, 12, 12>::Identity() - s.A.cast<Cd>();
  const Eigen::Matrix<Cd, 16, 4> G = s.Cz.cast<Cd>() * jwA.partialPivLu().solve(s.B.cast<Cd>());
  const Eigen::JacobiSVD<Eigen::Matrix<Cd, 16, 4>> svd(G, Eigen::ComputeFullV);
  return {svd.singularValues()[0], svd.matrixV().col(0)};
}

std::string fmt(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace

double hinf_norm_at_hover(const VehicleParams& nominal, const InnerParams& inner) {
  const Loop loop = make_loop(inner);
  const Lti lti = make_lti(loop, partitioned_model(VehicleState{}, nominal).I_aa);
  double best = 0.0;
  for (int k = 0; k <= 400; ++k) best = std::max(best, sigma_max(lti, 1e-4 * std::pow(10.0, 7.0 * k / 400.0)).sigma);
  return best;
}

L2GainReport measure_l2_gain(const VehicleParams& nominal, const InnerParams& inner, const L2GainOptions& o) {
  L2GainReport rep;
  const Loop loop = make_loop(inner);
  rep.gamma = loop.d.gamma;
  const PartitionedModel hover = partitioned_model(VehicleState{}, nominal);
  const Lti lti = make_lti(loop, hover.I_aa);
  const double slowest = (-lti.A.eigenvalues().real().array()).minCoeff();
  const double tail = std::min(60.0, 12.0 / std::max(slowest, 1e-3));
  const Matrix4d hover_inverse = hover.I_aa.inverse();
  auto frozen = [&](double) { return std::make_pair(hover_inverse, Matrix4d(Matrix4d::Zero())); };

  // Frequency sweep and golden-section refinement of the peak (the (a) system's H∞ norm).
  for (int k = 0; k <= 200; ++k) {
    const double w = 1e-3 * std::pow(10.0, 6.0 * k / 200.0);
    rep.sigma_max_a.emplace_back(w, sigma_max(lti, w).sigma);
  }
  std::size_t best = 0;
  for (std::size_t k = 0; k < rep.sigma_max_a.size(); ++k)
    if (rep.sigma_max_a[k].second > rep.sigma_max_a[best].second) best = k;
  double lo = std::log(rep.sigma_max_a[best > 0 ? best - 1 : 0].first);
  double hi = std::log(rep.sigma_max_a[std::min(best + 1, rep.sigma_max_a.size() - 1)].first);
  const double g = (std::sqrt(5.0) - 1) / 2;
  for (int it = 0; it < 60; ++it) {
    const double a = hi - g * (hi - lo), b = lo + g * (hi - lo);
    if (sigma_max(lti, std::exp(a)).sigma > sigma_max(lti, std::exp(b)).sigma) hi = b; else lo = a;
  }
  const double w_star = std::exp(0.5 * (lo + hi));
  const Svd worst = sigma_max(lti, w_star);
  rep.hinf_norm_a = worst.sigma;
  rep.hinf_norm_frequency_radps = w_star;

  auto sine = [](const Eigen::Matrix<std::complex<double>, 4, 1>& v, double w) {
    return Signal([v, w](double t) {
      Vector4d d;
      for (int i = 0; i < 4; ++i) d[i] = (v[i] * std::exp(std::complex<double>(0, w * t))).real();
      return d;
    });
  };
  // RK4 with at most 0.1 rad of the sinusoid per step (local error ~1e-7), and 1 ms otherwise.
  auto dt_for = [](double w) { return std::min(1e-3, 0.1 / std::max(w, 1e-9)); };
  // 20 periods, at least 10 s and at most 120 s.
  auto sine_length = [](double w) { return std::clamp(20.0 * 2 * M_PI / w, 10.0, 120.0); };
  auto add = [&](const std::string& setting, const std::string& family, const std::string& signal, double w, double gain) {
    rep.measurements.push_back({setting, family, signal, w, gain, rep.gamma});
  };
  const char* axes[4] = {"z", "phi", "theta", "psi"};

  // Band-limited random signals: white Gaussian noise through a first-order low-pass, seeded.
  auto random_signal = [&](double bandwidth, double duration, unsigned seed) {
    const double h = 1e-3;
    const long n = std::lround(duration / h) + 2;
    std::mt19937 gen(seed);
    std::normal_distribution<double> N(0.0, 1.0);
    auto samples = std::make_shared<std::vector<Vector4d>>(n, Vector4d::Zero());
    Vector4d y = Vector4d::Zero();
    const double a = std::exp(-bandwidth * h);
    for (long k = 0; k < n; ++k) {
      for (int i = 0; i < 4; ++i) y[i] = a * y[i] + (1 - a) * N(gen) / std::sqrt(h);
      (*samples)[k] = y;
    }
    return Signal([samples, h](double t) {
      const double s = t / h;
      const long k = std::min<long>(static_cast<long>(s), static_cast<long>(samples->size()) - 2);
      const double f = s - k;
      return Vector4d((1 - f) * (*samples)[k] + f * (*samples)[k + 1]);
    });
  };

  // --- (a) and (a′): error dynamics.
  const double phi_a = 0.3, phi_w = 0.8, th_a = 0.25, th_w = 0.5, yaw_rate = 0.4;
  auto moving = [&](double t) {
    VehicleState s;
    s.euler_rad = Vector3d(phi_a * std::sin(phi_w * t), th_a * std::sin(th_w * t + 1.0), yaw_rate * t);
    s.euler_rate_radps = Vector3d(phi_a * phi_w * std::cos(phi_w * t), th_a * th_w * std::cos(th_w * t + 1.0), yaw_rate);
    const PartitionedModel pm = partitioned_model(s, nominal);
    return std::make_pair(Matrix4d(pm.I_aa.inverse()), Matrix4d(pm.C_aa));
  };
  for (const auto& [setting, model] : {std::pair<std::string, std::function<std::pair<Matrix4d, Matrix4d>(double)>>{"a", frozen},
                                       {"a'", moving}}) {
    for (double len : {0.2, 1.0, 5.0}) {
      for (int i = 0; i < 5; ++i) {
        const Vector4d dir = i < 4 ? Vector4d(Vector4d::Unit(i)) : Vector4d(Vector4d::Ones() / 2.0);
        add(setting, "step", std::string(i < 4 ? axes[i] : "all axes") + ", " + fmt(len) + " s", 0.0,
            simulate_ratio(loop, [dir](double) { return dir; }, len, tail, 1e-3, model));
      }
    }
    for (double bw : {1.0, 10.0, 100.0}) {
      add(setting, "random", "low-pass " + fmt(bw) + " rad/s, 10 s, seed " + std::to_string(o.seed), bw,
          simulate_ratio(loop, random_signal(bw, 10.0, o.seed), 10.0, tail, 1e-3, model));
    }
    const int nf = setting == "a" ? o.sine_frequencies : 8;
    for (int k = 0; k < nf; ++k) {
      const double w = 0.1 * std::pow(10.0, 3.3 * k / (nf - 1));  // 0.1 .. 200 rad/s
      const Svd s = sigma_max(lti, w);
      const double len = sine_length(w);
      add(setting, "sine", "worst direction at this frequency, " + fmt(len) + " s", w,
          simulate_ratio(loop, sine(s.v, w), len, tail, dt_for(w), model));
    }
    const double len = std::clamp(40.0 * 2 * M_PI / w_star, 40.0, 200.0);
    add(setting, "worst-case", "sinusoid at the peak of sigma_max, its input direction, " + fmt(len) + " s", w_star,
        simulate_ratio(loop, sine(worst.v, w_star), len, tail, dt_for(w_star), model));
  }

  // --- (b): the nonlinear loop on the nominal model, d = T1 δ_a on the active generalised forces.
  if (o.include_nonlinear) {
    const double m = nominal.mass_kg, gr = nominal.gravity_mps2;
    auto run_b = [&](const Signal& dsig, double t_signal) {
      UnderactuatedHinf ctl(nominal, inner);
      ActiveReference ref;
      ref.q << 1.0, 0.0, 0.0, 0.5;
      VehicleState s;
      s.position_m = Vector3d(0, 0, 1.0);
      s.euler_rad = Vector3d(0, 0, 0.5);
      using Vec = Eigen::Matrix<double, 12, 1>;
      Vec x;
      x << s.position_m, s.velocity_mps, s.euler_rad, s.euler_rate_radps;
      const double h = 1e-3;
      double ez = 0, ed = 0;
      const long n = std::lround((t_signal + tail) / h);
      for (long k = 0; k < n; ++k) {
        const double t = k * h;
        VehicleState now;
        now.position_m = x.segment<3>(0);
        now.velocity_mps = x.segment<3>(3);
        now.euler_rad = x.segment<3>(6);
        now.euler_rate_radps = x.segment<3>(9);
        const Vector4d integral_before = ctl.error_integral();
        const InnerOutput out = ctl.update(now, ref, h);
        Vec12 xa;
        Vector4d qd;
        qd << now.velocity_mps.z(), now.euler_rate_radps;
        xa << qd - ref.q_dot, out.error, integral_before;
        const Vector4d dnow = t < t_signal ? dsig(t) : Vector4d::Zero();
        ez += h * loop.zeta2(xa);
        ed += h * dnow.squaredNorm();
        auto f = [&](double tau, const Vec& xs) {
          const Vector4d delta = loop.T1inv * (tau < t_signal ? dsig(tau) : Vector4d::Zero());
          const Vector3d eta = xs.segment<3>(6), etad = xs.segment<3>(9);
          Vec dx;
          dx.segment<3>(0) = xs.segment<3>(3);
          dx.segment<3>(3) = rotation_body_to_inertial(eta).col(2) * (out.gamma_a[0] + delta[0]) / m - Vector3d(0, 0, gr);
          dx.segment<3>(6) = etad;
          dx.segment<3>(9) = rotational_acceleration(eta, etad, out.gamma_a.tail<3>() + delta.tail<3>(), nominal);
          return dx;
        };
        x = rk4_step(f, t, x, h);
        if (!x.allFinite()) return std::nan("");
      }
      return std::sqrt(ez / ed);
    };
    const double A = o.amplitude_b;
    for (int i = 0; i < 5; ++i) {
      const Vector4d dir = A * (i < 4 ? Vector4d(Vector4d::Unit(i)) : Vector4d(Vector4d::Ones() / 2.0));
      add("b", "step", std::string(i < 4 ? axes[i] : "all axes") + ", 1 s, amplitude " + fmt(A), 0.0,
          run_b([dir](double) { return dir; }, 1.0));
    }
    const Signal r = random_signal(10.0, 10.0, o.seed);
    add("b", "random", "low-pass 10 rad/s, 10 s, scaled by " + fmt(A) + ", seed " + std::to_string(o.seed), 10.0,
        run_b([r, A](double t) { return Vector4d(A * r(t)); }, 10.0));
    for (int k = 0; k < 8; ++k) {
      const double w = 0.1 * std::pow(10.0, 2.7 * k / 7.0);  // 0.1 .. 50 rad/s (the 1 kHz loop's range)
      const Svd s = sigma_max(lti, w);
      const double len = sine_length(w);
      const Signal sg = sine(s.v, w);
      add("b", "sine", "worst (a) direction at this frequency, amplitude " + fmt(A) + ", " + fmt(len) + " s", w,
          run_b([sg, A](double t) { return Vector4d(A * sg(t)); }, len));
    }
    const double len = std::clamp(40.0 * 2 * M_PI / w_star, 40.0, 200.0);
    const Signal sg = sine(worst.v, w_star);
    add("b", "worst-case", "the (a) worst case, amplitude " + fmt(A) + ", " + fmt(len) + " s", w_star,
        run_b([sg, A](double t) { return Vector4d(A * sg(t)); }, len));
  }
  return rep;
}

}  // namespace quadtrack
