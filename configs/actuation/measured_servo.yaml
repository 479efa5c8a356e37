# Example of a measured servo waveform: one period of tracked horn angles (measured_servo.csv,
# columns phase_rad,angle_rad; a synthetic stand-in with offset, lag and noise). The mean is
# removed, the phase shifted so w(0) = 0 on a rising crossing, and the curve scaled to max |w| = 1;
# amplitude_rad then sets the peak angle. Use it with --set actuation=measured_servo.
mode: absolute
amplitude_rad: 0.4799655442984406  # 11 pi / 72 rad = 27.5 deg (published)
omega_rad_s: 15.7                  # [rad/s] (published)
waveform:
  shape: table
  file: measured_servo.csv          # relative to this file
provenance:
  source: estimated
  note: "synthetic example of a tracked servo curve; replace with your own measurement"
  values:
    mode: derived
    amplitude_rad: published
    omega_rad_s: published
    waveform.phase_rad: estimated  # synthetic samples (measured_servo.csv)
    waveform.angle_rad: estimated
