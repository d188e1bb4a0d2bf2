# config/real_rates.yaml for an hour: the same rates, phases and 50 markers, 39 laps of the rectangle (93 s a lap,
# about 61 minutes in all). For the offline benchmark (bench/offline.sh):
#   build/bin/mocart-simlog --sim rectangle_cw --seed 1 --config config/real_rates_1h.yaml --out /tmp/real_1h.lcmlog
sim:
  laps: 39                # times round the closed path (93 s a lap): 3638 s; needs a closed path (rectangle_cw/ccw)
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
