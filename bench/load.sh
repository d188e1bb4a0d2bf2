# The benchmarks' load (sourced): one core kept busy, and another process writing 1 MiB blocks with fsync to a file
# on the same disk as the logs. start_load DIR starts both and appends their PIDs to the array `pids`; the caller
# kills them by PID (and removes DIR/fsync-load.bin) when it is done.
start_load() {
  local dir="$1"
  bash -c 'while :; do :; done' & busy=$!; pids+=("$busy")
  "$ROOT/.venv/bin/python" - "$dir/fsync-load.bin" <<'PY' & fsyncer=$!; pids+=("$fsyncer")
import os, sys
buf = b"\0" * (1 << 20)
fd = os.open(sys.argv[1], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
n = 0
while True:
    os.write(fd, buf); os.fsync(fd); n += 1
    if n % 256 == 0: os.lseek(fd, 0, os.SEEK_SET)
PY
  echo "load: busy loop pid $busy, fsync writer pid $fsyncer ($dir/fsync-load.bin); $(nproc) cores"
}
