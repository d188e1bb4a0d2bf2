// mocart-c3d's logic: C3D files of every processor type (Intel, DEC, SGI/MIPS) for users' archives. info() says
// what a file holds (processor, frames, rate, markers, events, as mocart reads it: readC3d, which converts a DEC or
// MIPS file to Intel before ezc3d reads it); toIntel() writes an Intel copy other tools can open; dump() prints
// every frame as readC3d returns it, at full precision (the tests compare files of different processors with it).
// Errors: mocart::InputError (file, offset, what was expected).
#pragma once

#include <string>

namespace mocart::tools::c3dtool {

/// The file's processor, header and conversion facts and readC3d's reading (frames, rate, units, markers, events).
std::string info(const std::string& path);

/// Writes IN rewritten as an Intel C3D to OUT; returns the conversion report (one line per fact).
std::string toIntel(const std::string& in, const std::string& out);

/// readC3d's reading of the file, everything, values with 9 significant digits (float-exact): "rate", "units",
/// "label", "event" lines, then per frame "frame i t" and per marker "m x y z residual" (metres; nan if not seen).
std::string dump(const std::string& path);

}  // namespace mocart::tools::c3dtool
