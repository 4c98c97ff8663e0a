#pragma once
// Choosing the inner loop's H∞ weights for a vehicle's authority (`quadtrack design`).
//
// At hover (η = η̇ = 0, so C_aa = 0 and I_aa = diag(m, I_xx, I_yy, I_zz)) channel i of eq. 27 with its own
// eq. 28 weights is the linear loop ë = −K_D ė − K_P e − K_I ∫e with
//     K_D = σ/ω1 + b,   K_P = ω3/ω1 + σ·b/ω1,   K_I = ω3·b/ω1,   σ = √(ω2² + 2 ω1 ω3),   b = 1/(I ω_u²),
// I the channel's entry of I_aa. Its characteristic polynomial factors as
//     (s + b)·(s² + (σ/ω1)·s + ω3/ω1):
// ω1, ω2, ω3 place two poles p1, p2 that do not depend on the vehicle, and ω_u places one pole at −b that
// grows as 1/I. That pole is why one set of weights cannot fit every vehicle: the paper's ω_u = 1.5 puts it at
// −111 rad/s on the paper's vehicle and at −3.1·10⁴ rad/s on a Crazyflie (docs/ROTOR_FLIGHT.md). Scaling
// ω2 → λω2, ω3 → λ²ω3 scales σ by λ and p1, p2 by λ (the "shape" of the response is kept).
//
// The design, channel by channel, from the scenario's ω1, ω2, ω3 (the shape), an error envelope e and the
// authority a at hover (what the allocator can add to the hover command in that channel alone):
//  1. the pole limit p_max = min(lag_fraction / T_m, rate_fraction · f_inner): with a first-order motor lag T_m
//     a loop crossing over at p keeps 90° − atan(p·T_m) of phase margin, 45° at lag_fraction = 1; the rate
//     bound keeps p·Δt small for the inner loop's sampling (0.2 at rate_fraction = 0.2);
//  2. λ = min(1, p_max/|p_fast|, √(a / (2 I·p1·p2·e))): the shape poles within the pole limit, and the
//     shape alone (b → 0, where the step demand is I·p1 p2·e) using at most half the authority (a
//     limit within 1e-12 of 1 counts as 1, so the design of its own output keeps every weight);
//  3. b = the largest b ≤ p_max whose step response from the envelope (e(0) = e, ė(0) = ∫e(0) = 0)
//     demands at most the authority: max_t I·|ë(t)| ≤ authority_fraction · a (bisection on the exact
//     response of the linear loop; the demand is increasing in b);
//  4. ω_u = 1/√(I·b); γ = ω_u,max · (γ/ω_u of the input weights), so the Theorem's γ > ω_u holds on every
//     channel (γ cancels from the gains, eq. 27).
// The result is checked by synthesize_hinf (the Theorem's conditions). The choice of criterion and its
// defaults are in docs/CONTROLLERS.md, "Designing the weights".
#include <array>
#include <complex>
#include <string>

#include "control/hinf_synthesis.hpp"
#include "model/actuator.hpp"
#include "model/vehicle.hpp"

namespace quadtrack {

/// What the actuator can add to the hover command in each active coordinate alone [N, N·m, N·m, N·m]
/// (symmetric: the smaller of the two directions), at the nominal hover thrust m·g.
Vector4d hover_authority(const VehicleParams& nominal, const ActuatorParams& actuator);

struct WeightDesignOptions {
  Vector4d envelope{0.5, 0.3, 0.3, 3.141592653589793};  ///< error envelope [m, rad, rad, rad]
  double authority_fraction = 1.0;  ///< the share of the authority the envelope may demand, in (0, 1]
  double lag_fraction = 1.0;        ///< fastest pole ≤ lag_fraction / T_m (45° phase margin at 1)
  double rate_fraction = 0.2;       ///< fastest pole ≤ rate_fraction · inner-loop rate [rad/s per Hz]
  double motor_time_constant_s = 0.0;  ///< T_m (0: no lag bound)
  double inner_rate_hz = 1000.0;

  void validate() const;  ///< throws std::invalid_argument naming the option
};

/// One channel's design and what the input weights would have asked for.
struct ChannelWeightDesign {
  double inertia = 0;        ///< I of the channel (m for z)
  double envelope = 0;       ///< e
  double authority = 0;      ///< a
  double pole_limit = 0;     ///< p_max [rad/s]
  double lambda = 1;         ///< shape scale
  double b = 0;              ///< the ω_u pole [rad/s]
  std::string limited_by;    ///< "authority" or "pole limit": what fixed b
  double demand_input = 0;   ///< peak step demand of the input weights [N or N·m]
  double demand_design = 0;  ///< peak step demand of the designed weights
  std::array<std::complex<double>, 3> poles_input{}, poles_design{};  ///< hover poles, most negative first [rad/s]
};

struct WeightDesign {
  HinfChannelWeights input;   ///< the weights the scenario had (uniform for eq. 28)
  HinfChannelWeights design;  ///< the designed weights
  std::array<ChannelWeightDesign, 4> channels;
};

/// The poles of the hover loop ë = −k_d ė − k_p e − k_i ∫e (roots of s³ + k_d s² + k_p s + k_i), most
/// negative real part first (`gains` and `design` print them).
std::array<std::complex<double>, 3> hover_loop_poles(double k_d, double k_p, double k_i);

/// Peak over t ≥ 0 of I·|ë(t)| for the hover loop ë = −k_d ė − k_p e − k_i ∫e started at e(0) = e0,
/// ė(0) = ∫e(0) = 0 (exact response, matrix exponential, on a geometric time grid out to 10 slowest time
/// constants). The loop must be stable.
double step_demand_peak(double inertia, double k_d, double k_p, double k_i, double e0);

/// The design above. `input` gives the shape (ω1, ω2, ω3) and the γ/ω_u ratio per channel. Throws
/// std::invalid_argument when a channel has no authority at hover or no integral weight (ω3 = 0), and
/// HinfInfeasible when the result fails the Theorem.
WeightDesign design_hinf_weights(const VehicleParams& nominal, const Vector4d& authority, const HinfChannelWeights& input,
                                 const WeightDesignOptions& options);

}  // namespace quadtrack
