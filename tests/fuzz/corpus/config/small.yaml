cart:
  wheel_separation_m: 0.55
estimator:
  markers_method: odom
  inputs: [encoders, gyro]
  foot:
    kalman:
      gate_sigma: 4
drivers:
  mocap:
    rotation_rpy_deg: [90, 0, 0]
    port: 22223
lcm:
  url: "memq://"
