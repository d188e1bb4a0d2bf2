#!/usr/bin/env bash
# Given mocart's generated jar, lcm-spy's own type database (lcm.spy.LCMTypeDatabase, what lcm-spy uses to decode)
# finds a class for every mocart fingerprint in a log and decodes every message with it: in the log as mocart's
# writers write it (log chunks: lcm-logplayer replays those to lcm-spy as log_chunk_t) and in its plain form
# (mocart-upgrade --no-chunks; what mocart-playback publishes).
source "$(dirname "$0")/lib.sh"
JAR="$ROOT/build/lcmtypes/mocart_lcmtypes.jar"
LCMJAR="$SITE/share/java/lcm.jar"
[[ -f "$JAR" ]] || fail "jar not built"
"$BIN/mocart-simlog" --sim straight_20m --seed 1 -o sim.lcmlog 2>/dev/null
"$BIN/mocart-offline" sim.lcmlog -o est.chunks.lcmlog 2>/dev/null
"$BIN/mocart-upgrade" --no-chunks est.chunks.lcmlog -o est.lcmlog 2>/dev/null
mkdir -p cls
javac -d cls -cp "$LCMJAR" "$ROOT/tests/integration/SpyTypes.java"
java -cp "cls:$LCMJAR:$JAR" SpyTypes est.chunks.lcmlog > chunks.out || { cat chunks.out; fail "java decode failed"; }
grep -q "undecoded 0" chunks.out || { cat chunks.out; fail "some messages of the chunked log had no class"; }
grep -q "LOG_CHUNK mocart.log_chunk_t" chunks.out || { cat chunks.out; fail "log_chunk_t not found by lcm-spy's type database"; }
java -cp "cls:$LCMJAR:$JAR" SpyTypes est.lcmlog > java.out || { cat java.out; fail "java decode failed"; }
cat java.out
grep -q "undecoded 0" java.out || fail "some messages had no class"
grep -q "CART_POSE_FOOT mocart.cart_pose_t" java.out || fail "cart_pose_t not found by lcm-spy's type database"
pass "lcm-spy's type database decodes every mocart channel"
