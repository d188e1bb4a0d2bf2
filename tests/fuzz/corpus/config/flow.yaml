{cart: {counts_per_rev: 2048}, sim: {gyro: {rate_hz: 200}}, drivers: {gyro: {protocol: dsp3000, sign: -1, raw_capture: true}}}
