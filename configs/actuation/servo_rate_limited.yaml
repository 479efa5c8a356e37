# A rate-limited position servo (docs/model.md §3.1) of the robot's micro-servo class, commanded
# with a square wave: it ramps at its maximum rate and dwells at the end stops, a trapezoid by
# itself. max_rate_rad_s and time_constant_s are fitted by `make fit-servo` (least squares, a lag
# allowed) so that the achieved angle at 15.7 rad/s matches the shipped trapezoid (beta = 3);
# that target is itself an estimate, so the values are estimated. Use it with
# --set actuation=servo_rate_limited.
mode: absolute                     # head link angle prescribed (derived, as configs/actuation/default.yaml)
amplitude_rad: 0.4799655442984406  # 11 pi / 72 rad = 27.5 deg (published)
omega_rad_s: 15.7                  # period 0.4 s (published)
waveform:
  shape: square                    # the command a hobby servo is given (estimated)
  beta: 25.0                       # switch within ~2/25 rad of phase: a near-step, smooth (estimated)
servo:
  model: rate_limited
  time_constant_s: 0.0093          # [s] fitted: the rounding into the end stops (estimated)
  max_rate_rad_s: 18.6             # [rad/s] fitted: the ramps (estimated); above the 5-11 rad/s of a
                                   # typical micro servo's no-load rate, see docs/parameters.md
provenance:
  source: estimated
  note: "servo fitted to the estimated trapezoid (beta = 3) at 15.7 rad/s by make fit-servo: residual rms 1.04 deg (3.8 % of A)"
  values:
    mode: derived
    amplitude_rad: published
    omega_rad_s: published
    waveform.shape: estimated
    waveform.beta: estimated
    servo.time_constant_s: estimated
    servo.max_rate_rad_s: estimated
