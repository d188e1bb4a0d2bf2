# Two cart computers for the cart tests (sourced after lib.sh): network namespaces "cart-a" and "cart-b" joined by
# a veth pair (10.77.0.1 and 10.77.0.2), multicast routed over the pair and on lo, no other interface: nothing
# leaves this machine. One supervisord per namespace, generated from the cart file by mocart-cart. The namespaces
# and the supervisors (by PID; they stop their own children) are removed when the test ends.
[[ $(id -u) == 0 ]] || { echo "SKIP: the cart tests need root (named network namespaces, veth pairs)"; exit 0; }
command -v supervisord > /dev/null || fail "supervisord not installed (scripts/setup.sh installs Debian's supervisor)"
NS_A="mocart-$$-a"; NS_B="mocart-$$-b"
CART="$ROOT/tools/mocart-cart"
SUP_PIDS=()
cart_cleanup() {
  for p in "${SUP_PIDS[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${SUP_PIDS[@]}"; do for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done; done
  for p in "${SUP_PIDS[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
  ip netns del "$NS_A" 2>/dev/null || true
  ip netns del "$NS_B" 2>/dev/null || true
  for p in "${STARTED[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
  rm -rf "$WORK"
}
trap cart_cleanup EXIT
in_a() { ip netns exec "$NS_A" "$@"; }
in_b() { ip netns exec "$NS_B" "$@"; }

make_namespaces() {
  ip netns add "$NS_A"; ip netns add "$NS_B"
  ip link add va netns "$NS_A" type veth peer name vb netns "$NS_B"
  local ns dev addr
  for ns in "$NS_A:va:10.77.0.1" "$NS_B:vb:10.77.0.2"; do
    IFS=: read -r n dev addr <<< "$ns"
    ip -n "$n" link set lo up
    ip -n "$n" addr add "$addr/24" dev "$dev"
    ip -n "$n" link set "$dev" up multicast on
    ip -n "$n" route add 224.0.0.0/4 dev "$dev"
    ip netns exec "$n" sysctl -qw net.core.rmem_max=8388608 2>/dev/null || true
  done
  ip -n "$NS_A" link show va | grep -q "state UP\|LOWER_UP" || fail "the veth pair is not up"
}

# The cart file of the tests: drivers on cart-a, recorder and estimator on cart-b. $1: extra driver args.
write_cart() {
  local sim_args="$1"
  cat > cart.yaml <<YAML
cart:
  name: test-cart
  lcm_url: udpm://239.255.76.67:7667?ttl=1&recv_buf_size=4194304
  state_dir: $WORK/state
  log_dir: $WORK/logs
  recordings: $WORK/sessions
  supervisor:
    port: 9001
    username: mocart
    password: test-password-1
hosts:
  - name: cart-a
    address: 10.77.0.1
    processes:
      - {name: encoders, program: mocart-encoders, args: [$sim_args], finite: true}
      - {name: gyro, program: mocart-gyro, args: [$sim_args], finite: true}
      - {name: mocap, program: mocart-mocap, args: [$sim_args], finite: true}
  - name: cart-b
    address: 10.77.0.2
    processes:
      - {name: recorder, program: mocart-record}
      - {name: estimator, program: mocart-estimator}
YAML
}

start_supervisors() {
  in_a "$CART" supervisord cart.yaml --host cart-a > sup-a.out 2>&1 & SUP_PIDS+=($!)
  in_b "$CART" supervisord cart.yaml --host cart-b > sup-b.out 2>&1 & SUP_PIDS+=($!)
  local i
  for i in $(seq 100); do
    in_b "$CART" status cart.yaml --once > /dev/null 2>&1 && return 0
    sleep 0.1
  done
  cat sup-a.out sup-b.out >&2
  fail "the supervisors did not come up"
}

# supervisorctl on a host: ctl a|b ARGS...
ctl() {
  local h="$1"; shift
  "ip" netns exec "mocart-$$-$h" supervisorctl -c "$WORK/logs/cart-$h/supervisord.conf" -p test-password-1 "$@"
}
