# The realistic benchmark scenario (issue 12): a real cart's sensor rates, phases that are not aligned, and a
# full-body marker set. Everything else is the built-in defaults (config/session.yaml).
#   tools/mocart-session --sim rectangle_cw --seed 1 --speed 1 --config config/real_rates.yaml --out /tmp/rr
# An hour of it (36 laps of the rectangle): config/real_rates_1h.yaml. Encoders at 1000 Hz: set
# sim.encoders.rate_hz to 1000 (phase_s must then stay below 0.001 s) and, for a real MCU on a UART, a baud of at
# least 460800 (23-byte frames: 230 kbit/s at 1000 Hz; 115200 carries at most 500 Hz). docs/simulation.md.
sim:
  encoders:
    rate_hz: 100          # Hz: the encoder MCU's latch rate (100-1000 Hz on real carts)
    phase_s: 0            # s: the latches start on the session's second
  gyro:
    rate_hz: 1000         # Hz: a KVH DSP-1750 in Format A
    phase_s: 0.00037      # s: 0.37 ms after the encoders' latches
  mocap:
    rate_hz: 200          # Hz: Qualisys at 200 frames/s
    phase_s: 0.0019       # s: 1.9 ms after the encoders' latches
    extra_markers: 43     # 7 named (feet, pelvis) + 43 on the body = 50 markers a frame
drivers:
  gyro:
    protocol: kvh_format_a
    baud: 921600          # Bd: a KVH 1750's default; 36-byte frames at 1000 Hz are 360 kbit/s (115200 carries 320 Hz)
    rate_hz: 1000         # Hz: the rate the KVH is set to output
