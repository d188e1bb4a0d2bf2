# Progress lines for the scripts (sourced), in the spirit of files/include/mocart/progress.hpp: on a terminal one
# line redrawn in place at most every 0.5 s, otherwise (a pipe, CI's log) a new line every 10 s; nothing when
# MOCART_PROGRESS=0. They go to stdout, where the scripts' own "[build] ..." lines go.
#   progress_build WHAT LOG CMD...   runs a build command (cmake --build ...), its whole output into LOG, and shows
#                                    ninja's [n/N]: "[build] 120/235 (51 %), 1 min 10 s, ~1 min left"; returns its
#                                    exit code
#   progress_count WHAT TOTAL        reads one line per item done on stdin: "[protocol] 12/30 (40 %), 31 s, ~47 s
#                                    left (last line read)"
#   progress_duration SECONDS        "1 min 10 s"

progress_duration() {
  local s=$1
  if ((s < 60)); then echo "$s s"; elif ((s < 3600)); then echo "$((s / 60)) min $((s % 60)) s"; else
    echo "$((s / 3600)) h $(((s % 3600) / 60)) min"; fi
}

# "~N s" below a minute, "~N min" rounded, beyond.
_progress_eta() {
  local s=$1
  if ((s < 60)); then echo "~$((s < 1 ? 1 : s)) s"; else echo "~$(((s + 30) / 60)) min"; fi
}

_progress_now_ms() { local t=${EPOCHREALTIME/[.,]/}; echo $((t / 1000)); }

# _progress_line WHAT DONE TOTAL START_MS [NOTE]
_progress_line() {
  local what=$1 n=$2 total=$3 start=$4 note=${5:-} now el line
  now=$(_progress_now_ms); el=$(((now - start) / 1000))
  if ((total > 0)); then
    line="[$what] $n/$total ($((100 * n / total)) %), $(progress_duration "$el")"
    ((n > 0 && n < total)) && line+=", $(_progress_eta $(((now - start) * (total - n) / n / 1000))) left"
  else
    line="[$what] $n, $(progress_duration "$el")"
  fi
  [[ -n $note ]] && line+=" ($note)"
  echo "$line"
}

# _progress_show LINE TTY PREV_LEN_VAR: prints LINE (redrawn with \r on a terminal, padded over the previous one)
_progress_show() {
  local line=$1 tty=$2
  if [[ $tty == 1 ]]; then
    local pad=$((_progress_prev_len - ${#line}))
    ((pad < 0)) && pad=0
    printf '\r%s%*s' "$line" "$pad" ''
    _progress_prev_len=${#line}
  else
    printf '%s\n' "$line"
  fi
}

progress_build() {
  local what=$1 log=$2
  shift 2
  local quiet=0 tty=0 period=10000 start last now n=0 total=0 shown=0 line fd rc pid
  [[ ${MOCART_PROGRESS:-1} == 0 ]] && quiet=1
  [[ -t 1 ]] && { tty=1; period=500; }
  _progress_prev_len=0
  start=$(_progress_now_ms); last=$start
  exec {fd}> "$log"
  while IFS= read -r line; do
    printf '%s\n' "$line" >&"$fd"
    [[ $quiet == 1 ]] && continue
    if [[ $line =~ ^\[([0-9]+)/([0-9]+)\]\  ]]; then
      n=${BASH_REMATCH[1]}; total=${BASH_REMATCH[2]}
      now=$(_progress_now_ms)
      if ((now - last >= period)); then
        last=$now; shown=1
        _progress_show "$(_progress_line "$what" "$n" "$total" "$start")" "$tty"
      fi
    fi
  done < <("$@" 2>&1)
  pid=$!
  rc=0; wait "$pid" || rc=$?
  exec {fd}>&-
  # The end, if anything was shown (a quick or no-op build stays as quiet as before).
  if [[ $quiet != 1 && $shown == 1 ]]; then
    local el=$((($(_progress_now_ms) - start) / 1000)) verdict="done"
    [[ $rc != 0 ]] && verdict="stopped at $n/$total"
    _progress_show "[$what] $verdict: $total steps in $(progress_duration "$el")" "$tty"
    [[ $tty == 1 ]] && printf '\n'
  fi
  return "$rc"
}

progress_count() {
  local what=$1 total=$2 quiet=0 tty=0 period=10000 start last n=0 line now
  [[ ${MOCART_PROGRESS:-1} == 0 ]] && quiet=1
  [[ -t 1 ]] && { tty=1; period=500; }
  _progress_prev_len=0
  start=$(_progress_now_ms); last=$start
  while IFS= read -r line; do
    n=$((n + 1))
    [[ $quiet == 1 ]] && continue
    now=$(_progress_now_ms)
    if ((now - last >= period || n == total)); then
      last=$now
      _progress_show "$(_progress_line "$what" "$n" "$total" "$start" "$line")" "$tty"
    fi
  done
  if [[ $quiet != 1 && $tty == 1 && $_progress_prev_len -gt 0 ]]; then printf '\n'; fi
  return 0
}
