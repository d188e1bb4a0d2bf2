// The estimator's checkpoint file (core/checkpoint.hpp has its bytes): read whole, written atomically (a temporary
// file beside it, fsync, rename, fsync of the directory), so a crash at any instant leaves the old or the new one.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace mocart {

/// The file's bytes; nullopt with *missing = true if it does not exist, or with error set if it cannot be read.
std::optional<std::vector<uint8_t>> readCheckpointFile(const std::string& path, bool* missing, std::string* error);
/// Writes bytes to path atomically. False with error set if any step failed (the old file, if any, is kept).
bool writeCheckpointFile(const std::string& path, const std::vector<uint8_t>& bytes, std::string* error);
/// The checkpoint path the estimator uses: the option if given, else $MOCART_STATE_DIR/estimator.ckpt when that is
/// set and not empty, else empty (nothing persisted).
std::string checkpointPath(const std::string& option, const char* state_dir_env);

}  // namespace mocart
