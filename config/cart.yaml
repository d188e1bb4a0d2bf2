# A cart file: the cart's computers and the processes each runs (docs/cart.md has every key).
# mocart-cart reads it: `tools/mocart-cart check config/cart.yaml` prints what each host would run.
# This example: a simulated straight 20 m session on two computers (drivers on cart-a, recorder and estimator on
# cart-b). On a real cart the drivers get their devices from the session config (drivers: section), not --sim.
cart:
  name: demo-cart
  lcm_url: udpm://239.255.76.67:7667?ttl=1   # every process's bus; a TTL of 1 crosses the cart's own switch
  # bin_dir: ../build/bin                     # where the mocart programs are (default: <repo>/build/bin)
  # config: session.yaml                      # the session config every process gets as --config (default: none)
  state_dir: /var/lib/mocart/state            # per host (<state_dir>/<host>): survives restarts; cleared per session
  log_dir: /var/log/mocart                    # per host (<log_dir>/<host>): supervisord's and each process's output
  recordings: /var/lib/mocart/sessions        # on the recorder's host: one folder per session
  clock_warn_us: 2000                         # warn when a host's clock is further than this from the recorder's, us
  supervisor:
    port: 9001                                # each host's supervisord XML-RPC port, on its address below only
    username: mocart
    password_file: /etc/mocart/supervisor.pass   # (or password: ...; at least 8 characters)
hosts:
  - name: cart-a
    address: 10.77.0.1                        # the address its supervisor listens on and is reached at
    processes:
      - {name: encoders, program: mocart-encoders, args: [--sim, straight_20m, --session, bus], finite: true}
      - {name: gyro, program: mocart-gyro, args: [--sim, straight_20m, --session, bus], finite: true}
      - {name: mocap, program: mocart-mocap, args: [--sim, straight_20m, --session, bus], finite: true}
  - name: cart-b
    address: 10.77.0.2
    processes:
      # Each process runs under mocart-respawn, which starts it again the moment it exits (restart: unexpected, the
      # default: after any exit but 0; always; never). A crash loop is held back, not restarted forever:
      # crash_loop_exits: 5 and crash_loop_window_s: 10 (the defaults) stop it at its 5th exit within 10 s.
      - {name: recorder, program: mocart-record, restart: always}
      - {name: estimator, program: mocart-estimator, restart: always}
