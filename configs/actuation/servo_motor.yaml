# A DC-motor servo (docs/model.md §3.1) of the robot's micro-servo class: a PD position loop whose
# torque is limited by the motor envelope |tau| <= stall (1 - |rate| / no_load). The head angle is
# a degree of freedom; in absolute mode (the paper's idealisation, not a physical mounting) the
# torque acts between the world and the head link, in relative mode between links N-1 and N.
# kp, kd and the no-load rate are fitted by `make fit-servo` (body (3,5,4) on cardboard, absolute
# mode, square command) so that the achieved angle at 15.7 rad/s matches the shipped trapezoid
# (beta = 3); the stall torque and rotor inertia are held at class estimates (the achieved angle
# cannot tell a stronger motor from a faster one). Use it with --set actuation=servo_motor.
mode: absolute                     # (derived, as configs/actuation/default.yaml)
amplitude_rad: 0.4799655442984406  # 11 pi / 72 rad = 27.5 deg (published)
omega_rad_s: 15.7                  # period 0.4 s (published)
waveform:
  shape: square                    # the command a hobby servo is given (estimated)
  beta: 25.0                       # a near-step, smooth (estimated)
servo:
  model: motor
  kp_N_m_per_rad: 0.91             # [N m/rad] fitted (estimated)
  kd_N_m_s_per_rad: 0.0154         # [N m s/rad] fitted (estimated)
  stall_torque_N_m: 0.18           # [N m] SG90/MG90S class, 1.8-2.2 kg cm datasheet figures (estimated)
  no_load_rate_rad_s: 20.2         # [rad/s] fitted (estimated): about twice a micro servo's 5-11 rad/s
  rotor_inertia_kg_m2: 5.0e-5      # [kg m^2] ~5e-9 kg m^2 rotor x (gear ratio ~100)^2 (estimated)
provenance:
  source: estimated
  note: "PD gains and no-load rate fitted to the estimated trapezoid (beta = 3) at 15.7 rad/s by make fit-servo: residual rms 0.82 deg (3.0 % of A); stall torque and rotor inertia are class estimates"
  values:
    mode: derived
    amplitude_rad: published
    omega_rad_s: published
    waveform.shape: estimated
    waveform.beta: estimated
    servo.kp_N_m_per_rad: estimated
    servo.kd_N_m_s_per_rad: estimated
    servo.stall_torque_N_m: estimated
    servo.no_load_rate_rad_s: estimated
    servo.rotor_inertia_kg_m2: estimated
