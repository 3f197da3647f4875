// Frame patterns in file names and frame ranges, as FX pipelines write them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace aniso {

/// True when `path` holds a frame token: `$F`, `$F2`..`$F9` (Houdini), `#`..`#########`
/// (a run of '#', width = run length), or printf-style `%d` / `%04d`.
bool hasFramePattern(const std::string& path);

/// Replaces every frame token in `pattern` by `frame`, zero-padded to the token's width
/// (`$F4` -> 0012, `####` -> 0012, `%04d` -> 0012, `$F` -> 12). Negative frames are padded as
/// printf's `%04d` pads them: the width counts the '-' (-12 -> `-012`, -1234 -> `-1234`). A
/// path without a token is returned unchanged.
std::string expandFramePattern(const std::string& pattern, std::int64_t frame);

/// Parses a frame list: `12`, `1-240`, `1-240x2` (step 2), `1-10,20,30-40` (union, in the
/// order given, duplicates removed). Throws UsageError naming the text on bad syntax,
/// a step < 1 or end < start.
std::vector<std::int64_t> parseFrameRange(const std::string& text);

}  // namespace aniso
