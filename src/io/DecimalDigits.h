// The decimal digits of an unsigned integer, eight at a time in a 64-bit integer: the text formatters of
// the OBJ writer (face indices, io/ObjWriter.cc; the digits of floats, io/ShortestFloat.cc).
// The same characters as std::to_chars(first, last, v), with the count known first, so that a
// caller can place what follows (an OBJ corner "i//i" copies the digits once written).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace aniso {

/// How many decimal digits v has (1 for 0; at most 20): from its bit length, without a loop.
inline int decimalDigitCount(std::uint64_t v) {
    static constexpr std::uint64_t kPowers[20] = {1ull,
                                                  10ull,
                                                  100ull,
                                                  1000ull,
                                                  10000ull,
                                                  100000ull,
                                                  1000000ull,
                                                  10000000ull,
                                                  100000000ull,
                                                  1000000000ull,
                                                  10000000000ull,
                                                  100000000000ull,
                                                  1000000000000ull,
                                                  10000000000000ull,
                                                  100000000000000ull,
                                                  1000000000000000ull,
                                                  10000000000000000ull,
                                                  100000000000000000ull,
                                                  1000000000000000000ull,
                                                  10000000000000000000ull};
    // u = v | 1 has v's count (10^k is even) and 1 for 0; floor(bits of u * log10 2), with
    // 1233 / 4096 ~ log10 2, is the count or one less.
    const std::uint64_t u = v | 1;
    const int t = int(((64 - __builtin_clzll(u)) * 1233) >> 12);
    return t + (u >= kPowers[t]);
}

/// The last n (1 .. 8) digits of v < 10^8 written with 8 digits (leading zeros), at out[0 .. n);
/// writes 8 bytes at out (those past n are overwritten by whatever follows or ignored). All 8
/// digits at once in the lanes of a 64-bit integer: 4 + 4, then 2 + 2 in each, then 1 + 1.
inline void writeZeroPaddedDigits8(char* out, std::uint32_t v, int n) {
    const std::uint32_t hi = v / 10000, lo = v - hi * 10000;
    std::uint64_t x = std::uint64_t(hi) | (std::uint64_t(lo) << 32);              // 32-bit lanes < 10^4
    std::uint64_t q = ((x * 10486) >> 20) & 0x0000007f0000007full;                // lane / 100
    x = q | ((x - q * 100) << 16);                                                // 16-bit lanes < 100
    q = ((x * 103) >> 10) & 0x000f000f000f000full;                                // lane / 10
    x = (q | ((x - q * 10) << 8)) | 0x3030303030303030ull;                        // bytes '0' .. '9'
    x >>= 8 * (8 - n);  // little-endian: the first byte is the most significant digit
    std::memcpy(out, &x, 8);
}

/// The n = decimalDigitCount(v) digits of v at out[0 .. n), most significant first; writes
/// max(n, 8) bytes at out (past n: overwritten by whatever follows, or ignored).
inline void writeDecimalDigits(char* out, std::uint64_t v, int n) {
    if (n <= 8) return writeZeroPaddedDigits8(out, std::uint32_t(v), n);
    if (n <= 16) {
        const std::uint64_t hi = v / 100000000;
        writeZeroPaddedDigits8(out, std::uint32_t(hi), n - 8);
        return writeZeroPaddedDigits8(out + n - 8, std::uint32_t(v - hi * 100000000), 8);
    }
    for (char* p = out + n; p != out; v /= 10) *--p = char('0' + v % 10);
}

}  // namespace aniso
