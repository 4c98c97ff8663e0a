# The hummingbird preset (RotorPy's AscTec Hummingbird, its rotor table and spin) on a helix, started on
# its path at hover, with no uncertainty and no disturbances: the scenario python/examples/rotorpy_loop.py
# flies inside RotorPy's own loop, and docs/ROTOR_FLIGHT.md ("Beside RotorPy") flies in quadtrack, each with
# aerodynamics off and on (--set vehicle.aero.enabled=true), to compare the two simulators like for like.
name: rotorpy_helix
duration_s: 10
vehicle: {preset: hummingbird}
initial_state: {position_m: [0.5, 0, 1.0]}
reference:
  type: helix
  center_m: [0, 0]
  radius_m: 0.5
  angular_rate_radps: 1.0
  phase_rad: 0
  z0_m: 1.0
  climb_rate_mps: 0.1
  yaw_rad: 0
controller:
  type: underactuated_hinf
  # The paper's weights and cascade, as the stored RotorPy flights (docs/data/rotorpy_tracking.json) flew
  # them: this scenario compares the two simulators, not the weights (a preset's default is the design's).
  defaults: paper
simulation: {dt_s: 0.001, log_rate_hz: 100}
