// mocart-record OUT.lcmlog [options]: record the LCM bus into an event log that cannot fall behind.
// The logic is in recorder.cpp (mocart::recorder::Recorder); this only parses the options.
#include "mocart/cli.hpp"
#include "mocart/recorder.hpp"

int main(int argc, char** argv) {
  CLI::App app{"mocart-record: record every LCM message into an event log, losing none (docs/processes.md)"};
  mocart::recorder::Options o;
  app.add_option("out", o.out, "output log (split files: OUT.00001.lcmlog, ...)")->required();
  app.add_option("--lcm-url", o.lcm_url,
                 "LCM URL (default lcm.url of --config, else $LCM_DEFAULT_URL, else LCM's default)");
  app.add_option("--config", o.config_path,
                 "session config (YAML, docs/config.md): lcm.url; the file goes into the metadata")
      ->check(CLI::ExistingFile);
  app.add_option("--channels", o.channels, "channels to record (regex, default .*)");
  auto* rb = app.add_option("--recv-buf-mb", o.recv_buf_mb,
                            "socket receive buffer to ask for, MiB (default 32; replaces recv_buf_size in the URL)");
  app.add_option("--max-queue-mb", o.max_queue_mb,
                 "memory cap of the queue, MiB (default 256); beyond it messages are dropped and counted");
  app.add_option("--fsync-s", o.fsync_s, "flush + fdatasync interval, s (default 1)");
  app.add_option("--split-mb", o.split_mb, "start a new file beyond this size, MB (default 0: never)");
  app.add_option("--split-s", o.split_s, "start a new file after this long, s (default 0: never)");
  app.add_option("--priority", o.priority, "SCHED_RR priority of the receive thread if permitted (default 20; 0: off)");
  app.add_option("--status-s", o.status_s, "RECORDER_STATUS interval, s (default 1)");
  app.add_flag("-f,--force", o.force, "overwrite existing files (default: refuse)");
  bool no_chunks = false;
  app.add_flag("--no-chunks", no_chunks,
               "write every message as an event of its own (a plain LCM log), not packed in LOG_CHUNK events");
  std::string session;
  app.add_option("--session", session,
                 "`bus`: OUT is a folder; record into OUT/<session_id>/session.lcmlog of the cart's session "
                 "(CART_SESSION, docs/cart.md); restarted in the same session, continue in the next split file")
      ->check(CLI::IsMember({"bus"}));
  MOCART_PARSE(app, argc, argv);
  o.recv_buf_given = rb->count() > 0;
  o.chunks = !no_chunks;
  o.join_session = !session.empty();
  o.command_line = mocart::recorder::quoteCommandLine(argc, argv);
  mocart::setupLogging("mocart-record");
  mocart::installStopHandler();
  return mocart::guardedMain([&] { return mocart::recorder::recordUntilStopped(o); });
}
