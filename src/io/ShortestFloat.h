// The shortest text of a float that reads back as the same float: the bytes of
// std::to_chars(first, last, x) (no format, no precision), in fewer instructions for the floats
// of a mesh's positions.
//
// std::to_chars (libstdc++'s Ryu) takes about 350 instructions a float; the OBJ writer formats
// three per vertex. For 2^-24 <= |x| < 2^16 every number of the shortest-digit search fits in 64
// bits without Ryu's tables (the value, its rounding interval and the power of ten are exact
// integers), about a third of the instructions; other floats (0, tiny, huge, NaN, infinities)
// go to std::to_chars. The same bytes as std::to_chars for every float of the fast range: checked
// for all of them (tools/mesh_bench/shortest_float_check, bench/profile.md), and on samples of
// every binade by the unit tests.
#pragma once

namespace aniso {

/// Longest text writeShortestFloat writes: "-1.17549435e-38".
constexpr int kShortestFloatMaxChars = 15;
/// The room writeShortestFloat needs at `out`: it moves the text's pieces with fixed-size copies
/// and may overwrite bytes past the text's end, up to out + kShortestFloatRoom.
constexpr int kShortestFloatRoom = 24;

/// Writes the shortest round-trip text of x at `out` (room for kShortestFloatRoom bytes, no
/// terminating zero) and returns the end of the text: the bytes of std::to_chars.
char* writeShortestFloat(char* out, float x);

/// Whether writeShortestFloat formats x itself (true) or hands it to std::to_chars.
bool shortestFloatFastPath(float x);

}  // namespace aniso
