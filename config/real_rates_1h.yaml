# config/real_rates.yaml for an hour: the same rates, phases and 50 markers, 36 laps of the rectangle (~100 s a lap,
# about 61 minutes in all). For the offline benchmark (bench/offline.sh):
#   build/bin/mocart-simlog --sim rectangle_cw --seed 1 --config config/real_rates_1h.yaml --out /tmp/real_1h.lcmlog
sim:
  laps: 36                # times round the closed path; needs rectangle_cw/ccw (or a closed file path)
  encoders:
    rate_hz: 100
    phase_s: 0
  gyro:
    rate_hz: 1000
    phase_s: 0.00037
  mocap:
    rate_hz: 200
    phase_s: 0.0019
    extra_markers: 43
drivers:
  gyro:
    protocol: kvh_format_a
    baud: 921600
    rate_hz: 1000
