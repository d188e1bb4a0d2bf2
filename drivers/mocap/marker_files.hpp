// Forwards to io's marker file readers (mocart/io/marker_files.hpp) for code that still includes them by this name.
#pragma once

#include "mocart/io/marker_files.hpp"
